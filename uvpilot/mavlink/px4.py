"""PX4 adapter (``autopilot.kind: px4``).

Sources: PX4 user guide, "Offboard Mode" (https://docs.px4.io/main/en/flight_modes/offboard.html):
the external controller must stream setpoints at more than 2 Hz as proof of life;
PX4 accepts the switch to OFFBOARD only after the stream has run for more than a
second, and leaves OFFBOARD (failsafe COM_OBL_RC_ACT) when no setpoint arrived for
COM_OF_LOSS_T (1.0 s default in current releases). PX4 custom modes: main mode in
bits 16-23 and sub mode in bits 24-31 of custom_mode (MANUAL 1, ALTCTL 2, POSCTL 3,
AUTO 4, ACRO 5, OFFBOARD 6, STABILIZED 7; AUTO sub modes READY 1, TAKEOFF 2, LOITER 3,
MISSION 4, RTL 5, LAND 6). Since PX4 v1.14 (the control-allocation rework) PX4 takes
no actuator setpoints over MAVLink: SET_ACTUATOR_CONTROL_TARGET is not handled, so
actuator-level control of a PX4 vehicle is not offered.

Messages it sends:

- ``setpoint: velocity_yaw`` (default): SET_POSITION_TARGET_LOCAL_NED,
  MAV_FRAME_LOCAL_NED (1) (PX4 takes LOCAL_NED and BODY_NED only), type_mask 2503 =
  X_IGNORE 1 | Y_IGNORE 2 | Z_IGNORE 4 | AX_IGNORE 64 | AY_IGNORE 128 | AZ_IGNORE 256 |
  YAW_RATE_IGNORE 2048, vx = U_d cos(psi_d), vy = U_d sin(psi_d), vz = 0, yaw = psi_d.
- ``setpoint: position``: type_mask 2552 = VX_IGNORE 8 | VY_IGNORE 16 | VZ_IGNORE 32 |
  64 | 128 | 256 | 2048, x, y = the guidance's LOS point, z = the down position at engage,
  yaw = psi_d.
- ``rate_thrust(sp)``: SET_ATTITUDE_TARGET, type_mask 128 = ATTITUDE_IGNORE, body rates
  (rad/s) and thrust (-1..1), q = (1, 0, 0, 0).
- Neutral while we want control: zero velocity, type_mask 3527 (= 2503 | YAW_IGNORE 1024).
- The stream (setpoints or neutral, one per GNC period, rate_hz > 2 Hz) starts on
  engage; COMMAND_LONG MAV_CMD_DO_SET_MODE param1 = 1, param2 = 6 (OFFBOARD), param3 = 0
  is sent only after the stream has run for 1.2 s, repeated (1.5 s without an answer, 1 s
  after a TEMPORARILY_REJECTED) until the HEARTBEAT shows custom_mode 6 << 16 = 393216 or
  ``autopilot.mode_timeout_s`` has passed. On disengage: param2 = 4
  (AUTO), param3 = 3 (LOITER) = custom_mode 50593792.
- MAV_CMD_SET_MESSAGE_INTERVAL for LOCAL_POSITION_NED and ATTITUDE once per boot,
  MAV_CMD_COMPONENT_ARM_DISARM, MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN), HEARTBEAT 1 Hz.

Messages it reads: HEARTBEAT (autopilot MAV_AUTOPILOT_PX4 12), LOCAL_POSITION_NED +
ATTITUDE, GPS_GLOBAL_ORIGIN, COMMAND_ACK, SYSTEM_TIME.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.autopilot import MODE_TIMEOUT_S, LocalNedAutopilot

__all__ = ["Px4", "px4_custom_mode", "PX4_OFFBOARD", "PX4_AUTO_LOITER", "PX4_MODES", "PRESTREAM_S"]


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """The HEARTBEAT custom_mode of a PX4 main / sub mode pair."""
    return (main << 16) | (sub << 24)


PX4_OFFBOARD = px4_custom_mode(6)          # 393216
PX4_AUTO_LOITER = px4_custom_mode(4, 3)    # 50593792
PX4_MODES = {px4_custom_mode(1): "MANUAL", px4_custom_mode(2): "ALTCTL", px4_custom_mode(3): "POSCTL",
             px4_custom_mode(4, 1): "AUTO_READY", px4_custom_mode(4, 2): "AUTO_TAKEOFF",
             PX4_AUTO_LOITER: "AUTO_LOITER", px4_custom_mode(4, 4): "AUTO_MISSION",
             px4_custom_mode(4, 5): "AUTO_RTL", px4_custom_mode(4, 6): "AUTO_LAND",
             px4_custom_mode(5): "ACRO", PX4_OFFBOARD: "OFFBOARD", px4_custom_mode(7): "STABILIZED"}

#: stream this long before asking for OFFBOARD (PX4 wants more than 1 s of proof of life)
PRESTREAM_S = 1.2
_STREAM_GAP_S = 0.5  # a longer pause restarts the pre-stream count (PX4 needs > 2 Hz)


class Px4(LocalNedAutopilot):
    """PX4 in OFFBOARD: the setpoint stream first, the mode switch after; thrust -1..1."""

    autopilot_type = mavlink2.MAV_AUTOPILOT_PX4
    mode_names = PX4_MODES
    firmware_name = "PX4"
    min_thrust = -1.0

    def __init__(self, setpoint: str = "velocity_yaw", *, telemetry_rate_hz: float = 25.0,
                 reboot_gap_s: float = 2.5, mode_timeout_s: float = MODE_TIMEOUT_S) -> None:
        super().__init__(setpoint, telemetry_rate_hz=telemetry_rate_hz, reboot_gap_s=reboot_gap_s,
                         mode_timeout_s=mode_timeout_s)
        self._stream_start_s: float | None = None
        self._stream_last_s = -math.inf

    @property
    def control_mode(self) -> int:
        return PX4_OFFBOARD

    @property
    def release_mode(self) -> int:
        return PX4_AUTO_LOITER

    def set_mode_command(self, custom_mode: int) -> Any:
        ts, tc = self._target()
        main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
        return mavlink2.MAVLink_command_long_message(
            ts, tc, mavlink2.MAV_CMD_DO_SET_MODE, 0,
            float(mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(main), float(sub), 0, 0, 0, 0)

    def _on_stream(self, now_s: float) -> None:
        if self._stream_start_s is None or now_s - self._stream_last_s > _STREAM_GAP_S:
            self._stream_start_s = now_s
        self._stream_last_s = now_s

    def _mode_ready(self, now_s: float) -> bool:
        return (self._stream_start_s is not None and now_s - self._stream_last_s <= _STREAM_GAP_S
                and now_s - self._stream_start_s >= PRESTREAM_S)
