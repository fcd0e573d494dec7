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
  on engage (repeated after 1.5 s, 3 tries), 5 (LOITER) on disengage;
  MAV_CMD_SET_MESSAGE_INTERVAL for LOCAL_POSITION_NED and ATTITUDE once per boot;
  MAV_CMD_COMPONENT_ARM_DISARM; MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN); HEARTBEAT at 1 Hz.

Messages it reads: as the Rover adapter (HEARTBEAT of MAV_AUTOPILOT_ARDUPILOTMEGA,
LOCAL_POSITION_NED + ATTITUDE, GPS_GLOBAL_ORIGIN, COMMAND_ACK, SYSTEM_TIME).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.autopilot import (ACC_IGNORE, POS_IGNORE, VEL_IGNORE, MavlinkAutopilot, RateThrustSetpoint,
                                       los_point)
from uvpilot.models.signals import NavState

if TYPE_CHECKING:
    from uvpilot.gnc import GncOutput

__all__ = ["ArduCopter", "COPTER_MODES", "COPTER_GUIDED", "COPTER_LOITER",
           "MASK_VEL_YAW_3D", "MASK_POS_YAW", "MASK_VEL_3D", "MASK_RATES_THRUST"]

COPTER_GUIDED = 4
COPTER_LOITER = 5
COPTER_MODES = {0: "STABILIZE", 1: "ACRO", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 5: "LOITER", 6: "RTL",
                7: "CIRCLE", 9: "LAND", 16: "POSHOLD", 17: "BRAKE", 20: "GUIDED_NOGPS", 21: "SMART_RTL"}

_YAW = mavlink2.POSITION_TARGET_TYPEMASK_YAW_IGNORE
_YAW_RATE = mavlink2.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
MASK_VEL_YAW_3D = POS_IGNORE | ACC_IGNORE | _YAW_RATE          # 2503
MASK_POS_YAW = VEL_IGNORE | ACC_IGNORE | _YAW_RATE             # 2552
MASK_VEL_3D = POS_IGNORE | ACC_IGNORE | _YAW | _YAW_RATE       # 3527
MASK_RATES_THRUST = mavlink2.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE  # 128


class ArduCopter(MavlinkAutopilot):
    """ArduCopter in GUIDED: velocity + yaw or position targets, or body rates + thrust."""

    autopilot_type = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA
    mode_names = COPTER_MODES

    def __init__(self, setpoint: str = "velocity_yaw", *, telemetry_rate_hz: float = 25.0,
                 reboot_gap_s: float = 2.5) -> None:
        if setpoint not in ("velocity_yaw", "position"):
            raise ValueError(f"unknown Copter setpoint {setpoint!r}")
        super().__init__(setpoint, telemetry_rate_hz=telemetry_rate_hz, reboot_gap_s=reboot_gap_s)
        self._hold_down_m: float | None = None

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

    def engage(self, now_s: float) -> list[Any]:
        self._hold_down_m = self.nav.down_m if self.nav is not None else None
        return super().engage(now_s)

    def setpoints(self, out: "GncOutput", nav: NavState, now_s: float) -> list[Any]:
        g = out.guidance
        if g is None or g.finished:
            return self.neutral(now_s)
        psi = g.heading_cmd_rad
        if self.setpoint == "position":
            if self._hold_down_m is None:
                self._hold_down_m = nav.down_m
            x, y = los_point(out, nav)
            return [self._local_ned(nav, MASK_POS_YAW, x=x, y=y, z=self._hold_down_m, yaw=psi)]
        speed = max(0.0, g.speed_cmd_mps)
        return [self._local_ned(nav, MASK_VEL_YAW_3D, vx=speed * math.cos(psi), vy=speed * math.sin(psi),
                                vz=0.0, yaw=psi)]

    def rate_thrust(self, sp: RateThrustSetpoint, nav: NavState | None = None) -> Any:
        """SET_ATTITUDE_TARGET with body rates and thrust (attitude ignored); thrust clamped to [0, 1]."""
        thrust = max(0.0, min(1.0, sp.thrust))
        return self._attitude_target(nav if nav is not None else self.nav, MASK_RATES_THRUST, (1.0, 0.0, 0.0, 0.0),
                                     (sp.roll_rate_rad_s, sp.pitch_rate_rad_s, sp.yaw_rate_rad_s), thrust)

    def neutral(self, now_s: float) -> list[Any]:
        if not self.wants_control or self.identity is None:
            return []
        return [self._local_ned(self.nav, MASK_VEL_3D)]
