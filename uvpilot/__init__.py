"""uvpilot: a companion-computer autopilot service for unmanned vehicles.

Guidance, fault detection and fault-tolerant control from the thesis "Reliable and
Safe Motion Control of Unmanned Vehicles", run by an asyncio MAVLink service.
"""

__all__ = ["__version__"]
__version__ = "0.1.0"
