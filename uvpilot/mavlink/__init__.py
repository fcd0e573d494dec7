"""MAVLink transport, mission and command protocols, autopilot adapters."""
