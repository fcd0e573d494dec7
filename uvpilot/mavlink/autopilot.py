"""The interface between the daemon and one autopilot, and the state every MAVLink autopilot shares.

An adapter is sans-IO: the daemon feeds it every message from the autopilot with
``handle(msg, now_s)`` and sends whatever lists of messages its methods return.
Time comes in as arguments (``now_s`` is the daemon's monotonic clock).

The daemon's side of the contract:

- ``setpoints(out, nav, now_s)`` each GNC step while flying, ``neutral(now_s)``
  each period while not (stop or hold, in the form the autopilot obeys);
- ``engage(now_s)`` when a mission starts (take control: GUIDED, OFFBOARD or
  MANUAL, in the order the firmware needs), ``disengage(now_s)`` when it hands
  the vehicle back (shutdown);
- ``periodic(now_s)`` about ten times a second (keep-alive HEARTBEAT, stream-rate
  requests, the delayed or repeated mode command);
- ``in_control``: the autopilot is armed and in the mode we put it in; the GNC
  demands reach the actuators only then;
- ``engaging``: control was asked for and the firmware does not hold the mode yet
  (a ground station's command that engaged is answered IN_PROGRESS meanwhile);
- ``pop_events()``: :class:`AutopilotEvent` for "rebooted" (``time_boot_ms``
  going backwards), "control taken" (the mode changed while we held it, without
  our asking) and "engage failed" (the firmware refused the mode until
  ``mode_timeout_s``, or refused it for good). Each drops the wish for control:
  the daemon holds and reports, and does not engage again until the next mission
  start. A HEARTBEAT gap alone is not a reboot: a radio dropout of a few seconds
  looks the same, so after a gap of ``reboot_gap_s`` the next boot time decides.

The mode handshake follows what ArduPilot does (Rover/mode.cpp ``Mode::enter``: while
armed, a mode that needs a position estimate is refused until the EKF has one, and
the DO_SET_MODE is answered MAV_RESULT_FAILED with a "Flight mode change failed"
STATUSTEXT): the request is sent at engage, repeated 1.5 s later when no HEARTBEAT
shows the mode, 1 s after each FAILED or TEMPORARILY_REJECTED answer, until
``mode_timeout_s`` has passed since engage; DENIED or UNSUPPORTED ends it at once.
Where the firmware reports its estimator (ArduPilot's EKF_STATUS_REPORT, asked at 2 Hz; the
link is then decoded in the ``ardupilotmega`` dialect) a request that needs a position is not
sent while the report says the estimate is not good (:mod:`uvpilot.mavlink.ekf_status`): the
adapter says what it waits for and asks as soon as the report says it may. Without a report
the retries above are the fallback.

:class:`MavlinkAutopilot` implements the shared part: identity, armed state,
custom mode, the navigation frame (LOCAL_POSITION_NED + the latest ATTITUDE),
GPS_GLOBAL_ORIGIN, COMMAND_ACK, the mode handshake with its retries, and the events.
Subclasses give the firmware's mode numbers and setpoint messages.
"""

from __future__ import annotations

import enum
import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.control.angles import wrap_pi
from uvpilot.mavlink.ekf_status import EKF_STATUS_REPORT_ID, describe_flags, position_ok
from uvpilot.mavlink.actuator_autopilot import (ActuatorAutopilot, AutopilotIdentity, arm_disarm_command,
                                                 nav_from_mavlink, request_origin_command)
from uvpilot.models.signals import NavState

if TYPE_CHECKING:
    from uvpilot.config import AutopilotConfig
    from uvpilot.vehicles.usv.pipeline import GncOutput

