"""Adapter for an autopilot that takes actuator demands from the companion (the built-in SITL).

Sans-IO: it turns the autopilot's telemetry into a NavState and uvpilot's decisions
into the MAVLink messages that autopilot obeys. The service cannot tell the SITL
from another autopilot of this kind except by its HEARTBEAT.

Messages it sends:
- SET_ACTUATOR_CONTROL_TARGET, group 0, controls[2] = steering, controls[3] =
  throttle (normalised, [-1, 1]), time_usec = the navigation frame's time (so a
  lockstep autopilot knows which frame the demand answers); for a quadrotor's
  :class:`MotorCommand`, controls[0..3] = the front, rear, left, right motor's PWM
  normalised to [0, 1] over [pwm_min, pwm_max]; any other kind's command gives its own
  ``controls()`` (a fixed-wing's :class:`SurfaceCommand`: aileron, elevator, rudder, throttle);
- COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM, MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN).
It satisfies :class:`uvpilot.mavlink.autopilot.Autopilot` (``autopilot.kind: sitl``):
there is no mode to take, so ``engage``/``disengage``/``periodic`` send nothing,
``in_control`` is ``armed``, it is never ``engaging`` and it reports no events (link loss is the daemon's).
Messages it reads: HEARTBEAT, LOCAL_POSITION_NED + ATTITUDE (one NavState per
matching time_boot_ms), GPS_GLOBAL_ORIGIN, COMMAND_ACK.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.models.signals import ActuatorCommand, MotorCommand, NavState

__all__ = ["AutopilotIdentity", "ActuatorAutopilot", "nav_from_mavlink", "arm_disarm_command",
           "request_origin_command"]


@dataclass(frozen=True)
class AutopilotIdentity:
    system_id: int
    component_id: int
    mav_type: int
    autopilot: int


def nav_from_mavlink(p: Any, a: Any) -> NavState:
    """The NavState of a LOCAL_POSITION_NED ``p`` and an ATTITUDE ``a`` (its time is ``p``'s time_boot_ms)."""
    return NavState(
        t_s=p.time_boot_ms / 1000.0,
        north_m=float(p.x), east_m=float(p.y), down_m=float(p.z),
        vn_mps=float(p.vx), ve_mps=float(p.vy), vd_mps=float(p.vz),
        roll_rad=float(a.roll), pitch_rad=float(a.pitch), yaw_rad=float(a.yaw),
        roll_rate_rad_s=float(a.rollspeed), pitch_rate_rad_s=float(a.pitchspeed),
        yaw_rate_rad_s=float(a.yawspeed),
    )


def arm_disarm_command(target: tuple[int, int], arm: bool, confirmation: int = 0) -> Any:
    """COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM to ``target`` = (system, component)."""
    return mavlink2.MAVLink_command_long_message(
        target[0], target[1], mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, confirmation,
        1.0 if arm else 0.0, 0, 0, 0, 0, 0, 0)


def request_origin_command(target: tuple[int, int]) -> Any:
    """COMMAND_LONG MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN) to ``target`` = (system, component)."""
    return mavlink2.MAVLink_command_long_message(
        target[0], target[1], mavlink2.MAV_CMD_REQUEST_MESSAGE, 0,
        float(mavlink2.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN), 0, 0, 0, 0, 0, 0)


class ActuatorAutopilot:
    """State of the link to one autopilot, fed message by message."""

    dialect = "common"  # the built-in SITL speaks the common dialect

    def __init__(self) -> None:
        self.identity: AutopilotIdentity | None = None
        self.armed = False
        self.origin_lat_deg: float | None = None
        self.origin_lon_deg: float | None = None
        self.last_heartbeat_s = -math.inf
        self._lpn: Any | None = None
        self._att: Any | None = None
        self.nav: NavState | None = None
        self.acks: dict[int, int] = {}

    def handle(self, msg: Any, now_s: float) -> NavState | None:
        """Digest one message; return a NavState when this message completes a new frame."""
        mtype = msg.get_type()
        if mtype == "HEARTBEAT":
            if msg.autopilot == mavlink2.MAV_AUTOPILOT_INVALID or msg.type == mavlink2.MAV_TYPE_GCS:
                return None  # another companion or a ground station on the same link
            ident = AutopilotIdentity(msg.get_srcSystem(), msg.get_srcComponent(), msg.type, msg.autopilot)
            if self.identity is None or ident.system_id == self.identity.system_id:
                self.identity = ident
                self.armed = bool(msg.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED)
                self.last_heartbeat_s = now_s
            return None
        if self.identity is not None and msg.get_srcSystem() != self.identity.system_id:
            return None
        if mtype == "GPS_GLOBAL_ORIGIN":
            self.origin_lat_deg = msg.latitude / 1e7
            self.origin_lon_deg = msg.longitude / 1e7
        elif mtype == "COMMAND_ACK":
            self.acks[msg.command] = msg.result
        elif mtype == "LOCAL_POSITION_NED":
            self._lpn = msg
            return self._assemble()
        elif mtype == "ATTITUDE":
            self._att = msg
            return self._assemble()
        return None

    def _assemble(self) -> NavState | None:
        p, a = self._lpn, self._att
        if p is None or a is None or p.time_boot_ms != a.time_boot_ms:
            return None
        if self.nav is not None and int(round(self.nav.t_s * 1000)) == p.time_boot_ms:
            return None  # a re-sent frame: nothing new
        self.nav = nav_from_mavlink(p, a)
        return self.nav

    def forget_frames(self) -> None:
        """After a link loss or reboot, do not trust frames from before."""
        self._lpn = self._att = None
        self.nav = None

    def link_alive(self, now_s: float, timeout_s: float) -> bool:
        return now_s - self.last_heartbeat_s <= timeout_s

    # ------------------------------------------------------------ outgoing
    def _target(self) -> tuple[int, int]:
        if self.identity is None:
            return 0, 0
        return self.identity.system_id, self.identity.component_id

    def demand(self, cmd: Any, frame_t_s: float) -> Any:
        ts, tc = self._target()
        if isinstance(cmd, MotorCommand):
            controls = [*cmd.clamped().values(), 0.0, 0.0, 0.0, 0.0]
        elif not isinstance(cmd, ActuatorCommand):  # a kind's own command says its controls (a fixed-wing's)
            controls = list(cmd.clamped().controls())
        else:
            c = cmd.clamped()
            controls = [0.0, 0.0, c.steering, c.throttle, 0.0, 0.0, 0.0, 0.0]
        return mavlink2.MAVLink_set_actuator_control_target_message(
            int(round(frame_t_s * 1e6)), 0, ts, tc, controls)

    def setpoints(self, out: Any, nav: NavState, now_s: float) -> list[Any]:
        """The Autopilot interface: one actuator demand answering ``nav``'s frame."""
        return [self.demand(out.command, nav.t_s)]

    def neutral(self, now_s: float) -> list[Any]:
        t = self.nav.t_s if self.nav is not None else 0.0
        return [self.demand(ActuatorCommand.neutral(), t)]

    def engage(self, now_s: float) -> list[Any]:
        return []

    def disengage(self, now_s: float) -> list[Any]:
        return []

    def periodic(self, now_s: float) -> list[Any]:
        return []

    @property
    def in_control(self) -> bool:
        return self.armed

    @property
    def engaging(self) -> bool:
        return False  # no mode to wait for

    @property
    def wanted_mode_name(self) -> str:
        return "none"

    def pop_events(self) -> list[Any]:
        return []

    def arm_command(self, arm: bool, confirmation: int = 0) -> Any:
        return arm_disarm_command(self._target(), arm, confirmation)

    def request_origin(self) -> Any:
        return request_origin_command(self._target())
