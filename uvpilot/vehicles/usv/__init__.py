"""The unmanned surface vehicle kind (thesis chapters 3 and 4.3-4.4)."""