__all__ = [
    "Autopilot", "AutopilotEvent", "EventKind", "MavlinkAutopilot", "RateThrustSetpoint",
    "AUTOPILOT_KINDS", "SETPOINT_KINDS", "DEFAULT_SETPOINT",
    "POS_IGNORE", "VEL_IGNORE", "ACC_IGNORE", "yaw_rate_reference", "los_point",
    "LocalNedAutopilot", "MASK_VEL_YAW_3D", "MASK_POS_YAW", "MASK_VEL_3D", "MASK_RATES_THRUST",
    "MODE_TIMEOUT_S", "result_name",
]

#: ``autopilot.kind`` values and the ``autopilot.setpoint`` values each accepts (the first is the default)
SETPOINT_KINDS: dict[str, tuple[str, ...]] = {
    "sitl": ("actuator",),
    "ardupilot-rover": ("velocity_yaw", "velocity_yaw_rate", "attitude_yaw_rate", "rc_override"),
    "ardupilot-copter": ("velocity_yaw", "position"),
    "px4": ("velocity_yaw", "position"),
}
AUTOPILOT_KINDS = tuple(SETPOINT_KINDS)
DEFAULT_SETPOINT = {k: v[0] for k, v in SETPOINT_KINDS.items()}

# POSITION_TARGET_TYPEMASK groups (bits set = ignored): x 1, y 2, z 4 / vx 8, vy 16, vz 32 / ax 64, ay 128, az 256
POS_IGNORE = (mavlink2.POSITION_TARGET_TYPEMASK_X_IGNORE | mavlink2.POSITION_TARGET_TYPEMASK_Y_IGNORE
              | mavlink2.POSITION_TARGET_TYPEMASK_Z_IGNORE)
VEL_IGNORE = (mavlink2.POSITION_TARGET_TYPEMASK_VX_IGNORE | mavlink2.POSITION_TARGET_TYPEMASK_VY_IGNORE
              | mavlink2.POSITION_TARGET_TYPEMASK_VZ_IGNORE)
ACC_IGNORE = (mavlink2.POSITION_TARGET_TYPEMASK_AX_IGNORE | mavlink2.POSITION_TARGET_TYPEMASK_AY_IGNORE
              | mavlink2.POSITION_TARGET_TYPEMASK_AZ_IGNORE)
_YAW = mavlink2.POSITION_TARGET_TYPEMASK_YAW_IGNORE
_YAW_RATE = mavlink2.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
MASK_VEL_YAW_3D = POS_IGNORE | ACC_IGNORE | _YAW_RATE          # 2503
MASK_POS_YAW = VEL_IGNORE | ACC_IGNORE | _YAW_RATE             # 2552
MASK_VEL_3D = POS_IGNORE | ACC_IGNORE | _YAW | _YAW_RATE       # 3527
MASK_RATES_THRUST = mavlink2.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE  # 128

_HEARTBEAT_PERIOD_S = 1.0
_MODE_RETRY_S = 1.5   # resend the mode command when no HEARTBEAT shows it by then
_EKF_RATE_HZ = 2.0  # EKF_STATUS_REPORT asked at this rate (a mode request waits at most half a second on it)
_MODE_REFUSED_RETRY_S = 1.0  # and this long after a FAILED / TEMPORARILY_REJECTED answer
#: how long a mode request is repeated by default (``autopilot.mode_timeout_s``)
MODE_TIMEOUT_S = 30.0
_BOOT_CONFIRM_S = 2.0  # after a HEARTBEAT gap, judge the mode without a boot time after this long
_RESULT_NAMES = {v: k[len("MAV_RESULT_"):] for k, v in vars(mavlink2).items()
                 if k.startswith("MAV_RESULT_") and isinstance(v, int) and k != "MAV_RESULT_ENUM_END"}
_ATT_MAX_AGE_MS = 200  # an ATTITUDE older than this does not complete a frame
_BOOT_BACKWARDS_MS = 1000  # time_boot_ms falling this much is a reboot, not reordering


#: fallback heading-error gain and limit when the controller publishes no yaw-rate reference
YAW_RATE_GAIN_PER_S = 0.5
YAW_RATE_MAX_RAD_S = 0.5


