"""Vehicle, environment, actuator and fault models: pure numpy, time passed in."""
