"""ArduPilot's EKF_STATUS_REPORT (ardupilotmega.xml, id 193): whether the firmware's position estimate
is good enough for the modes that need one (GUIDED, AUTO, RTL).

ArduPilot Rover refuses those modes while its estimate is not good (Rover/mode.cpp ``Mode::enter``
asks ``Rover::ekf_position_ok``): armed, it needs an absolute or relative horizontal position
(EKF_POS_HORIZ_ABS or EKF_POS_HORIZ_REL) and the filter out of constant-position mode
(EKF_CONST_POS_MODE); disarmed, a predicted position (EKF_PRED_POS_HORIZ_ABS / _REL) will do as
well. A mode adapter that reads the report can wait for that instead of asking again after each
refusal, and can say what it waits for. Pure: flags in, a judgement and its words out.
"""

from __future__ import annotations

__all__ = ["EKF_STATUS_REPORT_ID", "position_ok", "describe_flags"]

EKF_STATUS_REPORT_ID = 193
# EKF_STATUS_FLAGS (ardupilotmega.xml)
_ATTITUDE, _VEL_HORIZ, _VEL_VERT = 1, 2, 4
_POS_HORIZ_REL, _POS_HORIZ_ABS, _POS_VERT_ABS, _POS_VERT_AGL = 8, 16, 32, 64
_CONST_POS_MODE, _PRED_POS_HORIZ_REL, _PRED_POS_HORIZ_ABS = 128, 256, 512
_NAMES = ((_ATTITUDE, "attitude"), (_VEL_HORIZ, "horizontal velocity"), (_VEL_VERT, "vertical velocity"),
          (_POS_HORIZ_REL, "relative horizontal position"), (_POS_HORIZ_ABS, "absolute horizontal position"),
          (_POS_VERT_ABS, "absolute altitude"), (_POS_VERT_AGL, "height above ground"),
          (_CONST_POS_MODE, "constant-position mode"),
          (_PRED_POS_HORIZ_REL, "predicted relative horizontal position"),
          (_PRED_POS_HORIZ_ABS, "predicted absolute horizontal position"))


def position_ok(flags: int, armed: bool) -> bool:
    """Rover's ``ekf_position_ok`` on the report's flags (module docstring)."""
    if not armed:
        return bool(flags & (_POS_HORIZ_ABS | _POS_HORIZ_REL | _PRED_POS_HORIZ_ABS | _PRED_POS_HORIZ_REL))
    return bool(flags & (_POS_HORIZ_ABS | _POS_HORIZ_REL)) and not flags & _CONST_POS_MODE


def describe_flags(flags: int) -> str:
    """``0x0087: attitude, horizontal velocity, vertical velocity, constant-position mode``."""
    names = [name for bit, name in _NAMES if flags & bit]
    return f"0x{flags:04x}: {', '.join(names) if names else 'nothing estimated'}"