def result_name(result: int) -> str:
    """A MAV_RESULT as its name without the prefix (FAILED, TEMPORARILY_REJECTED ...)."""
    return _RESULT_NAMES.get(result, str(result))


def yaw_rate_reference(out: "GncOutput", nav: NavState) -> float:
    """The heading cascade's yaw-rate reference r_ref (rad/s), else a saturated P law on the heading error."""
    r = out.diag.get("yaw_rate_ref_rad_s")
    if r is not None and math.isfinite(r):
        return float(r)
    g = out.guidance
    if g is None:
        return 0.0
    r = YAW_RATE_GAIN_PER_S * wrap_pi(g.heading_cmd_rad - nav.yaw_rad)
    return max(-YAW_RATE_MAX_RAD_S, min(YAW_RATE_MAX_RAD_S, r))


def los_point(out: "GncOutput", nav: NavState) -> tuple[float, float]:
    """The guidance's target point: lookahead_m ahead of the vehicle along the commanded heading (NE, m)."""
    g = out.guidance
    if g is None:
        return nav.north_m, nav.east_m
    d = g.lookahead_m
    return nav.north_m + d * math.cos(g.heading_cmd_rad), nav.east_m + d * math.sin(g.heading_cmd_rad)


class EventKind(enum.Enum):
    REBOOTED = "rebooted"
    CONTROL_TAKEN = "control taken"
    ENGAGE_FAILED = "engage failed"
    NOTICE = "notice"  # something learnt from the firmware, told and logged; nothing to hold for


@dataclass(frozen=True)
class AutopilotEvent:
    """Something the daemon must answer with HOLD and a STATUSTEXT (a NOTICE: a STATUSTEXT only)."""

    kind: EventKind
    text: str  # says what happened; the daemon splits a long STATUSTEXT into chunks
    detail: str = ""


@dataclass(frozen=True)
class RateThrustSetpoint:
    """Body rates (FRD, rad/s) and collective thrust (0..1, -1..1 with reverse) for SET_ATTITUDE_TARGET."""

    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float
    thrust: float


class Autopilot(ABC):
    """What the daemon needs from an autopilot adapter."""

    identity: AutopilotIdentity | None
    armed: bool
    origin_lat_deg: float | None
    origin_lon_deg: float | None
    nav: NavState | None
    acks: dict[int, int]
    #: the MAVLink dialect its link is decoded with (uvpilot.mavlink.transport.DIALECTS): ArduPilot's
    #: ``ardupilotmega`` for the messages only it sends (EKF_STATUS_REPORT), else ``common``
    dialect: str = "common"

    @abstractmethod
    def handle(self, msg: Any, now_s: float) -> NavState | None:
        """Digest one message from the autopilot; a NavState when it completes a new frame."""

    @abstractmethod
    def forget_frames(self) -> None:
        """Drop the navigation frame (link loss, reboot)."""

    @abstractmethod
    def link_alive(self, now_s: float, timeout_s: float) -> bool:
        """A HEARTBEAT arrived within ``timeout_s``."""

    @abstractmethod
    def arm_command(self, arm: bool, confirmation: int = 0) -> Any:
        """COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM."""

    @abstractmethod
    def request_origin(self) -> Any:
        """COMMAND_LONG MAV_CMD_REQUEST_MESSAGE(GPS_GLOBAL_ORIGIN)."""

    @abstractmethod
    def setpoints(self, out: "GncOutput", nav: NavState, now_s: float) -> list[Any]:
        """The messages carrying one GNC step's decision (``nav`` is the frame it answers)."""

    @abstractmethod
    def neutral(self, now_s: float) -> list[Any]:
        """Stop / hold, or nothing when we have no business commanding the vehicle."""

    @abstractmethod
    def engage(self, now_s: float) -> list[Any]:
        """Start taking control (the mode command may follow from ``periodic``)."""

    @abstractmethod
    def disengage(self, now_s: float) -> list[Any]:
        """Hand the vehicle back (a hold mode of the firmware)."""

    @abstractmethod
    def periodic(self, now_s: float) -> list[Any]:
        """Keep-alive, stream-rate requests and pending mode commands; call about every 0.1 s."""

    @property
    @abstractmethod
    def in_control(self) -> bool:
        """Armed and in the mode we put it in."""

    @property
    @abstractmethod
    def engaging(self) -> bool:
        """Control was asked for and the firmware does not hold the mode yet (the request is being repeated)."""

    @property
    @abstractmethod
    def wanted_mode_name(self) -> str:
        """The name of the firmware mode ``engage`` asks for (for messages)."""

    @abstractmethod
    def pop_events(self) -> list[AutopilotEvent]:
        """Events since the last call (reboot, control taken, engage failed)."""


