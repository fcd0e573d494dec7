"""The vehicle's supervisor: modes, arming, mission execution, the MAV_CMD table and failsafe reactions.

Pure, as the mission server and the autopilot adapters are: :meth:`Supervisor.handle`
takes one event (:mod:`uvpilot.supervisor.events`) and the time, and returns the actions
the daemon must carry out (send to the ground stations or the autopilot, store the
mission, log). No asyncio, no socket, no clock read, no file.

Its collaborators are passed in: the vehicle kind (asked, never named), the autopilot
adapter (messages in, messages out), the GNC pipeline of the kind, and the mission server
it builds. It steps the pipeline on each navigation frame (lockstep) or control tick (real
time), and the failsafe monitor (:mod:`uvpilot.supervisor.failsafe`) once the autopilot has
been heard: every monitor tick, and in lockstep its vehicle causes (fence, battery, actuator) on
the frames' simulated time instead (:mod:`uvpilot.supervisor.monitor_clock`). A failsafe's
reaction (continue, return, hold, land, stop thrust) follows docs/mavlink.md "Failsafes"; a
vehicle that can land lands instead of stopping its thrust in the air, lands at home at the
end of a return, and descends blind while it has no navigation
(:mod:`uvpilot.supervisor.quad_landing`).

A formation member (``formation:`` in its configuration) sends its own state to its peers on
every navigation frame and monitor tick (:class:`~uvpilot.supervisor.events.SendPeers`) and
keeps theirs (:class:`~uvpilot.supervisor.events.FromPeer`); in FOLLOW its
:class:`~uvpilot.supervisor.formation_follow.FormationFollow` gives the pipeline's ``follow``
its references. In lockstep a frame's FOLLOW step waits for the neighbours' states of that
frame (:class:`~uvpilot.supervisor.events.AwaitNeighbours`), as the in-process world exchanges
every state before any vehicle steps. Neighbours silent past the formation's timeout: the
member holds its last speed and heading (STATUSTEXT warning, MAV_STATE_CRITICAL); silent
for ``hold_s`` more: it is lost (STATUSTEXT critical) and takes the formation's lost action,
loiter (HOLD, the kind's hold) or return (RTL).

A ground-station command that hands the vehicle to the GNC (MISSION_START, a mode, a return,
a reposition) while the firmware does not hold uvpilot's mode yet (ArduPilot refuses GUIDED
until its position estimate is good) is answered MAV_RESULT_IN_PROGRESS (progress 255,
unknown), again once a second, and then with the outcome: ACCEPTED when the autopilot holds
the mode, FAILED when the adapter gave up (its STATUSTEXT says what the firmware answered) or
another command or a failsafe changed the mode meanwhile.

Arming waits for the autopilot: the arm command goes out with an
:class:`~uvpilot.supervisor.events.AwaitAutopilotAck`, and the ground station's
COMMAND_ACK follows the :class:`~uvpilot.supervisor.events.AutopilotAnswered` or
:class:`~uvpilot.supervisor.events.AutopilotSilent` the daemon delivers.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.wording import counted
from uvpilot import __version__
from uvpilot.config import ServiceConfig
from uvpilot.geo import geodetic_from_ned, ned_from_geodetic
from uvpilot.guidance.geofence import Geofence
from uvpilot.guidance.quad_reference import QuadRoute
from uvpilot.guidance.route import Route
from uvpilot.mavlink import telemetry
from uvpilot.mavlink.actuator_autopilot import ActuatorAutopilot
from uvpilot.mavlink.autopilot import Autopilot, AutopilotEvent, EventKind
from uvpilot.mavlink.fence_items import fence_from_items
from uvpilot.mavlink.ftp_refusal import ftp_reply
from uvpilot.mavlink.mission_items import HOME_SEQ, UploadCheck, home_item_of
from uvpilot.mavlink.mission_protocol import MissionServer
from uvpilot.mavlink.param_protocol import param_capabilities
from uvpilot.mavlink.peer_state import PeerAssembler, peer_messages
from uvpilot.formation.member import FOLLOWING, HOLDING, LOST
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.models.signals import MotorCommand, NavState
from uvpilot.models.vessel import VesselParams
from uvpilot.supervisor.formation_follow import FormationFollow
from uvpilot.supervisor.fault_telemetry import FaultTelemetry
from uvpilot.supervisor.health import HealthFacts, sensor_bits
from uvpilot.supervisor.streams import StreamSchedule, vehicle_intervals_s
from uvpilot.sitl.trace import decision_columns
from uvpilot.supervisor.events import (Action, AnswerGcs, AutopilotAnswered, AutopilotSilent, AwaitAutopilotAck,
                                       AwaitNeighbours, ControlTick, Counted, Event, FailsafeDecided, FromAutopilot,
                                       FromGcs, FromPeer, LogLine, MissionLoaded, MonitorTick, NeighboursWaited,
                                       PersistMission, RecordGncRow, Resynthesize, SendAutopilot, SendGcs, SendPeers,
                                       ShuttingDown, StatusText, TelemetryTick)
from uvpilot.supervisor.failsafe import (RESUMES_ON_CLEAR, Action as FsAction, Cause, FailsafeDecision,
                                         FailsafeInputs, FailsafeMonitor)
from uvpilot.supervisor.monitor_clock import VEHICLE_CAUSES, MonitorClock
from uvpilot.supervisor.quad_landing import BlindDescent, land_here_route, nav_on_ground, return_and_land_route
from uvpilot.vehicles.modes import Mode, decode_set_mode, encode_custom_mode
from uvpilot.vehicles.resynthesis import take_resynthesis

__all__ = ["Supervisor", "CommandArgs", "companion_heartbeat", "STEERED", "AP_ACK_WAIT_S"]

#: how long an arm or disarm waits for the autopilot's COMMAND_ACK
AP_ACK_WAIT_S = 0.4
#: a command waiting on the autopilot's mode is told IN_PROGRESS this often (MAVSDK waits 1.5 s for the next)
PROGRESS_PERIOD_S = 1.0
#: when no waiting message has been said yet, or again this long after the last one
_WAITING_PERIOD_S = 10.0
#: the companion's own HEARTBEAT on the autopilot link, as often as the autopilot sends its own
AP_HEARTBEAT_PERIOD_S = 1.0
#: ground stations whose last HEARTBEAT is kept (to answer a new one at once); past it the silent are forgotten
_MAX_GCS_REMEMBERED = 32
#: modes in which the GNC steers the vehicle
STEERED = frozenset({Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.LAND, Mode.FOLLOW})
#: a DO_REPOSITION target farther than this from the origin is refused (the flat-earth map is local)
_MAX_REPOSITION_M = 100_000.0
_ACCEPTED = mavlink2.MAV_RESULT_ACCEPTED
_DENIED = mavlink2.MAV_RESULT_DENIED
_TEMP_REJECTED = mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
_UNSUPPORTED = mavlink2.MAV_RESULT_UNSUPPORTED
_ARM = mavlink2.MAV_CMD_COMPONENT_ARM_DISARM


def companion_heartbeat() -> Any:
    """The companion computer's HEARTBEAT on the autopilot link: an onboard controller, no autopilot of its own."""
    return mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID,
                                              0, 0, mavlink2.MAV_STATE_ACTIVE, 3)


@dataclass
class _PendingCommand:
    """A ground station's command answered IN_PROGRESS until the autopilot holds the mode it started."""

    command: int
    params: tuple[float, ...]
    system: int
    component: int
    mode: Mode
    next_progress_s: float


@dataclass(frozen=True)
class CommandArgs:
    """One COMMAND_LONG / COMMAND_INT: its seven parameters (COMMAND_INT's x, y as floats, still degE7)."""

    msg: Any
    command: int
    p: tuple[float, ...]

    @classmethod
    def of(cls, msg: Any) -> "CommandArgs":
        if msg.get_type() == "COMMAND_INT":
            p = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        else:
            p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        return cls(msg, int(msg.command), p)

    @property
    def is_int(self) -> bool:
        return self.msg is not None and self.msg.get_type() == "COMMAND_INT"


