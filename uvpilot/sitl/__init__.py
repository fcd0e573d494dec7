"""Simulated vehicles (model + actuators + environment + injected faults), in-process or behind MAVLink."""
