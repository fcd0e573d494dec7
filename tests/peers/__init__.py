"""Scripted MAVLink autopilot peers that the adapter tests run as real processes on loopback."""
