"""ArduPilot Rover / boat adapter (``autopilot.kind: ardupilot-rover``).

Sources: ArduPilot developer docs, "Rover Commands in Guided Mode"
(https://ardupilot.org/dev/docs/mavlink-rover-commands.html); Rover flight-mode
numbers (MANUAL 0, HOLD 4, AUTO 10, RTL 11, GUIDED 15); RC_OVERRIDE_TIME
(default 3 s: an override not refreshed for that long is released to the radio);
the Rover page's note that a velocity command not re-sent stops the vehicle after
3 s (Copter's equivalent parameter is GUID_TIMEOUT, default 3 s).

Messages it sends (target = the autopilot's system and component):

- ``setpoint: velocity_yaw`` (default), in GUIDED (15): SET_POSITION_TARGET_LOCAL_NED,
  coordinate_frame MAV_FRAME_LOCAL_NED (1), type_mask 3559 = X_IGNORE 1 | Y_IGNORE 2
  | Z_IGNORE 4 | VZ_IGNORE 32 | AX_IGNORE 64 | AY_IGNORE 128 | AZ_IGNORE 256 |
  YAW_IGNORE 1024 | YAW_RATE_IGNORE 2048 (the page's "Use Velocity"), vx = U_d cos(psi_d),
  vy = U_d sin(psi_d), from the guidance's speed_cmd_mps and heading_cmd_rad; one per GNC
  step (rate_hz). The course psi_d reaches the firmware as the velocity's direction, not
  as the yaw field: Rover (GCS_MAVLink_Rover.cpp, handle_set_position_target_local_ned)
  drives astern whenever the velocity comes with a yaw or a yaw rate and vx < 0, in
  LOCAL_NED too, so "Use Vel+Yaw" (2535) would reverse on every course more than 90 deg
  from north. With the velocity alone Rover steers to atan2(vy, vx) at |(vx, vy)| (at most
  WP_SPEED), forwards.
- ``setpoint: velocity_yaw_rate``: the same message in MAV_FRAME_BODY_NED (8), type_mask
  1511 = 1 | 2 | 4 | 32 | 64 | 128 | 256 | YAW_IGNORE 1024 ("Use Vel+Yaw Rate"),
  vx = U_d forward, vy = 0, yaw_rate = the heading cascade's r_ref.
- ``setpoint: attitude_yaw_rate``: SET_ATTITUDE_TARGET, type_mask 131 =
  BODY_ROLL_RATE_IGNORE 1 | BODY_PITCH_RATE_IGNORE 2 | ATTITUDE_IGNORE 128 (throttle
  and yaw rate used; the page lists 163, which also sets bit 6 = 32, reserved in the
  old definition and THRUST_BODY_SET now, and Rover does not read it), body_yaw_rate =
  r_ref, thrust = U_d / WP_SPEED clamped to [-1, 1] (Rover reads thrust as a fraction
  of its WP_SPEED: GCS_MAVLink_Rover.cpp handle_set_attitude_target), q = (1, 0, 0, 0).
  WP_SPEED is the firmware's own: PARAM_REQUEST_READ (param_id "WP_SPEED", param_index
  -1) once the autopilot is heard, repeated each second up to 3 times; its PARAM_VALUE
  is used from then on. Without an answer, ``autopilot.wp_speed_mps`` of the config is
  the stated fallback (a STATUSTEXT says which was used).
- ``setpoint: rc_override``, in MANUAL (0), for actuator-level fault-tolerant control:
  RC_CHANNELS_OVERRIDE, the steering channel (default 1) and throttle channel (default
  3) = trim + x (max - trim) for x >= 0, trim + x (trim - min) for x < 0, x the
  normalised actuator command (default PWM 1100 / 1500 / 1900); the other channels 1-8
  UINT16_MAX (ignore), 9-18 0 (ignore). ArduPilot only takes overrides from the system
  id in SYSID_MYGCS.
- Neutral, while we want control: velocity kinds a zero-velocity target (type_mask
  3559 = Use Velocity; 1511 in BODY_NED for the yaw-rate kind), attitude kind thrust 0
  and yaw rate 0, RC override steering and throttle at trim. Nothing while we do not.
- COMMAND_LONG MAV_CMD_DO_SET_MODE (176), param1 = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
  (1), param2 = 15 (GUIDED) or 0 (MANUAL) on engage, repeated until the HEARTBEAT shows
  it: 1.5 s after a request nothing confirmed, 1 s after a MAV_RESULT_FAILED answer (Rover
  refuses GUIDED while armed without a good position estimate, Rover/mode.cpp
  ``Mode::enter``), for at most ``autopilot.mode_timeout_s``; param2 = 4 (HOLD) on disengage.
- COMMAND_LONG MAV_CMD_SET_MESSAGE_INTERVAL (511) for LOCAL_POSITION_NED (32) and
  ATTITUDE (30) at the telemetry rate, once per boot; MAV_CMD_COMPONENT_ARM_DISARM;
  MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN); HEARTBEAT (ONBOARD_CONTROLLER) at 1 Hz.
- On disengage with RC override: RC_CHANNELS_OVERRIDE with 0 on the two channels
  (0 releases a channel to the radio), then HOLD.

Messages it reads: HEARTBEAT (autopilot MAV_AUTOPILOT_ARDUPILOTMEGA 3, base_mode armed
flag, custom_mode), LOCAL_POSITION_NED with the latest ATTITUDE, GPS_GLOBAL_ORIGIN,
COMMAND_ACK, SYSTEM_TIME (time_boot_ms, for reboot detection), PARAM_VALUE (WP_SPEED).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.autopilot import (ACC_IGNORE, MODE_TIMEOUT_S, POS_IGNORE, AutopilotEvent, EventKind,
                                       MavlinkAutopilot, yaw_rate_reference)
from uvpilot.models.signals import ActuatorCommand, NavState

if TYPE_CHECKING:
    from uvpilot.vehicles.usv.pipeline import GncOutput

__all__ = ["ArduPilotRover", "RcMapping", "ROVER_MODES", "ROVER_MANUAL", "ROVER_HOLD", "ROVER_GUIDED",
           "MASK_VEL_YAW", "MASK_VEL_YAW_RATE", "MASK_VELOCITY", "MASK_ATT_YAW_RATE_THROTTLE"]

ROVER_MANUAL = 0
ROVER_HOLD = 4
ROVER_GUIDED = 15
ROVER_MODES = {0: "MANUAL", 1: "ACRO", 3: "STEERING", 4: "HOLD", 5: "LOITER", 6: "FOLLOW", 7: "SIMPLE",
               10: "AUTO", 11: "RTL", 12: "SMART_RTL", 15: "GUIDED", 16: "INITIALISING"}

_VZ = mavlink2.POSITION_TARGET_TYPEMASK_VZ_IGNORE
_YAW = mavlink2.POSITION_TARGET_TYPEMASK_YAW_IGNORE
_YAW_RATE = mavlink2.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
MASK_VEL_YAW = POS_IGNORE | _VZ | ACC_IGNORE | _YAW_RATE            # 2535
MASK_VEL_YAW_RATE = POS_IGNORE | _VZ | ACC_IGNORE | _YAW             # 1511
MASK_VELOCITY = POS_IGNORE | _VZ | ACC_IGNORE | _YAW | _YAW_RATE     # 3559
MASK_ATT_YAW_RATE_THROTTLE = (mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
                              | mavlink2.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
                              | mavlink2.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE)  # 131

_UNUSED_1_8 = 65535  # UINT16_MAX: leave the channel alone
_PARAM_RETRY_S = 1.0  # PARAM_REQUEST_READ of WP_SPEED: again after this long without PARAM_VALUE
_PARAM_TRIES = 3
_UNUSED_9_18 = 0


@dataclass(frozen=True)
class RcMapping:
    """Normalised steering / throttle -> PWM on two RC channels (1-based)."""

    steering_channel: int = 1
    throttle_channel: int = 3
    pwm_min: int = 1100
    pwm_trim: int = 1500
    pwm_max: int = 1900

    def __post_init__(self) -> None:
        if not (1 <= self.steering_channel <= 8 and 1 <= self.throttle_channel <= 8):
            raise ValueError("RC channels must be 1..8")
        if self.steering_channel == self.throttle_channel:
            raise ValueError("steering and throttle need different RC channels")
        if not (800 <= self.pwm_min < self.pwm_trim < self.pwm_max <= 2200):
            raise ValueError("expected 800 <= pwm_min < pwm_trim < pwm_max <= 2200")

    def pwm(self, x: float) -> int:
        """PWM for x in [-1, 1]: piecewise linear through (-1, min), (0, trim), (1, max)."""
        x = max(-1.0, min(1.0, x))
        span = (self.pwm_max - self.pwm_trim) if x >= 0.0 else (self.pwm_trim - self.pwm_min)
        return int(round(self.pwm_trim + x * span))


class ArduPilotRover(MavlinkAutopilot):
    """ArduPilot Rover or boat driven in GUIDED (setpoints) or MANUAL (RC override)."""

    autopilot_type = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA
    mode_names = ROVER_MODES
    dialect = "ardupilotmega"
    reads_ekf = True

    def __init__(self, setpoint: str = "velocity_yaw", *, wp_speed_mps: float = 2.0,
                 rc: RcMapping = RcMapping(), telemetry_rate_hz: float = 25.0, reboot_gap_s: float = 2.5,
                 mode_timeout_s: float = MODE_TIMEOUT_S) -> None:
        if setpoint not in ("velocity_yaw", "velocity_yaw_rate", "attitude_yaw_rate", "rc_override"):
            raise ValueError(f"unknown Rover setpoint {setpoint!r}")
        if not wp_speed_mps > 0:
            raise ValueError("wp_speed_mps must be > 0")
        super().__init__(setpoint, telemetry_rate_hz=telemetry_rate_hz, reboot_gap_s=reboot_gap_s,
                         mode_timeout_s=mode_timeout_s)
        self.config_wp_speed_mps = wp_speed_mps
        self.firmware_wp_speed_mps: float | None = None  # WP_SPEED as the firmware answered it
        self.rc = rc
        self._param_tries = 0
        self._param_due_s = -math.inf

    @property
    def wp_speed_mps(self) -> float:
        """The speed SET_ATTITUDE_TARGET's thrust 1 means: the firmware's WP_SPEED, else the config's."""
        if self.firmware_wp_speed_mps is not None:
            return self.firmware_wp_speed_mps
        return self.config_wp_speed_mps

    def handle(self, msg: Any, now_s: float) -> NavState | None:
        nav = super().handle(msg, now_s)
        if (msg.get_type() == "PARAM_VALUE" and self.identity is not None
                and msg.get_srcSystem() == self.identity.system_id and self._wp_speed_wanted()):
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode(errors="replace")
            value = float(msg.param_value)
            if name.rstrip("\x00") == "WP_SPEED" and math.isfinite(value) and value > 0:
                self.firmware_wp_speed_mps = value
                self._events.append(AutopilotEvent(EventKind.NOTICE, f"WP_SPEED {value:g} m/s read from the autopilot"))
        return nav

    def _wp_speed_wanted(self) -> bool:
        return self.setpoint == "attitude_yaw_rate" and self.firmware_wp_speed_mps is None

    def periodic(self, now_s: float) -> list[Any]:
        out = super().periodic(now_s)
        if self.identity is None or not self._wp_speed_wanted() or self._param_tries > _PARAM_TRIES:
            return out
        if now_s >= self._param_due_s:
            if self._param_tries == _PARAM_TRIES:
                self._param_tries += 1  # given up: the config's value stands
                self._events.append(AutopilotEvent(
                    EventKind.NOTICE, f"WP_SPEED not read from the autopilot, using wp_speed_mps "
                                      f"{self.config_wp_speed_mps:g} m/s of the config"))
                return out
            self._param_tries += 1
            self._param_due_s = now_s + _PARAM_RETRY_S
            ts, tc = self._target()
            out.append(mavlink2.MAVLink_param_request_read_message(ts, tc, b"WP_SPEED", -1))
        return out

    @property
    def control_mode(self) -> int:
        return ROVER_MANUAL if self.setpoint == "rc_override" else ROVER_GUIDED

    @property
    def release_mode(self) -> int:
        return ROVER_HOLD

    @property
    def control_needs_position(self) -> bool:
        return self.control_mode != ROVER_MANUAL  # MANUAL is taken without a position (RC override)

    def set_mode_command(self, custom_mode: int) -> Any:
        ts, tc = self._target()
        return mavlink2.MAVLink_command_long_message(
            ts, tc, mavlink2.MAV_CMD_DO_SET_MODE, 0,
            float(mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(custom_mode), 0, 0, 0, 0, 0)

    # ------------------------------------------------------------ setpoints
    def setpoints(self, out: "GncOutput", nav: NavState, now_s: float) -> list[Any]:
        g = out.guidance
        if self.setpoint == "rc_override":
            return [self.rc_override(out.command)]
        if g is None or g.finished:
            return self.neutral(now_s)
        speed = max(0.0, g.speed_cmd_mps)
        if self.setpoint == "velocity_yaw":
            psi = g.heading_cmd_rad  # carried by the velocity's direction: a yaw with vx < 0 is reverse to Rover
            return [self._local_ned(nav, MASK_VELOCITY, vx=speed * math.cos(psi), vy=speed * math.sin(psi))]
        r = yaw_rate_reference(out, nav)
        if self.setpoint == "velocity_yaw_rate":
            return [self._local_ned(nav, MASK_VEL_YAW_RATE, frame=mavlink2.MAV_FRAME_BODY_NED, vx=speed,
                                    yaw_rate=r)]
        thrust = max(-1.0, min(1.0, speed / self.wp_speed_mps))
        return [self._attitude_target(nav, MASK_ATT_YAW_RATE_THROTTLE, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, r), thrust)]

    def rc_override(self, cmd: ActuatorCommand) -> Any:
        """RC_CHANNELS_OVERRIDE carrying steering and throttle; other channels untouched."""
        c = cmd.clamped()
        ch = [_UNUSED_1_8] * 8 + [_UNUSED_9_18] * 10
        ch[self.rc.steering_channel - 1] = self.rc.pwm(c.steering)
        ch[self.rc.throttle_channel - 1] = self.rc.pwm(c.throttle)
        ts, tc = self._target()
        return mavlink2.MAVLink_rc_channels_override_message(ts, tc, *ch)

    def disengage(self, now_s: float) -> list[Any]:
        """Release the RC override channels (value 0) before handing back HOLD."""
        release: list[Any] = []
        if self.setpoint == "rc_override" and self.wants_control and self.identity is not None:
            ch = [_UNUSED_1_8] * 8 + [_UNUSED_9_18] * 10
            ch[self.rc.steering_channel - 1] = ch[self.rc.throttle_channel - 1] = 0
            release.append(mavlink2.MAVLink_rc_channels_override_message(*self._target(), *ch))
        return release + super().disengage(now_s)

    def neutral(self, now_s: float) -> list[Any]:
        if not self.wants_control or self.identity is None:
            return []
        nav = self.nav
        if self.setpoint == "rc_override":
            return [self.rc_override(ActuatorCommand.neutral())]
        if self.setpoint == "velocity_yaw":
            return [self._local_ned(nav, MASK_VELOCITY)]
        if self.setpoint == "velocity_yaw_rate":
            return [self._local_ned(nav, MASK_VEL_YAW_RATE, frame=mavlink2.MAV_FRAME_BODY_NED)]
        return [self._attitude_target(nav, MASK_ATT_YAW_RATE_THROTTLE, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)]
