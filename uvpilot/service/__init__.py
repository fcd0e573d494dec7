"""The asyncio daemon: autopilot and ground-station links, GNC loop timing, failsafes, logs."""