class MavlinkAutopilot(Autopilot):
    """Telemetry, mode handshake and events shared by the ArduPilot and PX4 adapters.

    Parameters
    ----------
    setpoint:
        One of ``SETPOINT_KINDS`` for the adapter's kind.
    telemetry_rate_hz:
        Rate asked for LOCAL_POSITION_NED and ATTITUDE with MAV_CMD_SET_MESSAGE_INTERVAL.
    reboot_gap_s:
        After a HEARTBEAT gap at least this long, the next boot time says whether the
        autopilot rebooted (it went back) or the link dropped out (it went on).
    mode_timeout_s:
        How long a mode request is repeated while the firmware refuses it or stays silent.
    """

    #: MAV_AUTOPILOT value in the autopilot's HEARTBEAT
    autopilot_type: int = mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA
    mode_names: dict[int, str] = {}

    def __init__(self, setpoint: str, *, telemetry_rate_hz: float = 25.0, reboot_gap_s: float = 2.5,
                 mode_timeout_s: float = MODE_TIMEOUT_S) -> None:
        if not mode_timeout_s > 0:
            raise ValueError("mode_timeout_s must be > 0")
        self.setpoint = setpoint
        self.telemetry_rate_hz = telemetry_rate_hz
        self.reboot_gap_s = reboot_gap_s
        self.mode_timeout_s = mode_timeout_s
        self.identity: AutopilotIdentity | None = None
        self.armed = False
        self.custom_mode: int | None = None
        self.origin_lat_deg: float | None = None
        self.origin_lon_deg: float | None = None
        self.last_heartbeat_s = -math.inf
        self.nav: NavState | None = None
        self.acks: dict[int, int] = {}
        self._att: Any | None = None
        self._last_boot_ms: int | None = None
        self._events: list[AutopilotEvent] = []
        self._want = False          # we asked for control and nobody took it back
        self._held = False          # a HEARTBEAT confirmed our mode since we asked
        self._mode_due_s: float | None = None
        self._mode_tries = 0
        self._engaged_s = 0.0                 # when the present engage began
        self._mode_answer: int | None = None  # the firmware's last answer to our mode request
        self._mode_answers = 0
        self._boot_unconfirmed_s: float | None = None  # a HEARTBEAT after a gap came then; no boot time yet
        self._mode_before_gap: int | None = None
        self._next_hb_s = -math.inf
        self._streams_asked = False
        self.ekf_flags: int | None = None   # EKF_STATUS_REPORT's flags, where the firmware sends it (reads_ekf)
        self._estimate_awaited = False      # a mode request is held back until the position estimate is good

    # ------------------------------------------------------------ firmware specifics
    @property
    @abstractmethod
    def control_mode(self) -> int:
        """The custom mode uvpilot drives in (as in the HEARTBEAT)."""

    @abstractmethod
    def set_mode_command(self, custom_mode: int) -> Any:
        """The COMMAND_LONG that selects ``custom_mode``."""

    @property
    @abstractmethod
    def release_mode(self) -> int:
        """The custom mode handed back on ``disengage``."""

    def mode_name(self, custom_mode: int | None) -> str:
        if custom_mode is None:
            return "unknown"
        return self.mode_names.get(custom_mode, str(custom_mode))

    def _mode_ready(self, now_s: float) -> bool:
        """True when the mode command may be sent now (PX4 waits for its setpoint stream)."""
        return True

    #: the firmware reports its estimator's state in EKF_STATUS_REPORT (ArduPilot), which the mode
    #: request then waits on (:func:`uvpilot.mavlink.ekf_status.position_ok`)
    reads_ekf = False

    @property
    def control_needs_position(self) -> bool:
        """Whether the firmware takes :attr:`control_mode` only with a good position estimate."""
        return True

    def _estimate_short(self) -> bool:
        """The firmware has said (EKF_STATUS_REPORT) that its position estimate is not good enough for our mode;
        without a report (older firmware, the stream not sent) nothing is known and the request goes out."""
        return (self.reads_ekf and self.control_needs_position and self.ekf_flags is not None
                and not position_ok(self.ekf_flags, self.armed))

    # ------------------------------------------------------------ incoming
    def handle(self, msg: Any, now_s: float) -> NavState | None:
        mtype = msg.get_type()
        if mtype == "HEARTBEAT":
            self._heartbeat(msg, now_s)
            return None
        if self.identity is None or msg.get_srcSystem() != self.identity.system_id:
            return None
        if mtype == "GPS_GLOBAL_ORIGIN":
            self.origin_lat_deg = msg.latitude / 1e7
            self.origin_lon_deg = msg.longitude / 1e7
        elif mtype == "COMMAND_ACK":
            self.acks[msg.command] = msg.result
            if msg.command == mavlink2.MAV_CMD_DO_SET_MODE:
                self._mode_acked(int(msg.result), now_s)
        elif mtype == "ATTITUDE":
            if self._boot_time(msg.time_boot_ms):
                self._att = msg
        elif mtype == "LOCAL_POSITION_NED":
            if self._boot_time(msg.time_boot_ms):
                return self._frame(msg)
        elif mtype == "SYSTEM_TIME":
            self._boot_time(msg.time_boot_ms)
        elif mtype == "EKF_STATUS_REPORT" and self.reads_ekf:
            self.ekf_flags = int(msg.flags)
        return None

    def _heartbeat(self, msg: Any, now_s: float) -> None:
        if msg.autopilot != self.autopilot_type or msg.type == mavlink2.MAV_TYPE_GCS:
            return  # a ground station, a companion, or another kind of autopilot
        ident = AutopilotIdentity(msg.get_srcSystem(), msg.get_srcComponent(), msg.type, msg.autopilot)
        if self.identity is not None and ident.system_id != self.identity.system_id:
            return
        if self.identity is not None and now_s - self.last_heartbeat_s >= self.reboot_gap_s \
                and self._boot_unconfirmed_s is None:
            # silent for a while: a dropout or a reboot; the next time_boot_ms tells which
            self._boot_unconfirmed_s = now_s
            self._mode_before_gap = self.custom_mode
        self.identity = ident
        self.last_heartbeat_s = now_s
        self.armed = bool(msg.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED)
        previous, self.custom_mode = self.custom_mode, int(msg.custom_mode)
        if self._boot_unconfirmed_s is None:
            self._judge_mode(previous)

    def _judge_mode(self, previous: int | None) -> None:
        """Our mode confirmed, or taken from us (the HEARTBEAT's mode left it without our asking)."""
        if not self._want:
            return
        if self.custom_mode == self.control_mode:
            self._held = True
            self._mode_due_s = None
        elif self._held and previous == self.control_mode:
            self._want = self._held = False
            self._mode_due_s = None
            name = self.mode_name(self.custom_mode)
            self._events.append(AutopilotEvent(
                EventKind.CONTROL_TAKEN, f"mode taken: {name}",
                f"the autopilot left {self.mode_name(self.control_mode)} for {name} without our asking"))

    def _boot_time(self, t_ms: int) -> bool:
        """Track time_boot_ms; a fall of more than a second is a reboot. Always True (the message is used)."""
        last = self._last_boot_ms
        if last is not None and t_ms + _BOOT_BACKWARDS_MS < last:
            self._last_boot_ms = t_ms
            self._boot_unconfirmed_s = None
            self._rebooted(f"boot time went back from {last / 1000:.1f} s to {t_ms / 1000:.1f} s")
            return True
        self._last_boot_ms = t_ms if last is None else max(last, t_ms)
        if self._boot_unconfirmed_s is not None:
            self._boot_unconfirmed_s = None  # the boot time went on: the link dropped out, no reboot
            self._judge_mode(self._mode_before_gap)
        return True

    def _rebooted(self, why: str) -> None:
        self.forget_frames()
        self.ekf_flags = None  # a new boot estimates afresh
        self._streams_asked = False  # a rebooted autopilot forgets our stream rates
        if self._want:
            self._want = self._held = False
            self._mode_due_s = None
            self._events.append(AutopilotEvent(EventKind.REBOOTED, "autopilot rebooted", f"autopilot rebooted: {why}"))

    def _frame(self, p: Any) -> NavState | None:
        a = self._att
        if a is None or abs(int(p.time_boot_ms) - int(a.time_boot_ms)) > _ATT_MAX_AGE_MS:
            return None
        if self.nav is not None and int(round(self.nav.t_s * 1000)) == p.time_boot_ms:
            return None
        self.nav = nav_from_mavlink(p, a)
        return self.nav

    def forget_frames(self) -> None:
        self._att = None
        self.nav = None

    def link_alive(self, now_s: float, timeout_s: float) -> bool:
        return now_s - self.last_heartbeat_s <= timeout_s

    def pop_events(self) -> list[AutopilotEvent]:
        ev, self._events = self._events, []
        return ev

    @property
    def in_control(self) -> bool:
        return self._want and self._held and self.armed and self.custom_mode == self.control_mode

    @property
    def wants_control(self) -> bool:
        return self._want

    @property
    def engaging(self) -> bool:
        return self._want and not self._held

    @property
    def wanted_mode_name(self) -> str:
        return self.mode_name(self.control_mode)

    # ------------------------------------------------------------ outgoing
    def _target(self) -> tuple[int, int]:
        if self.identity is None:
            return 0, 0
        return self.identity.system_id, self.identity.component_id

    def _boot_ms(self, nav: NavState | None) -> int:
        return int(round(nav.t_s * 1000)) if nav is not None else 0

    def arm_command(self, arm: bool, confirmation: int = 0) -> Any:
        return arm_disarm_command(self._target(), arm, confirmation)

    def request_origin(self) -> Any:
        return request_origin_command(self._target())

    def message_interval(self, msg_id: int, rate_hz: float) -> Any:
        ts, tc = self._target()
        return mavlink2.MAVLink_command_long_message(
            ts, tc, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0, float(msg_id), 1e6 / rate_hz, 0, 0, 0, 0, 0)

    def engage(self, now_s: float) -> list[Any]:
        self._want = True
        self._held = self.custom_mode == self.control_mode
        self._mode_tries = self._mode_answers = 0
        self._mode_answer = None
        self._engaged_s = now_s
        self._mode_due_s = None if self._held else now_s
        return self._mode_step(now_s)

    def disengage(self, now_s: float) -> list[Any]:
        was = self._want
        self._want = self._held = False
        self._mode_due_s = None
        if not was or self.identity is None or self.custom_mode != self.control_mode:
            return []
        return [self.set_mode_command(self.release_mode)]

    def _mode_acked(self, result: int, now_s: float) -> None:
        """The firmware's answer to our mode request: a refusal for now brings the next request closer."""
        if not self._want or self._held or self._mode_due_s is None:
            return  # an answer to the hand-back, or to a request already confirmed
        self._mode_answer = result
        self._mode_answers += 1
        if result in (mavlink2.MAV_RESULT_DENIED, mavlink2.MAV_RESULT_UNSUPPORTED):
            self._give_up(now_s, f"the autopilot answered {result_name(result)}")
        elif result in (mavlink2.MAV_RESULT_FAILED, mavlink2.MAV_RESULT_TEMPORARILY_REJECTED):
            self._mode_due_s = min(self._mode_due_s, now_s + _MODE_REFUSED_RETRY_S)

    def _give_up(self, now_s: float, why: str) -> None:
        self._want = False
        self._mode_due_s = None
        want = self.mode_name(self.control_mode)
        self._events.append(AutopilotEvent(
            EventKind.ENGAGE_FAILED, f"no {want}: {why}",
            f"autopilot stayed in {self.mode_name(self.custom_mode)}: {why} (asked for {want})"))

    def _mode_step(self, now_s: float) -> list[Any]:
        if self._mode_due_s is None:
            return []
        if now_s - self._engaged_s >= self.mode_timeout_s:
            n, within = self._mode_tries, f"{self.mode_timeout_s:g} s"
            asked = f"{n} request{'s' if n != 1 else ''} in {within}"
            if self._mode_answer is None and self._estimate_short():
                assert self.ekf_flags is not None
                why = (f"its position estimate was not good within {within} "
                       f"(EKF_STATUS_REPORT {describe_flags(self.ekf_flags)})")
            elif self._mode_answer is None:
                why = f"no answer to {asked}" if n else f"no request could be sent in {within}"
            elif self._mode_answer == mavlink2.MAV_RESULT_ACCEPTED:
                why = f"accepted but still {self.mode_name(self.custom_mode)} after {asked}"
            else:
                why = f"the autopilot answered {result_name(self._mode_answer)} to {asked}"
            self._give_up(now_s, why)
            return []
        if now_s < self._mode_due_s or not self._mode_ready(now_s) or self.identity is None:
            return []
        if self._estimate_short():
            if not self._estimate_awaited:
                self._estimate_awaited = True
                assert self.ekf_flags is not None
                self._events.append(AutopilotEvent(
                    EventKind.NOTICE, f"waiting for the autopilot's position estimate before asking for "
                                      f"{self.mode_name(self.control_mode)} (EKF_STATUS_REPORT "
                                      f"{describe_flags(self.ekf_flags)})"))
            return []
        if self._estimate_awaited:
            self._estimate_awaited = False
            self._events.append(AutopilotEvent(
                EventKind.NOTICE, f"the autopilot's position estimate is good: asking for "
                                  f"{self.mode_name(self.control_mode)}"))
        self._mode_tries += 1
        self._mode_due_s = now_s + _MODE_RETRY_S
        return [self.set_mode_command(self.control_mode)]

    def periodic(self, now_s: float) -> list[Any]:
        out: list[Any] = []
        if now_s >= self._next_hb_s:
            self._next_hb_s = now_s + _HEARTBEAT_PERIOD_S
            out.append(mavlink2.MAVLink_heartbeat_message(
                mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
                mavlink2.MAV_STATE_ACTIVE, 3))
        if self.identity is not None and not self._streams_asked:
            self._streams_asked = True
            out += [self.message_interval(mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED, self.telemetry_rate_hz),
                    self.message_interval(mavlink2.MAVLINK_MSG_ID_ATTITUDE, self.telemetry_rate_hz)]
            if self.reads_ekf:
                out.append(self.message_interval(EKF_STATUS_REPORT_ID, _EKF_RATE_HZ))
        if self._boot_unconfirmed_s is not None and now_s - self._boot_unconfirmed_s >= _BOOT_CONFIRM_S:
            self._boot_unconfirmed_s = None  # no boot time came: judge the HEARTBEAT's mode on its own
            self._judge_mode(self._mode_before_gap)
        out += self._mode_step(now_s)
        return out

    # ------------------------------------------------------------ setpoint helpers
    def _local_ned(self, nav: NavState | None, mask: int, *, frame: int = mavlink2.MAV_FRAME_LOCAL_NED,
                   x: float = 0.0, y: float = 0.0, z: float = 0.0, vx: float = 0.0, vy: float = 0.0,
                   vz: float = 0.0, yaw: float = 0.0, yaw_rate: float = 0.0) -> Any:
        ts, tc = self._target()
        return mavlink2.MAVLink_set_position_target_local_ned_message(
            self._boot_ms(nav), ts, tc, frame, mask, x, y, z, vx, vy, vz, 0.0, 0.0, 0.0, yaw, yaw_rate)

    def _attitude_target(self, nav: NavState | None, mask: int, q: tuple[float, float, float, float],
                         rates: tuple[float, float, float], thrust: float) -> Any:
        ts, tc = self._target()
        return mavlink2.MAVLink_set_attitude_target_message(
            self._boot_ms(nav), ts, tc, mask, list(q), rates[0], rates[1], rates[2], thrust)


