"""ArduCopter adapter (``autopilot.kind: ardupilot-copter``).

Sources: ArduPilot developer docs, "Copter Commands in Guided Mode"
(https://ardupilot.org/dev/docs/copter-commands-in-guided-mode.html); Copter
flight-mode numbers (STABILIZE 0, ALT_HOLD 2, AUTO 3, GUIDED 4, LOITER 5, RTL 6,
LAND 9, BRAKE 17); GUID_TIMEOUT (default 3 s: without a new velocity, acceleration
or attitude target for that long Copter stops / levels and holds altitude);
GUID_OPTIONS bit 3 (value 8): SET_ATTITUDE_TARGET's thrust is thrust, not a climb
rate.

Copter needs all three axes of a position, velocity or acceleration target and
at least one of them (yaw or yaw rate alone is refused). The vehicle must be
flying (taken off by the pilot or a ground station) before uvpilot engages GUIDED;
uvpilot holds the altitude it finds.

Messages it sends:

- ``setpoint: velocity_yaw`` (default), in GUIDED (4): SET_POSITION_TARGET_LOCAL_NED,
  MAV_FRAME_LOCAL_NED (1), type_mask 2503 = X_IGNORE 1 | Y_IGNORE 2 | Z_IGNORE 4 |
  AX_IGNORE 64 | AY_IGNORE 128 | AZ_IGNORE 256 | YAW_RATE_IGNORE 2048, vx = U_d cos(psi_d),
  vy = U_d sin(psi_d), vz = 0, yaw = psi_d; one per GNC step.
- ``setpoint: position``: the same message, type_mask 2552 = VX_IGNORE 8 | VY_IGNORE 16 |
  VZ_IGNORE 32 | 64 | 128 | 256 | 2048, x, y = the guidance's LOS point (lookahead_m ahead
  along psi_d), z = the altitude held since engaging, yaw = psi_d (Copter's own WPNAV
  speed then sets the speed).
- ``rate_thrust(sp)`` (for a multirotor GNC): SET_ATTITUDE_TARGET, type_mask 128 =
  ATTITUDE_IGNORE, body_roll_rate / body_pitch_rate / body_yaw_rate (rad/s) and thrust
  (0..1; needs GUID_OPTIONS bit 3 set), q = (1, 0, 0, 0).
- Neutral while we want control: a zero-velocity target (vx = vy = vz = 0), type_mask
  3527 = 1 | 2 | 4 | 64 | 128 | 256 | YAW_IGNORE 1024 | 2048 (Copter brakes and holds).
- COMMAND_LONG MAV_CMD_DO_SET_MODE (176), param1 = 1 (custom mode), param2 = 4 (GUIDED)
  on engage (repeated 1.5 s after a request no HEARTBEAT confirmed, 1 s after a FAILED
  answer, until ``autopilot.mode_timeout_s``), 5 (LOITER) on disengage;
  MAV_CMD_SET_MESSAGE_INTERVAL for LOCAL_POSITION_NED and ATTITUDE once per boot;
  MAV_CMD_COMPONENT_ARM_DISARM; MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN); HEARTBEAT at 1 Hz.

Messages it reads: as the Rover adapter (HEARTBEAT of MAV_AUTOPILOT_ARDUPILOTMEGA,
LOCAL_POSITION_NED + ATTITUDE, GPS_GLOBAL_ORIGIN, COMMAND_ACK, SYSTEM_TIME).
"""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.autopilot import (MASK_POS_YAW, MASK_RATES_THRUST, MASK_VEL_3D, MASK_VEL_YAW_3D,
                                       LocalNedAutopilot)

__all__ = ["ArduCopter", "COPTER_MODES", "COPTER_GUIDED", "COPTER_LOITER",
           "MASK_VEL_YAW_3D", "MASK_POS_YAW", "MASK_VEL_3D", "MASK_RATES_THRUST"]

COPTER_GUIDED = 4
COPTER_LOITER = 5
COPTER_MODES = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL",
                7: "CIRCLE", 9: "LAND", 16: "POSHOLD", 17: "BRAKE", 20: "GUIDED_NOGPS", 21: "SMART_RTL"}


class ArduCopter(LocalNedAutopilot):
    """ArduCopter in GUIDED: velocity + yaw or position targets, or body rates + thrust (0..1)."""

    autopilot_type = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA
    mode_names = COPTER_MODES
    firmware_name = "Copter"
    # Copter's GUIDED needs a position too (``Copter::position_ok``: an absolute or relative horizontal
    # position, not in constant-position mode when armed): the same reading of EKF_STATUS_REPORT
    dialect = "ardupilotmega"
    reads_ekf = True
    min_thrust = 0.0

    @property
    def control_mode(self) -> int:
        return COPTER_GUIDED

    @property
    def release_mode(self) -> int:
        return COPTER_LOITER

    def set_mode_command(self, custom_mode: int) -> Any:
        ts, tc = self._target()
        return mavlink2.MAVLink_command_long_message(
            ts, tc, mavlink2.MAV_CMD_DO_SET_MODE, 0,
            float(mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(custom_mode), 0, 0, 0, 0, 0)
