"""The fixed-wing UAV of thesis chapter 5: its kind, mission schema, GNC pipeline and simulated plant."""
