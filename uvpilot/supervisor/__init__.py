"""Pure vehicle supervision: modes, arming, mission execution, the MAV_CMD table, failsafe reactions.

No asyncio, no sockets, no clock reads, no files: events and time in, actions out
(:mod:`uvpilot.supervisor.events`). The daemon (:mod:`uvpilot.service.daemon`) moves the
bytes and the time.
"""
