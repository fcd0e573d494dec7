"""Flight modes the daemon reports and accepts, and their custom-mode numbers.

The numbers are ArduPilot Rover's (MANUAL 0, HOLD 4, AUTO 10, RTL 11, GUIDED 15), so
a ground station that knows Rover's table labels them correctly; the HEARTBEAT's
autopilot field stays honest (MAV_AUTOPILOT_GENERIC). HOLD, AUTO, GUIDED and RTL are
flown; MANUAL is refused with MAV_RESULT_UNSUPPORTED.
"""

from __future__ import annotations

from enum import IntEnum

__all__ = ["Mode", "FLOWN_MODES"]


class Mode(IntEnum):
    MANUAL = 0
    HOLD = 4
    AUTO = 10
    RTL = 11
    GUIDED = 15


FLOWN_MODES = frozenset({Mode.HOLD, Mode.AUTO, Mode.GUIDED, Mode.RTL})