class Supervisor:
    """Modes, arming, mission execution, commands and failsafe reactions of one vehicle.

    Parameters
    ----------
    config
        The service configuration (kind, rates, speeds, failsafe actions, fence, lockstep).
    vessel
        The kind's parameters (a boat's vessel, a quadrotor's airframe).
    autopilot
        The autopilot adapter of the link (:func:`uvpilot.mavlink.autopilot.build_autopilot`).
    pipeline
        The kind's GNC pipeline (``config.kind.pipeline(vessel, config)``).
    """

    def __init__(self, config: ServiceConfig, vessel: VesselParams | QuadrotorParams, autopilot: Autopilot,
                 pipeline: Any) -> None:
        self.cfg = config
        self.vessel = vessel
        self.kind = config.kind
        self.ap = autopilot
        self.gnc = pipeline
        self.home_item = home_item_of(config.mode_encoding)  # item 0 is home (ArduPilot's convention)
        self.upload_check = UploadCheck(self.kind.accept_item(), home_item=self.home_item)
        self.missions = MissionServer(system_id=config.system_id, component_id=config.component_id,
                                      accept_item=self.upload_check, home_item=self.home_item)
        self.streams = StreamSchedule(vehicle_intervals_s(config.telemetry.fault_rate_hz))
        self.fault_telemetry = FaultTelemetry()
        self.failsafe = FailsafeMonitor(config.failsafe)
        self.monitor_clock = MonitorClock(simulated=config.lockstep)  # which clock each failsafe cause reads
        self.period_s = 1.0 / config.rate_hz
        self.record_rows = bool(config.log_dir)
        self._flown_since_armed = False  # in lockstep the world waits for the first flown step (_world_waits)
        self._mode = Mode.HOLD
        self.mission_state = mavlink2.MISSION_STATE_NO_MISSION
        self.ap_lost = True
        self.ap_seen = False
        self.route: Route | QuadRoute | None = None  # the mission route being flown in AUTO
        self.last_out: Any | None = None
        self.home_ne = (0.0, 0.0)
        self.home_down_m = 0.0
        self.home_set = False  # from the first valid position fix, re-set at arming
        self._home_told = False  # HOME_POSITION sent once home and the origin are both known
        self.guided_speed_mps = config.default_speed_mps
        self.failsafe_action = FsAction.CONTINUE
        self.fs_active: frozenset[Cause] = frozenset()
        self.fs_stop = False  # a STOP_THRUST failsafe is in force: neutral demand in any mode
        self.fs_stop_causes: set[Cause] = set()
        self.last_gcs_heartbeat_s = -math.inf
        self._gcs_heard_s: dict[tuple[int, int], float] = {}  # (system, component) of a ground station -> heard
        self.last_nav_rx_s = -math.inf
        self._frame_in_event = False  # the event being handled carried a navigation frame (handled())
        self.battery_fraction = 1.0  # until the autopilot reports one: not monitored
        self._fence: Geofence | None = None
        self._fence_key: tuple[Any, ...] | None = None
        self._fence_last_m = math.inf  # clearance at the last known position
        # landing vehicles: the landing route a failsafe started, the blind descent while navigation is gone
        self.fs_land_route: QuadRoute | None = None
        self.blind = BlindDescent(vessel) if self.kind.can_land else None  # type: ignore[arg-type]
        self.blind_active = False
        self.last_flown_nav: NavState | None = None  # the last navigation frame flown on
        self._pwm_at_nav: np.ndarray | None = None  # the PWMs in force when that frame came
        self._pwm_since_nav: list[np.ndarray] = []  # the PWMs sent since, for the blind descent's prediction
        self._next_ap_heartbeat_s = -math.inf
        self._pending_arm: tuple[bool, Any] | None = None  # (arm, the GCS command) waiting on the autopilot
        self._requested: list[int] = []  # messages a REQUEST_MESSAGE asked for, sent after its ACK
        self._pending: _PendingCommand | None = None  # answered IN_PROGRESS, the outcome still to tell
        self._waiting_said_s: float | None = None  # when "waiting for autopilot HEARTBEAT" was last said
        self._now_s = 0.0
        self._out: list[Action] = []
        fcfg = config.formation
        self.formation: FormationFollow | None = None
        if fcfg is not None:
            limits = self.kind.follow_limits(vessel, config) if fcfg.follows and self.kind.can_follow else None
            self.formation = FormationFollow(fcfg, config.system_id, limits, self.period_s)
        self._peer_pairs = PeerAssembler()
        self._follow_pending: NavState | None = None  # lockstep: the frame whose FOLLOW step waits on neighbours
        self.formation_status = FOLLOWING
        self.formation_alert = False  # holding, or lost and taking the lost action: MAV_STATE_CRITICAL
        self._on_event: dict[type, Callable[[Any], None]] = {
            FromGcs: self._on_gcs, FromAutopilot: self._on_autopilot, ControlTick: self._on_control_tick,
            MonitorTick: self._on_monitor_tick, TelemetryTick: self._on_telemetry_tick,
            FailsafeDecided: self._on_failsafe_decided,
            AutopilotAnswered: self._on_autopilot_answered, AutopilotSilent: self._on_autopilot_silent,
            MissionLoaded: self._on_mission_loaded, ShuttingDown: self._on_shutting_down,
            FromPeer: self._on_peer, NeighboursWaited: self._on_neighbours_waited,
        }
        self._commands: dict[int, Callable[[CommandArgs], int | None]] = {
            mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH: self._cmd_return_to_launch,
            mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT: self._cmd_set_mission_current,
            mavlink2.MAV_CMD_DO_CHANGE_SPEED: self._cmd_change_speed,
            mavlink2.MAV_CMD_DO_REPOSITION: self._cmd_reposition,
            mavlink2.MAV_CMD_COMPONENT_ARM_DISARM: self._cmd_arm_disarm,
            mavlink2.MAV_CMD_MISSION_START: self._cmd_mission_start,
            mavlink2.MAV_CMD_DO_SET_MODE: self._cmd_set_mode,
            mavlink2.MAV_CMD_DO_PAUSE_CONTINUE: self._cmd_pause_continue,
            mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL: self._cmd_message_interval,
            mavlink2.MAV_CMD_REQUEST_MESSAGE: self._cmd_request_message,
            mavlink2.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._cmd_request_message,
            mavlink2.MAV_CMD_GET_HOME_POSITION: self._cmd_request_message,
        }
        if self.kind.can_land:  # elsewhere NAV_LAND is UNSUPPORTED, as any command not in the table
            self._commands[mavlink2.MAV_CMD_NAV_LAND] = self._cmd_land

    # ------------------------------------------------------------ the interface
    def handle(self, event: Event, now_s: float) -> list[Action]:
        """Digest one event at ``now_s`` (the daemon's monotonic clock); return the actions, in order.

        A handler that raises on a malformed message leaves what it decided before the error
        in :meth:`take_actions`, for the daemon to carry out as the old daemon did.
        """
        self._now_s = now_s
        self._out = []
        self._frame_in_event = False
        self._on_event[type(event)](event)
        return self.take_actions()

    def handled(self, now_s: float) -> None:
        """The daemon has carried out the last event's actions by ``now_s`` (its monotonic clock).

        In lockstep, after a navigation frame, the wait for the next one (``nav_stale_s``) starts here:
        the world sends it only once it has this step's demand, so a step of ours that took long (an
        import, a starved core) is not the autopilot falling silent. In real time frames come on the
        autopilot's own clock, and the wait counts from the last one's arrival.
        """
        if self.cfg.lockstep and self._frame_in_event:
            self.last_nav_rx_s = max(self.last_nav_rx_s, now_s)
        self._frame_in_event = False

    def take_actions(self) -> list[Action]:
        """The actions decided since the last call (and clear them)."""
        out, self._out = self._out, []
        return out

    def at(self, now_s: float) -> "Supervisor":
        """Set the time for a direct call of one of the methods below (tests, the daemon's thin wrappers)."""
        self._now_s = now_s
        return self

    @property
    def commands(self) -> frozenset[int]:
        """The MAV_CMD ids this vehicle handles (any other is answered UNSUPPORTED)."""
        return frozenset(self._commands)

    @property
    def mode(self) -> Mode:
        return self._mode

    @mode.setter
    def mode(self, mode: Mode) -> None:
        """A new mode is told at once: a HEARTBEAT now, so a mission shorter than the 1 s beat is still seen."""
        if mode == self._mode:
            return
        self._mode = mode
        self._send_gcs(self.heartbeat())

    def command_for_us(self, msg: Any) -> bool:
        """A COMMAND_LONG / COMMAND_INT addressed to this vehicle (or broadcast)."""
        return msg.get_type() in ("COMMAND_LONG", "COMMAND_INT") and self._for_us(msg)

    def ack_for_us(self, msg: Any) -> bool:
        """A COMMAND_ACK from the autopilot answers us (or is broadcast, 0, as MAVLink 1 senders leave it)."""
        ts, tc = getattr(msg, "target_system", 0), getattr(msg, "target_component", 0)
        return ts in (0, self.cfg.system_id) and tc in (0, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER)

    def reported_mission_state(self) -> int:
        """MISSION_STATE as told in MISSION_CURRENT (NO_MISSION whenever there are no items)."""
        if not self.missions.items:
            return mavlink2.MISSION_STATE_NO_MISSION
        return self.mission_state

    # ------------------------------------------------------------ output helpers
    def _send_gcs(self, msg: Any) -> None:
        self._out.append(SendGcs(msg))

    def _send_ap(self, msgs: list[Any]) -> None:
        if msgs:
            self._out.append(SendAutopilot(tuple(msgs)))

    def _statustext(self, severity: int, text: str) -> None:
        self._out.append(StatusText(severity, text))  # the daemon splits a long text into chunks

    def _persist(self) -> None:
        self._out.append(PersistMission())

    def _send_neutral(self) -> None:
        if self.ap.identity is not None:
            self._send_ap(self.ap.neutral(self._now_s))

    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.cfg.system_id) and tc in (0, self.cfg.component_id)

    # ------------------------------------------------------------ events
    def _on_mission_loaded(self, ev: MissionLoaded) -> None:
        """Seed the mission server from the store; the vehicle stays in HOLD until an explicit start."""
        if ev.error:
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: {ev.report or 'stored mission unreadable'}"
                                                            f"{'; none loaded' if ev.report else ', none loaded'}")
            return
        if ev.fence:
            try:
                self.missions.seed_fence(list(ev.fence))
            except ValueError as exc:
                self._out.append(LogLine(logging.ERROR, f"stored fence not loaded: {exc}"))
        if not ev.items:
            return
        self.missions.seed(list(ev.items), ev.current_seq)
        self.mission_state = mavlink2.MISSION_STATE_PAUSED if ev.current_seq > 0 else \
            mavlink2.MISSION_STATE_NOT_STARTED
        what = ev.report or f"mission, {len(ev.items)} items"
        self._statustext(mavlink2.MAV_SEVERITY_NOTICE, f"uvpilot: restored {what}, current {ev.current_seq}")

    def _on_shutting_down(self, ev: ShuttingDown) -> None:
        self._finish_pending(mavlink2.MAV_RESULT_FAILED)
        self._send_neutral()
        self._send_ap(self.ap.disengage(self._now_s))
        self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: shutting down, thrust stopped")

    def _on_autopilot(self, ev: FromAutopilot) -> None:
        msg, now = ev.msg, self._now_s
        if msg.get_type() == "COMMAND_ACK" and not self.ack_for_us(msg):
            return  # an answer to another companion's command
        nav = self.ap.handle(msg, now)
        self._note_autopilot(msg, now)
        if not self.ap_seen and self.ap.identity is not None:
            self.ap_seen = True
            self.last_nav_rx_s = max(self.last_nav_rx_s, now)  # nav_stale_s of grace for the first frame
            self._send_ap([self.ap.request_origin()])
        if nav is not None:
            self._send_own_state(nav)
            if not self.home_set and nav.is_finite():
                self._set_home(nav)  # the first valid position fix, as ArduPilot and PX4 do
        if not self._home_told and self.home_set:
            self._tell_home()
        if self._pending is not None and msg.get_type() == "HEARTBEAT":
            self._resolve_pending()  # the HEARTBEAT that shows our mode answers the command at once
        if nav is not None and self.cfg.lockstep:
            if self.ap_seen and self.monitor_clock.frame_tick(nav.t_s):  # the vehicle causes, on simulated time
                self._apply_failsafe(self.failsafe.step(self._failsafe_inputs(nav.t_s), VEHICLE_CAUSES))
            if self.mode == Mode.FOLLOW:
                self._follow_frame(nav)
            else:
                self._gnc_step(nav, self.period_s)

    def _on_control_tick(self, ev: ControlTick) -> None:
        if self.ap_lost:
            if not self.blind_step(ev.dt_s):
                self._send_neutral()  # reaches the autopilot if only its downlink died
            return
        nav = self.ap.nav
        if nav is not None:
            self._gnc_step(nav, ev.dt_s)

    def _on_monitor_tick(self, ev: MonitorTick) -> None:
        now = self._now_s
        if self.ap_seen:  # before the first autopilot HEARTBEAT the vehicle is booting: nothing to guard
            self._apply_failsafe(self.failsafe.step(self._failsafe_inputs(now), self.monitor_clock.wall_causes))
            if self.monitor_clock.standing_tick(self.ap.armed) and self.ap.nav is not None:
                self._apply_failsafe(self.failsafe.step(self._failsafe_inputs(self.ap.nav.t_s), VEHICLE_CAUSES))
        self._send_ap(self._with_heartbeat(self.ap.periodic(now), now))
        if self.ap.nav is not None:
            self._send_own_state(self.ap.nav)  # again: a peer that started late still hears this frame
        for aev in self.ap.pop_events():
            self._on_autopilot_event(aev)
        self._resolve_pending()
        self._say_waiting(now)
        for m in self.missions.poll(now):
            self._send_gcs(m)

    def _say_waiting(self, now: float) -> None:
        """Before the first autopilot HEARTBEAT, say what the daemon waits for (at once, then every 10 s)."""
        if self.ap_seen:
            return
        if self._waiting_said_s is None or now - self._waiting_said_s >= _WAITING_PERIOD_S:
            self._waiting_said_s = now
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE,
                             f"uvpilot: waiting for autopilot HEARTBEAT on {self.cfg.autopilot.url}")

    def _with_heartbeat(self, msgs: list[Any], now: float) -> list[Any]:
        """One companion HEARTBEAT a second on the autopilot link from the start, so a listening autopilot
        learns where we are; an adapter that composes its own (a firmware's) is left to send it."""
        if any(m.get_type() == "HEARTBEAT" for m in msgs):
            self._next_ap_heartbeat_s = now + AP_HEARTBEAT_PERIOD_S
        elif now >= self._next_ap_heartbeat_s:
            self._next_ap_heartbeat_s = now + AP_HEARTBEAT_PERIOD_S
            msgs = [companion_heartbeat(), *msgs]
        return msgs

    def _on_telemetry_tick(self, ev: TelemetryTick) -> None:
        for msg_id in self.streams.due(self._now_s):
            self._send_stream(msg_id)

    def _on_autopilot_event(self, ev: AutopilotEvent) -> None:
        """Rebooted, control taken or engage failed: hold, report, and do not take control back."""
        if ev.kind == EventKind.NOTICE:
            self._statustext(mavlink2.MAV_SEVERITY_INFO, f"uvpilot: {ev.text}")
            return
        self._out.append(LogLine(logging.WARNING, f"autopilot: {ev.detail}"))
        if self.mode in STEERED:
            if self.mode == Mode.AUTO:
                self.mission_state = mavlink2.MISSION_STATE_PAUSED
            self.mode = Mode.HOLD
            self.gnc.stop()
            self._send_mission_current()
        self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, f"uvpilot: {ev.text}, holding")

    # ------------------------------------------------------------ ground stations
    def _on_gcs(self, ev: FromGcs) -> None:
        msg = ev.msg
        mtype = msg.get_type()
        if mtype == "HEARTBEAT":
            if msg.type == mavlink2.MAV_TYPE_GCS:
                self._note_gcs(msg)
        elif mtype.startswith("MISSION_"):
            self._on_mission_message(msg)
        elif mtype == "FILE_TRANSFER_PROTOCOL":
            reply = ftp_reply(msg, self.cfg.system_id, self.cfg.component_id)  # no files: refused at once
            if reply is not None:
                self._send_gcs(reply)
        elif self.command_for_us(msg):
            self._requested = []
            args = CommandArgs.of(msg)
            if self._repeats_pending(msg, args):
                self._send_progress()  # a resend of the command in progress: it goes on, told again
                return
            result = self.run_command(args)
            if result == _ACCEPTED and self.mode in STEERED and self.ap.engaging:
                self._begin_pending(msg, args)
            elif result is not None:  # None: the answer waits on the autopilot
                self._answer(msg, result)
        elif mtype == "SET_MODE" and msg.target_system == self.cfg.system_id:
            mode = decode_set_mode(int(msg.base_mode), int(msg.custom_mode), 0, self.kind.modes)
            if mode is not None:
                self.set_mode(mode)

    def _note_gcs(self, msg: Any) -> None:
        """A ground station's HEARTBEAT: what the ground-station-loss failsafe watches. One not heard before,
        or silent past the failsafe's timeout, gets our HEARTBEAT at once: it need not wait for the 1 Hz beat
        to learn that the vehicle is there (the beat's own period is kept)."""
        now = self._now_s
        who = (msg.get_srcSystem(), msg.get_srcComponent())
        timeout_s = self.cfg.failsafe.gcs_timeout_s
        if now - self._gcs_heard_s.get(who, -math.inf) > timeout_s:
            self._send_gcs(self.heartbeat())
            if len(self._gcs_heard_s) >= _MAX_GCS_REMEMBERED:  # forget the silent ones, not a live one
                self._gcs_heard_s = {k: t for k, t in self._gcs_heard_s.items() if now - t <= timeout_s}
        self._gcs_heard_s[who] = now
        self.last_gcs_heartbeat_s = now

    def _on_mission_message(self, msg: Any) -> None:
        self.upload_check.note(msg, msg.get_srcSystem(), msg.get_srcComponent())
        before = (self.missions.revision, self.missions.current_seq, self.missions.fence_revision)
        for reply in self.missions.handle(msg, self._now_s, msg.get_srcSystem(), msg.get_srcComponent()):
            self._send_gcs(reply)
        if self.missions.revision != before[0]:
            self._on_mission_changed()
        if self.missions.fence_revision != before[2]:
            self._on_fence_changed()
        if (self.missions.revision, self.missions.current_seq, self.missions.fence_revision) != before:
            self._persist()

    # ------------------------------------------------------------ commands waiting on the autopilot's mode
    def _repeats_pending(self, msg: Any, args: CommandArgs) -> bool:
        p = self._pending
        same = p is not None and len(p.params) == len(args.p) and all(
            a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(p.params, args.p))  # NaN: "unused"
        return (p is not None and same and p.command == args.command
                and (p.system, p.component) == (msg.get_srcSystem(), msg.get_srcComponent()))

    def _begin_pending(self, msg: Any, args: CommandArgs) -> None:
        """Answer IN_PROGRESS: the autopilot is still being asked for its mode."""
        self._finish_pending(mavlink2.MAV_RESULT_FAILED)  # an earlier one is superseded
        self._pending = _PendingCommand(args.command, args.p, msg.get_srcSystem(), msg.get_srcComponent(),
                                        self.mode, self._now_s)
        self._statustext(mavlink2.MAV_SEVERITY_INFO,
                         f"uvpilot: waiting for the autopilot to enter {self.ap.wanted_mode_name}")
        self._send_progress()

    def _send_progress(self) -> None:
        p = self._pending
        assert p is not None
        p.next_progress_s = self._now_s + PROGRESS_PERIOD_S
        self._send_gcs(mavlink2.MAVLink_command_ack_message(p.command, mavlink2.MAV_RESULT_IN_PROGRESS, 255, 0,
                                                            p.system, p.component))

    def _resolve_pending(self) -> None:
        """The outcome once known (ACCEPTED: the mode is held; FAILED: given up or superseded), else progress."""
        p = self._pending
        if p is None:
            return
        if self.mode != p.mode or not (self.ap.in_control or self.ap.engaging):
            self._finish_pending(mavlink2.MAV_RESULT_FAILED)
        elif self.ap.in_control:
            self._finish_pending(_ACCEPTED)
        elif self._now_s >= p.next_progress_s:
            self._send_progress()

    def _finish_pending(self, result: int) -> None:
        p, self._pending = self._pending, None
        if p is not None:
            self._out.append(AnswerGcs(p.command, result, p.system, p.component))

    def _answer(self, msg: Any, result: int) -> None:
        """The COMMAND_ACK, then what a REQUEST_MESSAGE asked for (refused when we cannot send it)."""
        for wanted in self._requested:
            if not (self.streams.supports(wanted) or wanted == mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION):
                result = _UNSUPPORTED
        self._out.append(AnswerGcs(int(msg.command), result, msg.get_srcSystem(), msg.get_srcComponent()))
        if result == _ACCEPTED:
            for wanted in self._requested:
                if not self._send_stream(wanted):
                    self._out.append(LogLine(logging.INFO, f"requested message {wanted} not available yet"))
        self._requested = []

    def _on_mission_changed(self) -> None:
        """A new, cleared or re-pointed mission: never keep flying the old one."""
        if self.mode == Mode.AUTO:
            self.mode = Mode.HOLD
            self.gnc.stop()
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, "uvpilot: mission changed, holding")
        self.route = None
        self.mission_state = (mavlink2.MISSION_STATE_NOT_STARTED if self.missions.items
                              else mavlink2.MISSION_STATE_NO_MISSION)
        self._send_mission_current()

    def _on_fence_changed(self) -> None:
        n = len(self.missions.fence_items)
        if n:
            text = f"uvpilot: fence uploaded, {n} items"
        elif self.cfg.fence_items:
            text = "uvpilot: fence cleared, configured fence in force"
        else:
            text = "uvpilot: fence cleared"
        self._statustext(mavlink2.MAV_SEVERITY_INFO, text)

    # ------------------------------------------------------------ the MAV_CMD table
    def run_command(self, args: CommandArgs) -> int | None:
        """The MAV_RESULT of one command (None: answered later, after the autopilot's)."""
        handler = self._commands.get(args.command)
        return _UNSUPPORTED if handler is None else handler(args)

    def _cmd_return_to_launch(self, a: CommandArgs) -> int:
        return self.return_to_launch("commanded")

    def _cmd_land(self, a: CommandArgs) -> int:
        """Here only: latitude/longitude 0 or NaN (ArduCopter's "current location"); elsewhere is a mission's job."""
        if not all(x == 0.0 or math.isnan(x) for x in (a.p[4], a.p[5])):
            return _UNSUPPORTED
        return self._land_here("commanded")

    def _cmd_set_mission_current(self, a: CommandArgs) -> int:
        seq_f, n = a.p[0], len(self.missions.items)
        if not (math.isfinite(seq_f) and seq_f == int(seq_f) and 0 <= seq_f < n):
            return mavlink2.MAV_RESULT_FAILED  # the spec's answer for a seq out of range or no mission
        seq = int(seq_f)
        if self.mode == Mode.AUTO:
            result = self.start_mission(seq)  # re-route from that item, sends MISSION_CURRENT
            if result != _ACCEPTED:
                return result
        else:
            self.missions.set_current(seq)
            self._persist()
            self._send_mission_current()
        return _ACCEPTED

    def _cmd_change_speed(self, a: CommandArgs) -> int:
        speed_mps = a.p[1]
        if speed_mps == -1.0:
            return _ACCEPTED  # "no change"
        if not (math.isfinite(speed_mps) and speed_mps > 0) or speed_mps > self._max_speed_mps():
            return _DENIED
        if self.mode not in STEERED or not self.gnc.active:
            return _DENIED  # nothing is being flown to apply it to
        self.gnc.set_speed(speed_mps)
        self.guided_speed_mps = speed_mps
        return _ACCEPTED

    def _cmd_reposition(self, a: CommandArgs) -> int:
        p = a.p
        change_mode = int(p[1]) & mavlink2.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE if math.isfinite(p[1]) else 0
        if self.mode != Mode.GUIDED and not change_mode:
            return _DENIED
        speed = p[0]
        if speed == -1.0 or math.isnan(speed) or speed == 0.0:
            speed = self.guided_speed_mps if self.mode == Mode.GUIDED else self.cfg.default_speed_mps
        elif not (math.isfinite(speed) and 0 < speed <= self._max_speed_mps()):
            return _DENIED
        target = self._reposition_target(a)
        if isinstance(target, int):
            return target
        return self._fly_to(target, float(speed), Mode.GUIDED)

    def _reposition_target(self, a: CommandArgs) -> tuple[float, float] | int:
        """DO_REPOSITION's latitude/longitude as local (north, east), or the MAV_RESULT refusing it."""
        if a.is_int:
            if a.msg.frame not in (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT,
                                   mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
                return _UNSUPPORTED
            lat, lon = a.p[4] / 1e7, a.p[5] / 1e7
        else:
            lat, lon = a.p[4], a.p[5]
        if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180):
            return _DENIED
        if self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
            return _TEMP_REJECTED  # no origin to place the target yet
        n, e = ned_from_geodetic(lat, lon, self.ap.origin_lat_deg, self.ap.origin_lon_deg)
        if math.hypot(float(n), float(e)) > _MAX_REPOSITION_M:
            return _DENIED
        return float(n), float(e)

    def _cmd_arm_disarm(self, a: CommandArgs) -> int | None:
        if a.p[0] not in (0.0, 1.0):
            return _DENIED
        return self._arm(a.p[0] == 1.0, a.msg)

    def _cmd_mission_start(self, a: CommandArgs) -> int:
        first = int(a.p[0]) if math.isfinite(a.p[0]) and a.p[0] > 0 else None
        return self.start_mission(first)

    def _cmd_set_mode(self, a: CommandArgs) -> int:
        p = a.p
        sub = p[2] if math.isfinite(p[2]) else 0.0  # an unused param3 may come as NaN
        if not all(math.isfinite(x) and x == int(x) for x in (p[0], p[1], sub)):
            return _DENIED
        mode = decode_set_mode(int(p[0]), int(p[1]), int(sub), self.kind.modes)  # ArduPilot or PX4
        return _UNSUPPORTED if mode is None else self.set_mode(mode)

    def _cmd_pause_continue(self, a: CommandArgs) -> int:
        if a.p[0] not in (0.0, 1.0):  # the spec has 0 pause, 1 continue; anything else is not a request
            return _DENIED
        return self.set_mode(Mode.AUTO if a.p[0] == 1.0 else Mode.HOLD)

    def _cmd_message_interval(self, a: CommandArgs) -> int:
        return self.streams.set_interval(int(a.p[0]), a.p[1]) if math.isfinite(a.p[0]) else _DENIED

    def _cmd_request_message(self, a: CommandArgs) -> int:
        if a.command == mavlink2.MAV_CMD_GET_HOME_POSITION:
            wanted: float = mavlink2.MAVLINK_MSG_ID_HOME_POSITION
        elif a.command == mavlink2.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            wanted = mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION
        else:
            wanted = a.p[0]
        if not math.isfinite(wanted):
            return _DENIED
        self._requested.append(int(wanted))  # sent after the ACK, as the protocol asks
        return _ACCEPTED

    # ------------------------------------------------------------ arming
    def _arm(self, arm: bool, request: Any) -> int | None:
        """Send the arm (disarm) command and wait on the autopilot's answer (None), or refuse now."""
        why = self.arm_refusal()
        if why is not None:
            self._arm_refused(arm, why)
            return _TEMP_REJECTED
        if not arm:
            self.mode = Mode.HOLD
            self.gnc.stop()
            if self.mission_state == mavlink2.MISSION_STATE_ACTIVE:
                self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.ap.acks.pop(_ARM, None)
        self._send_ap([self.ap.arm_command(arm)])
        self._pending_arm = (arm, request)
        self._out.append(AwaitAutopilotAck(_ARM, AP_ACK_WAIT_S))
        return None

    def arm_refusal(self) -> str | None:
        """Why an arm (or disarm) request would be refused now; None when it would go to the autopilot."""
        if self.ap_lost or self.ap.identity is None:
            return "autopilot not connected"
        return None

    def _arm_refused(self, arm: bool, why: str) -> None:
        """Say why an arm (or disarm) request failed, as ArduPilot's "PreArm: ..." does."""
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: {'arm' if arm else 'disarm'} refused: {why}")

    def _refused_by_autopilot(self, arm: bool, result: int) -> None:
        self._statustext(mavlink2.MAV_SEVERITY_WARNING,
                         f"uvpilot: {'arm' if arm else 'disarm'} refused by autopilot (result {result})")

    def _on_autopilot_answered(self, ev: AutopilotAnswered) -> None:
        if ev.command != _ARM or self._pending_arm is None:
            return
        (arm, request), self._pending_arm = self._pending_arm, None
        result = self.ap.acks.get(_ARM, mavlink2.MAV_RESULT_FAILED)
        if result == _ACCEPTED:
            self.ap.armed = arm  # the autopilot's next HEARTBEAT will confirm it
            if arm and self.ap.nav is not None:
                self._set_home(self.ap.nav)  # home is where armed
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: armed" if arm else "uvpilot: disarmed")
        else:
            self._refused_by_autopilot(arm, result)
        self._answer(request, result)

    def _on_autopilot_silent(self, ev: AutopilotSilent) -> None:
        if ev.command != _ARM or self._pending_arm is None:
            return
        (arm, request), self._pending_arm = self._pending_arm, None
        self._arm_refused(arm, "no answer from autopilot")
        self._answer(request, _TEMP_REJECTED)

    # ------------------------------------------------------------ modes
    def set_mode(self, mode: Mode) -> int:
        """A mode change asked by a ground station (SET_MODE, DO_SET_MODE, DO_PAUSE_CONTINUE)."""
        if mode != Mode.FOLLOW:
            self._follow_pending = None
            self.formation_alert = False  # a new mode commanded: the formation's alarm is answered
        if mode == Mode.FOLLOW:
            return self._enter_follow()
        if mode == Mode.HOLD:
            if self.mode in STEERED:
                if self.mode == Mode.AUTO:
                    self.mission_state = mavlink2.MISSION_STATE_PAUSED
                self.mode = Mode.HOLD
                self.gnc.stop()
            return _ACCEPTED
        if mode == Mode.AUTO:
            return self.start_mission(None)
        if mode == Mode.GUIDED:
            return self._enter_guided()
        if mode == Mode.RTL:
            return self.return_to_launch("mode change")
        if mode == Mode.LAND and self.kind.can_land:
            return self._land_here("mode change")
        return _UNSUPPORTED

    def _enter_guided(self) -> int:
        """GUIDED keeps station where the vehicle is (until a DO_REPOSITION)."""
        if self.mode == Mode.GUIDED:
            return _ACCEPTED
        refused = self._steer_refusal()
        if refused is not None:
            return refused
        nav = self.ap.nav
        return self._fly_to((nav.north_m, nav.east_m), self.cfg.default_speed_mps, Mode.GUIDED)

    def _max_speed_mps(self) -> float:
        """The fastest a guided target may ask for (the vehicle kind's limit)."""
        return self.kind.max_speed_mps(self.vessel, self.cfg)

    def _fly_to(self, target_ne: tuple[float, float], speed_mps: float, mode: Mode) -> int:
        """Fly straight to ``target_ne`` and keep station there, in ``mode`` (GUIDED or RTL)."""
        refused = self._steer_refusal()
        if refused is not None:
            return refused
        nav = self.ap.nav
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        route = Route(np.array([target_ne], dtype=float), (speed_mps,), (None,), (0,), (), True)
        self.gnc.start(route, nav)
        self.guided_speed_mps = speed_mps
        self.mode = mode
        self._send_ap(self.ap.engage(self._now_s))  # a real autopilot must be in its guided mode too
        if self.cfg.lockstep:
            self._gnc_step(nav, self.period_s)  # answer the frame the autopilot is waiting on
        return _ACCEPTED

    def return_to_launch(self, reason: str) -> int:
        """Fly to home (where armed) and keep station there (a vehicle that can land lands); the mission pauses."""
        if self.kind.can_land:
            result = self._return_and_land()
        else:
            result = self._fly_to(self.home_ne, self.cfg.default_speed_mps, Mode.RTL)
        if result == _ACCEPTED:
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE, f"uvpilot: returning to launch ({reason})")
        return result

    # ------------------------------------------------------------ formation (FOLLOW)
    def _origin(self) -> tuple[float, float] | None:
        lat, lon = self.ap.origin_lat_deg, self.ap.origin_lon_deg
        return None if lat is None or lon is None else (lat, lon)

    def _send_own_state(self, nav: NavState) -> None:
        """This vehicle's GLOBAL_POSITION_INT and ATTITUDE to its formation peers (once the origin is known)."""
        origin = self._origin()
        if self.formation is None or origin is None:
            return
        self._out.append(SendPeers(peer_messages(self.formation.own_messages(nav, *origin))))

    def _on_peer(self, ev: FromPeer) -> None:
        pm = self._peer_pairs.add(ev.msg)
        if pm is not None and self.formation is not None:
            self.formation.note(pm, self._origin(), self._now_s)

    def neighbours_ready(self, frame_ms: int) -> bool:
        """Whether the neighbours' states a FOLLOW step of frame ``frame_ms`` needs have all come."""
        return self.formation is None or self.formation.ready(frame_ms)

    def _enter_follow(self) -> int:
        """FOLLOW: fly this vehicle's place in its formation from where it is (the leader of a formation
        that gives its motion: fly that speed and turn rate)."""
        f = self.formation
        if f is None or (f.member is None and f.motion is None):
            why = "no formation place" if f is None else f"{f.cfg.member} leads"
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: FOLLOW refused: {why}")
            return _DENIED
        if self.mode == Mode.FOLLOW:
            return _ACCEPTED
        refused = self._steer_refusal()
        if refused is not None:
            return refused
        nav = self.ap.nav
        if self._origin() is None:
            self._send_ap([self.ap.request_origin()])
            return _TEMP_REJECTED  # the neighbours' positions cannot be placed yet
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.gnc.start_follow(nav)
        f.reset()
        self.formation_status = FOLLOWING
        self.mode = Mode.FOLLOW
        self._send_ap(self.ap.engage(self._now_s))
        if f.motion is not None:
            v, w = f.motion
            self._statustext(mavlink2.MAV_SEVERITY_INFO, f"uvpilot: leading the formation at {v:g} m/s, "
                                                         f"turning {math.degrees(w):g} deg/s")
        else:
            self._statustext(mavlink2.MAV_SEVERITY_INFO, f"uvpilot: following {', '.join(f.watched)} in formation")
        if self.cfg.lockstep:
            self._follow_frame(nav)  # answer the frame the autopilot is waiting on
        return _ACCEPTED

    def _follow_frame(self, nav: NavState) -> None:
        """Lockstep: step this frame now if its neighbours' states are in, else wait for them."""
        assert self.formation is not None and self.cfg.formation is not None
        frame_ms = int(round(nav.t_s * 1000.0))
        if self.formation.motion is not None or self.formation.ready(frame_ms):  # a leader waits for no one
            self._follow_pending = None
            self._gnc_step(nav, self.period_s)
            return
        self._follow_pending = nav
        self._out.append(AwaitNeighbours(frame_ms, self.cfg.formation.frame_wait_s))

    def _on_neighbours_waited(self, ev: NeighboursWaited) -> None:
        nav = self._follow_pending
        if nav is None or int(round(nav.t_s * 1000.0)) != ev.frame_ms:
            return  # answered already, or the mode changed meanwhile
        self._follow_pending = None
        if self.mode == Mode.FOLLOW:
            self._gnc_step(nav, self.period_s)

    def _follow_step(self, nav: NavState, dt_s: float) -> Any | None:
        """One FOLLOW step: the member's references flown by the pipeline; None once the formation is lost."""
        assert self.formation is not None
        if self.formation.motion is not None:  # the formation's leader, on its given speed and turn rate
            return self.gnc.follow(nav, dt_s, *self.formation.motion)
        res = self.formation.step(nav, dt_s, lockstep=self.cfg.lockstep, now_s=self._now_s)
        self._formation_changed(res.status)
        if res.command is None:
            self._formation_lost()
            return None
        return self.gnc.follow(nav, dt_s, res.command.speed_mps, res.command.turn_rate_rad_s)

    def _formation_changed(self, status: str) -> None:
        """Say when the member starts holding, follows again, or is lost."""
        if status == self.formation_status:
            return
        assert self.formation is not None
        who = ", ".join(self.formation.watched)
        self.formation_status = status
        if status == HOLDING:
            self.formation_alert = True
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: formation: {who} silent, holding")
        elif status == FOLLOWING:
            self.formation_alert = False
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE, f"uvpilot: formation: {who} heard, following")
        elif status == LOST:
            self.formation_alert = True
            action = self.formation.cfg.spec.lost_action
            self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, f"uvpilot: formation lost: {action}")

    def _formation_lost(self) -> None:
        """The formation's lost action: return (RTL), or loiter (the kind's hold: HOLD, thrust off for a boat)."""
        assert self.formation is not None
        if self.formation.cfg.spec.lost_action == "return" and self.return_to_launch("formation lost") == _ACCEPTED:
            return
        self.mode = Mode.HOLD
        self.gnc.stop()

    # ------------------------------------------------------------ mission execution
    def _steer_refusal(self) -> int | None:
        """Why a steered mode (AUTO, GUIDED, RTL, FOLLOW) cannot start now, as the command's result, or None:
        DENIED disarmed or without an autopilot; TEMPORARILY_REJECTED, which a ground station retries, before
        the autopilot's first navigation (an arm is answered as soon as the autopilot accepts it, and a start
        may follow at once) or while a stop-thrust failsafe is in force."""
        if not self.ap.armed or self.ap_lost:
            return _DENIED
        if self.ap.nav is None or self.fs_stop:
            return _TEMP_REJECTED
        return None

    def start_mission(self, first_seq: int | None) -> int:
        """Fly the mission from ``first_seq`` (None: its current item) in AUTO."""
        if not self.missions.items:
            return _DENIED
        refused = self._steer_refusal()
        if refused is not None:
            return refused
        nav = self.ap.nav
        try:
            route = self._route_from(first_seq)
        except ValueError as exc:
            self._statustext(mavlink2.MAV_SEVERITY_ERROR, f"uvpilot: mission rejected: {exc}")
            return _DENIED
        if route is None:
            return _TEMP_REJECTED  # no origin yet for a global mission
        self.route = route
        self.gnc.start(route, nav)
        self.missions.set_current(route.mission_seq[0])
        self._persist()
        self.mode = Mode.AUTO
        self.mission_state = mavlink2.MISSION_STATE_ACTIVE
        self._send_ap(self.ap.engage(self._now_s))
        self._statustext(mavlink2.MAV_SEVERITY_INFO, f"uvpilot: mission started, {counted(len(route), 'waypoint')}")
        self._send_mission_current()
        if self.cfg.lockstep:
            self._gnc_step(nav, self.period_s)  # answer the frame the autopilot is waiting on
        return _ACCEPTED

    def _route_from(self, first_seq: int | None) -> Route | QuadRoute | None:
        items = self.missions.items
        flown = items[HOME_SEQ + 1:] if self.home_item else items
        needs_origin = any(it.frame != mavlink2.MAV_FRAME_LOCAL_NED for it in flown
                           if it.command in (mavlink2.MAV_CMD_NAV_WAYPOINT, mavlink2.MAV_CMD_NAV_LOITER_TIME))
        if needs_origin and self.ap.origin_lat_deg is None:
            self._send_ap([self.ap.request_origin()])
            return None
        lat = self.ap.origin_lat_deg if self.ap.origin_lat_deg is not None else 0.0
        lon = self.ap.origin_lon_deg if self.ap.origin_lon_deg is not None else 0.0
        start = first_seq if first_seq is not None else self.missions.current_seq
        # flown in execution order from ``start`` (DO_JUMPs expanded); RTL goes to where armed
        return self.kind.items_route(items, lat, lon, self.cfg.default_speed_mps, home_ne=self.home_ne,
                                     first_seq=start, home_item=self.home_item)

    def _mission_progress(self, g: Any) -> None:
        """MISSION_ITEM_REACHED for each item reached; the next current item, or the mission complete."""
        assert self.route is not None
        for idx in g.reached:
            self._send_gcs(mavlink2.MAVLink_mission_item_reached_message(self.route.mission_seq[idx]))
        if g.finished:
            # a mission ending in NAV_RETURN_TO_LAUNCH keeps station at home (RTL); others stop (HOLD)
            self.mode = Mode.RTL if self.route.hold_at_end else Mode.HOLD
            self.mission_state = mavlink2.MISSION_STATE_COMPLETE
            self.missions.set_current(0)  # a new start flies the mission again from the top
            self._persist()
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: mission complete")
            self._send_mission_current()
        elif g.reached:
            self.missions.set_current(self.route.mission_seq[g.target_index])
            self._persist()  # a restart resumes from the waypoint being flown to
            self._send_mission_current()

    def _send_mission_current(self) -> None:
        self._send_gcs(self._mission_current())

    # ------------------------------------------------------------ the GNC step
    def flying(self) -> bool:
        """The pipeline's demand goes to the autopilot this period (otherwise neutral, or nothing while the
        lockstep world waits for the start: :meth:`world_waits`)."""
        # a vehicle that hovers cannot stop its thrust in the air: in HOLD it hovers where it is
        steered = self.mode in STEERED or (self.kind.hovers_in_hold and self.mode == Mode.HOLD
                                           and not self.world_waits())
        return (steered and self.ap.armed and not self.ap_lost and not self.fs_stop and self.gnc.active
                and self.ap.in_control)

    def world_waits(self) -> bool:
        """Whether a lockstep world is left waiting for this vehicle's start: until its first flown step since
        it was armed, so a lockstep run begins where the in-process run does. From then on every frame is
        answered, in HOLD too (neutral, or a hover), so holding never freezes the world. Real time: never."""
        return self.cfg.lockstep and not self._flown_since_armed

    def _gnc_step(self, nav: NavState, dt_s: float) -> None:
        if not self.ap.armed:
            self._flown_since_armed = False
        if self.kind.can_land and self.nav_gap(nav, dt_s):
            return  # no navigation: the blind descent was sent instead
        if not self.flying():
            if not self.world_waits():
                self._send_neutral()
            return
        self._flown_since_armed = True
        if self.mode == Mode.FOLLOW:
            out = self._follow_step(nav, dt_s)
            if out is None:
                return  # the formation is lost: its lost action was taken
        else:
            out = self.gnc.step(nav, dt_s)
        self._out.append(Counted("gnc_steps"))
        self.last_out = out
        redesign = take_resynthesis(self.gnc)
        if redesign is not None:  # a fault estimate settled: the daemon solves its re-design off the loop
            self._out.append(Resynthesize(redesign))
        estimates = self.gnc.fault_estimates()
        for severity, text in self.fault_telemetry.note(estimates, nav.t_s):
            self._statustext(severity, text)
        if self.kind.can_land:
            self._after_landing_step(out, nav)
        if out.guidance is not None and self.route is not None and self.mode == Mode.AUTO:
            self._mission_progress(out.guidance)
        self._send_ap(self.ap.setpoints(out, nav, self._now_s))
        if self.record_rows:
            self._out.append(RecordGncRow({**self._log_row(nav, out), **estimates}))

    @staticmethod
    def _log_row(nav: NavState, out: Any) -> dict[str, float]:
        """The service has no truth: its rows carry the navigation solution in the truth columns."""
        return {
            "t_s": nav.t_s, "north_m": nav.north_m, "east_m": nav.east_m, "psi_rad": nav.yaw_rad,
            "u_mps": nav.surge_mps, "v_mps": nav.sway_mps, "r_rad_s": nav.yaw_rate_rad_s,
            "crab_rad": math.atan2(nav.sway_mps, nav.surge_mps) if nav.speed_over_ground_mps > 1e-6 else 0.0,
            "rudder_saturated": float(abs(getattr(out.command, "steering", 0.0)) >= 1.0),
            **decision_columns(out.command, out.guidance, out.tau_r_nm),
        }

    # ------------------------------------------------------------ failsafe inputs
    def _note_autopilot(self, msg: Any, now: float) -> None:
        """Failsafe inputs from the autopilot: when navigation frames arrive, and the battery."""
        ident = self.ap.identity
        if ident is None or msg.get_srcSystem() != ident.system_id:
            return
        mtype = msg.get_type()
        if mtype in ("LOCAL_POSITION_NED", "ATTITUDE") and self.ap.nav is not None:
            self.last_nav_rx_s = now  # a re-sent lockstep frame counts: the solution is current
            self._frame_in_event = True
        elif mtype in ("SYS_STATUS", "BATTERY_STATUS") and msg.battery_remaining >= 0:  # -1: not reported
            self.battery_fraction = min(1.0, msg.battery_remaining / 100.0)

    def _failsafe_inputs(self, now: float) -> FailsafeInputs:
        return FailsafeInputs(
            t_s=now, last_gcs_heartbeat_s=self.last_gcs_heartbeat_s,
            last_autopilot_heartbeat_s=self.ap.last_heartbeat_s, last_nav_s=self.last_nav_rx_s,
            battery_fraction=self.battery_fraction, fence_clearance_m=self.fence_clearance_m(),
            actuator_fault_unrecoverable=self.actuator_failed(), gcs_required=True)

    def fence_clearance_m(self) -> float:
        """Signed distance to the fence in force (uploaded, else configured); +inf without one.

        Without a position (link loss) the last known clearance stands, so a breach is
        neither raised nor cleared on no evidence; NAV_STALE guards that case.
        """
        items = self.missions.fence_items or self.cfg.fence_items
        nav = self.ap.nav
        if not items:
            self._fence_last_m = math.inf
            return math.inf
        if nav is None:
            return self._fence_last_m
        lat, lon = self.ap.origin_lat_deg, self.ap.origin_lon_deg
        origin = (lat, lon) if lat is not None and lon is not None else None
        key = (self.missions.fence_revision, bool(self.missions.fence_items), origin)
        if key != self._fence_key:
            self._fence_key = key
            try:
                self._fence = fence_from_items(items, origin)
            except ValueError:
                self._fence = None  # a global fence before the origin is known
        if self._fence is None:
            return math.nan if self.ap.armed else math.inf  # unverifiable: unsafe only when it can move
        self._fence_last_m = self._fence.signed_clearance_m((nav.north_m, nav.east_m))
        return self._fence_last_m

    def actuator_failed(self) -> bool:
        """The last controller estimate says an actuator is beyond compensation (see failsafe.py)."""
        if self.last_out is None:
            return False
        return self.kind.actuator_failed(self.vessel, self.last_out, self.cfg.failsafe)

    # ------------------------------------------------------------ failsafe reactions
    def _apply_failsafe(self, d: FailsafeDecision) -> None:
        """Report every raised / cleared cause, then act on the selected action when it changes."""
        self._report_causes(d)
        self.ap_lost = Cause.AUTOPILOT_LOST in d.active
        self.fs_active = d.active
        actions = self.cfg.failsafe.actions
        prev, act = self.failsafe_action, d.action
        if self.kind.can_land:
            act = self._landing_action(act)  # no stop thrust in the air
        self.failsafe_action = act
        if act == FsAction.STOP_THRUST:
            self.fs_stop = True
            self.fs_stop_causes |= {c for c in d.active if actions[c] == FsAction.STOP_THRUST}
        elif self.fs_stop:
            self._release_stop()
        if act != prev:
            self._react(act, ", ".join(sorted(c.value for c in d.active if actions[c] == d.action)))

    def _on_failsafe_decided(self, ev: FailsafeDecided) -> None:
        self._apply_failsafe(ev.decision)

    def _report_causes(self, d: FailsafeDecision) -> None:
        """A STATUSTEXT for each cause raised (CRITICAL when acted on) or cleared; link loss counted."""
        actions = self.cfg.failsafe.actions
        for text, cause, raised in d.events:
            if not raised:
                sev = mavlink2.MAV_SEVERITY_NOTICE
            elif actions[cause] == FsAction.CONTINUE:
                sev = mavlink2.MAV_SEVERITY_WARNING
            else:
                sev = mavlink2.MAV_SEVERITY_CRITICAL
            self._statustext(sev, text)
            if cause == Cause.AUTOPILOT_LOST and raised:
                self._out.append(Counted("autopilot_losses"))
                self.ap.forget_frames()  # frames from before the loss are not trusted
            elif cause == Cause.AUTOPILOT_LOST:
                self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: autopilot link regained")

    def _react(self, act: FsAction, reason: str) -> None:
        """The reaction to a newly selected failsafe action."""
        if self.landing_in_progress() and act < FsAction.LAND:
            return  # a failsafe landing goes on when its cause clears or a milder one comes
        if act == FsAction.HOLD:
            self._failsafe_hold(reason)
        elif act == FsAction.LAND:
            self._failsafe_land(reason)
        elif act == FsAction.RETURN and self.return_to_launch(reason) != _ACCEPTED:
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: cannot return: {reason}")

    def _release_stop(self) -> None:
        """A STOP_THRUST ended: resume after a data-path gap, otherwise hold."""
        causes, self.fs_stop_causes = self.fs_stop_causes, set()
        self.fs_stop = False
        if causes <= RESUMES_ON_CLEAR:
            if self.mode in STEERED:
                self.gnc.resume_controllers()  # no stale derivative kick after the gap
        else:
            self._failsafe_hold(", ".join(sorted(c.value for c in causes)))

    def _failsafe_hold(self, reason: str) -> None:
        if self.mode not in STEERED:
            return
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.mode = Mode.HOLD
        self.gnc.stop()
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: holding: {reason}")
        self._send_mission_current()

    # ------------------------------------------------------------ landing (kinds that can land)
    def on_ground(self) -> bool:
        """Disarmed, not flown, landed by the pipeline, or shown on the ground by the last frame flown on."""
        if not self.ap.armed or not self.gnc.active:
            return True
        if self.last_out is not None and self.last_out.diag.get("landed") == 1.0:
            return True
        nav = self.last_flown_nav
        return not self.blind_active and nav is not None and nav_on_ground(nav, self._landed_altitude_m())

    def _landed_altitude_m(self) -> float:
        assert self.cfg.reference is not None
        return self.cfg.reference.landed_altitude_m

    def _landing_action(self, act: FsAction) -> FsAction:
        """STOP_THRUST acts only on the ground; in the air it is LAND (said once when it changes)."""
        applied = self.kind.failsafe_action(act, self.on_ground())
        if applied != act and self.failsafe_action != applied:
            self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, "uvpilot: no stop thrust in the air: landing")
        return applied

    def landing_in_progress(self) -> bool:
        """A landing a failsafe started is being flown (a ground-station command replaces the route)."""
        return self.fs_land_route is not None and self.gnc.route is self.fs_land_route

    def _failsafe_land(self, reason: str) -> None:
        """Descend where the vehicle is (mode LAND, the pipeline's land leg); blind while navigation is gone."""
        nav = self.ap.nav or self.last_flown_nav
        if self.on_ground() or nav is None or self.landing_in_progress():
            return  # nothing to land, or landing already
        assert self.cfg.reference is not None
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        route = land_here_route(self.cfg.reference.vertical_speed_mps)
        self.fs_land_route = route
        self.gnc.start(route, nav)
        self.mode = Mode.LAND  # ArduCopter's LAND (9) / PX4's AUTO.LAND in the HEARTBEAT
        self._send_ap(self.ap.engage(self._now_s))
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: landing: {reason}")
        self._send_mission_current()

    def _land_here(self, reason: str) -> int:
        """A ground station's LAND (the mode, or MAV_CMD_NAV_LAND here): the failsafe's landing, commanded."""
        if self.fs_stop:
            return _TEMP_REJECTED
        if self.ap.nav is None or self.ap_lost or self.on_ground():
            return _DENIED  # nothing to land, or nothing to land on
        self._failsafe_land(reason)
        return _ACCEPTED

    def _return_and_land(self) -> int:
        """RTL for a vehicle that lands: fly home at the present altitude and land there."""
        refused = self._steer_refusal()
        if refused is not None:
            return refused
        nav = self.ap.nav
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.gnc.start(return_and_land_route(self.home_ne, -nav.down_m, self.cfg.default_speed_mps), nav)
        self.guided_speed_mps = self.cfg.default_speed_mps
        self.mode = Mode.RTL
        self._send_ap(self.ap.engage(self._now_s))
        if self.cfg.lockstep:
            self._gnc_step(nav, self.period_s)
        return _ACCEPTED

    def _after_landing_step(self, out: Any, nav: NavState) -> None:
        """Remember the frame flown on; a failsafe landing or an RTL that has landed leaves the mode for HOLD."""
        if self.last_flown_nav is None or nav.t_s != self.last_flown_nav.t_s:
            self._pwm_at_nav = self._pwm_since_nav[-1] if self._pwm_since_nav else None
            self._pwm_since_nav = []
        self.last_flown_nav = nav
        if len(self._pwm_since_nav) < 1000:  # 10 s at 100 Hz: a prediction that old is not worth replaying
            self._pwm_since_nav.append(np.asarray(out.pwm, dtype=float).copy())
        if out.diag.get("landed") == 1.0 and self.mode in (Mode.GUIDED, Mode.RTL, Mode.LAND):
            self.mode = Mode.HOLD  # idle on the ground; HOLD does not take off again
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: landed, motors idle")

    def nav_gap(self, nav: NavState, dt_s: float) -> bool:
        """True when the navigation is stale in the air and the blind descent was sent for this period.

        When fresh frames come back after a blind descent: on the ground the motors idle, in
        the air the landing goes on closed loop from where the vehicle is.
        """
        stale = self._now_s - self.last_nav_rx_s > self.cfg.failsafe.nav_stale_s
        if stale and not self.cfg.lockstep:
            return self.blind_step(dt_s)
        if self.blind_active:
            self._navigation_back(nav)
        return False

    def _navigation_back(self, nav: NavState) -> None:
        self.blind_active = False
        self.last_flown_nav, self._pwm_since_nav = nav, []
        if nav_on_ground(nav, self._landed_altitude_m()):
            self.gnc.disengage()
            self.mode = Mode.HOLD
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: navigation back: on the ground, idle")
            return
        assert self.cfg.reference is not None
        if not self.landing_in_progress():
            self.fs_land_route = land_here_route(self.cfg.reference.vertical_speed_mps)
        assert self.fs_land_route is not None
        self.gnc.start(self.fs_land_route, nav)
        self.gnc.resume_controllers()
        self.mode = Mode.LAND
        self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: navigation back: landing")

    def blind_step(self, dt_s: float) -> bool:
        """In the air without navigation: send one period of the blind descent; False when not applicable."""
        if self.blind is None or not isinstance(self.ap, ActuatorAutopilot) or self.ap.identity is None:
            return False  # a flight controller (ArduCopter, PX4) runs its own failsafe on a neutral target
        if not self.blind_active:
            if not (self.ap.armed and self.gnc.active) or self.on_ground():
                return False
            self.blind.reset(self.last_flown_nav, self._pwm_at_nav, self._pwm_since_nav, self.period_s)
            self.blind_active = True
            self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, "uvpilot: no navigation: blind descent")
        q = self.vessel
        assert isinstance(q, QuadrotorParams)
        cmd = MotorCommand.from_pwm(self.blind.step(dt_s), q.pwm_min, q.pwm_max).clamped().wire_rounded()
        frame_t = self.last_flown_nav.t_s if self.last_flown_nav is not None else 0.0
        self._send_ap([self.ap.demand(cmd, frame_t)])
        return True

    # ------------------------------------------------------------ telemetry
    def system_status(self) -> int:
        """HEARTBEAT system_status: EMERGENCY with an actuator failure acted on, CRITICAL in a failsafe."""
        if self.ap_lost:
            return mavlink2.MAV_STATE_CRITICAL if self.ap_seen else mavlink2.MAV_STATE_BOOT
        if self.failsafe_action != FsAction.CONTINUE:
            acting = self.cfg.failsafe.actions.get(Cause.ACTUATOR_FAULT) != FsAction.CONTINUE
            if Cause.ACTUATOR_FAULT in self.fs_active and acting:
                return mavlink2.MAV_STATE_EMERGENCY  # it has lost control over part of the vehicle
            return mavlink2.MAV_STATE_CRITICAL
        if self.formation_alert:
            return mavlink2.MAV_STATE_CRITICAL  # neighbours silent: holding, or lost
        return mavlink2.MAV_STATE_ACTIVE if self.ap.armed else mavlink2.MAV_STATE_STANDBY

    def heartbeat(self) -> Any:
        """The vehicle's HEARTBEAT towards the ground stations."""
        base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink2.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.mode in (Mode.AUTO, Mode.RTL, Mode.LAND):
            base |= mavlink2.MAV_MODE_FLAG_AUTO_ENABLED
        if self.ap.armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        return mavlink2.MAVLink_heartbeat_message(
            self.kind.mav_type, mavlink2.MAV_AUTOPILOT_GENERIC, base,
            encode_custom_mode(self.mode, self.cfg.mode_encoding, self.kind.modes), self.system_status(), 3)

    def _send_stream(self, msg_id: int) -> bool:
        """Send one message of a stream (or on request); False when there is nothing to send yet."""
        if msg_id == mavlink2.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT:  # one message per fault estimate
            named = self.fault_telemetry.messages()
            for m in named:
                self._send_gcs(m)
            return bool(named)
        msg = self._stream_message(msg_id)
        if msg is None:
            return False
        self._send_gcs(msg)
        return True

    def _stream_message(self, msg_id: int) -> Any | None:
        nav = self.ap.nav
        fixed: dict[int, Callable[[], Any]] = {
            mavlink2.MAVLINK_MSG_ID_HEARTBEAT: self.heartbeat,
            mavlink2.MAVLINK_MSG_ID_SYS_STATUS: self._sys_status,
            mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT: self._mission_current,
            mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION: self._autopilot_version,
            mavlink2.MAVLINK_MSG_ID_HOME_POSITION: self.home_position,
        }
        if msg_id in fixed:
            return fixed[msg_id]()
        if nav is None:
            return None
        if msg_id == mavlink2.MAVLINK_MSG_ID_ATTITUDE:
            return telemetry.attitude(nav)
        if msg_id == mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            return telemetry.local_position_ned(nav)
        if msg_id == mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            if self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
                return None
            return telemetry.global_position_int(nav, self.ap.origin_lat_deg, self.ap.origin_lon_deg)
        if msg_id == mavlink2.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT:
            out = self.last_out
            if out is None or out.guidance is None or self.mode not in STEERED:
                return None
            g = out.guidance
            return telemetry.nav_controller_output(g.heading_cmd_rad, g.wp_dist_m,
                                                   g.speed_cmd_mps - nav.speed_over_ground_mps, g.xtrack_m)
        return None

    def _mission_current(self) -> Any:
        """The mission server's current item is kept on the waypoint being flown to."""
        state, seq = self.reported_mission_state(), self.missions.current_seq
        if state == mavlink2.MISSION_STATE_COMPLETE and self.route is not None:
            seq = self.route.mission_seq[-1]  # done: report the last item reached, as PX4 does and MAVSDK expects
        # the home item is not counted (MISSION_CURRENT.total), so the last item's seq is the total
        total = len(self.missions.items) - (1 if self.home_item and self.missions.items else 0)
        return mavlink2.MAVLink_mission_current_message(seq, total, state, 0)

    def _autopilot_version(self) -> Any:
        """Only the capabilities uvpilot really has."""
        caps = (mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | param_capabilities(self.cfg.mode_encoding))
        major, minor, patch = (int(x) for x in __version__.split(".")[:3])
        sw = (major << 24) | (minor << 16) | (patch << 8) | mavlink2.FIRMWARE_VERSION_TYPE_DEV
        return mavlink2.MAVLink_autopilot_version_message(caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
                                                          self.cfg.system_id)

    def _set_home(self, nav: NavState) -> None:
        """Home here: from the first valid fix, and again at arming; told to the ground stations."""
        self.home_ne = (nav.north_m, nav.east_m)
        self.home_down_m = nav.down_m
        self.home_set = True
        self._tell_home()

    def _tell_home(self) -> None:
        home = self.home_position()
        self._home_told = home is not None
        if home is not None:
            self._send_gcs(home)

    def home_position(self) -> Any | None:
        """Home is the first valid position fix, then where the vehicle was armed; None until both it and
        the origin are known."""
        if not self.home_set or self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
            return None
        n, e = self.home_ne
        lat, lon = geodetic_from_ned(n, e, self.ap.origin_lat_deg, self.ap.origin_lon_deg)
        return telemetry.home_position(float(lat), float(lon), n, e, self.home_down_m)

    def health_facts(self) -> HealthFacts:
        """What SYS_STATUS's sensor bits say now (:mod:`uvpilot.supervisor.health`)."""
        link = not self.ap_lost and self.ap.identity is not None
        fresh = (link and self.ap.nav is not None
                 and self._now_s - self.last_nav_rx_s <= self.cfg.failsafe.nav_stale_s)
        return HealthFacts(
            nav_fresh=fresh, origin_known=self.ap.origin_lat_deg is not None and self.ap.origin_lon_deg is not None,
            has_altitude=self.kind.has_altitude, armed=self.ap.armed, steering=self.flying(),
            gnc_nav_valid=self.last_out is None or bool(self.last_out.nav_valid), autopilot_link=link,
            actuator_ok=not (self.fault_telemetry.detected() or self.actuator_failed()),
            fence_loaded=bool(self.missions.fence_items or self.cfg.fence_items),
            fence_breached=Cause.GEOFENCE in self.fs_active, armable=self.arm_refusal() is None,
            logging=self.record_rows)

    def _sys_status(self) -> Any:
        return telemetry.sys_status(*sensor_bits(self.health_facts()))