class LocalNedAutopilot(MavlinkAutopilot):
    """A multirotor firmware driven by LOCAL_NED velocity + yaw or position targets (ArduCopter, PX4).

    ``setpoint: velocity_yaw`` sends vx = U_d cos(psi_d), vy = U_d sin(psi_d), vz = 0,
    yaw = psi_d (type_mask 2503); ``setpoint: position`` sends the guidance's LOS point
    at the down position held since engaging, yaw = psi_d (type_mask 2552); neutral is
    a zero-velocity target (type_mask 3527). Subclasses give the modes, the thrust range
    of ``rate_thrust`` and, through ``_on_stream``, what a streamed setpoint means to them.
    """

    #: name of the firmware in error messages
    firmware_name = "multirotor"
    #: lower bound of SET_ATTITUDE_TARGET's thrust (0 without reverse thrust, -1 with)
    min_thrust = 0.0

    def __init__(self, setpoint: str = "velocity_yaw", *, telemetry_rate_hz: float = 25.0,
                 reboot_gap_s: float = 2.5, mode_timeout_s: float = MODE_TIMEOUT_S) -> None:
        if setpoint not in ("velocity_yaw", "position"):
            raise ValueError(f"unknown {self.firmware_name} setpoint {setpoint!r}")
        super().__init__(setpoint, telemetry_rate_hz=telemetry_rate_hz, reboot_gap_s=reboot_gap_s,
                         mode_timeout_s=mode_timeout_s)
        self._hold_down_m: float | None = None

    def _on_stream(self, now_s: float) -> None:
        """A setpoint or neutral target goes out at ``now_s`` (PX4 counts its stream here)."""

    def engage(self, now_s: float) -> list[Any]:
        self._hold_down_m = self.nav.down_m if self.nav is not None else None
        return super().engage(now_s)

    def setpoints(self, out: "GncOutput", nav: NavState, now_s: float) -> list[Any]:
        g = out.guidance
        if g is None or g.finished:
            return self.neutral(now_s)
        self._on_stream(now_s)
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
        """SET_ATTITUDE_TARGET with body rates and thrust (attitude ignored); thrust clamped to [min_thrust, 1]."""
        thrust = max(self.min_thrust, min(1.0, sp.thrust))
        return self._attitude_target(nav if nav is not None else self.nav, MASK_RATES_THRUST, (1.0, 0.0, 0.0, 0.0),
                                     (sp.roll_rate_rad_s, sp.pitch_rate_rad_s, sp.yaw_rate_rad_s), thrust)

    def neutral(self, now_s: float) -> list[Any]:
        if not self.wants_control or self.identity is None:
            return []
        self._on_stream(now_s)
        return [self._local_ned(self.nav, MASK_VEL_3D)]


Autopilot.register(ActuatorAutopilot)  # it cannot subclass: this module imports it
