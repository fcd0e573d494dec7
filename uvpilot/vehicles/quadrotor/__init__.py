"""The quadrotor kind (thesis 4.1, 4.2 and 4.4.5)."""
