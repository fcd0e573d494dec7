"""``uvpilot run``: the companion-computer daemon.

It owns two MAVLink links. Towards the autopilot it is a companion computer
(component MAV_COMP_ID_ONBOARD_COMPUTER) that reads the navigation solution and
sends actuator demands. Towards ground stations it *is* the vehicle (component 1):
HEARTBEAT, position and attitude, the mission protocol, MISSION_CURRENT,
MISSION_ITEM_REACHED, NAV_CONTROLLER_OUTPUT, STATUSTEXT, and the arm / mission
start / hold commands.

A failsafe state machine (:mod:`uvpilot.service.failsafe`) is stepped every 0.1 s once
the autopilot has been heard: lost ground station, lost autopilot, stale navigation,
geofence breach, low battery and an unrecoverable actuator fault each select a
configured action (continue, return, hold, land, stop thrust); docs/mavlink.md "Failsafes"
gives the rules. A quadrotor lands instead of cutting its thrust in the air, lands at home
at the end of a return, and descends blind while it has no navigation (see
:mod:`uvpilot.service.quad_landing` and the "quadrotor failsafes" methods below).

The GNC loop runs at ``rate_hz`` on the wall clock, or, with ``lockstep``, once per
navigation frame the autopilot sends (the SITL then advances only when our demand
for that frame has arrived). Every task is owned, named, cancelled on shutdown,
and its exceptions are logged.
"""

from __future__ import annotations

import asyncio
import logging
import math
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import LinkConfig, ServiceConfig
from uvpilot.errors import ConfigError
from uvpilot.gnc import GncOutput, GncPipeline
from uvpilot.guidance.geofence import Geofence
from uvpilot.guidance.quad_reference import QuadRoute
from uvpilot.guidance.route import Route
from uvpilot import __version__
from uvpilot.geo import geodetic_from_ned, ned_from_geodetic
from uvpilot.mavlink import telemetry
from uvpilot.mavlink.actuator_autopilot import ActuatorAutopilot
from uvpilot.mavlink.autopilot import AutopilotEvent, build_autopilot
from uvpilot.mavlink.fence_items import fence_from_items
from uvpilot.mavlink.mission_items import UploadCheck
from uvpilot.mavlink.mission_protocol import MissionServer
from uvpilot.mavlink.signing import SigningKeyError, SigningPolicy, load_key
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.models.signals import ActuatorCommand, MotorCommand, NavState
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.models.vessel import VesselParams
from uvpilot.quad_gnc import QuadGncPipeline
from uvpilot.service.gnc_log import GncCsvLog
from uvpilot.sitl.trace import decision_columns
from uvpilot.service.failsafe import (RESUMES_ON_CLEAR, Action, Cause, FailsafeDecision, FailsafeInputs,
                                      FailsafeMonitor)
from uvpilot.service.quad_landing import (BlindDescent, land_here_route, nav_on_ground,
                                          return_and_land_route)
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.run_stats import build_run_summary, link_counters, write_run_summary
from uvpilot.service.streams import StreamSchedule
from uvpilot.vehicles.modes import Mode, decode_set_mode, encode_custom_mode

__all__ = ["Daemon", "DaemonStats", "companion_heartbeat"]

log = logging.getLogger("uvpilot.daemon")

_NAV_STALE_S = 0.5
_AP_ACK_WAIT_S = 0.4
#: the companion's own HEARTBEAT on the autopilot link, as often as the autopilot sends its own
_AP_HEARTBEAT_PERIOD_S = 1.0
#: a STATUSTEXT about rejected unsigned/forged/replayed packets at most this often per link
_SIGNING_REPORT_PERIOD_S = 5.0
#: the link ids we sign with: autopilot 0, ground stations 1
_AP_LINK_ID, _GCS_LINK_ID = 0, 1
#: modes in which the GNC steers the vessel
_STEERED = frozenset({Mode.AUTO, Mode.GUIDED, Mode.RTL, Mode.LAND})
#: a DO_REPOSITION target farther than this from the origin is refused (the flat-earth map is local)
_MAX_REPOSITION_M = 100_000.0


@dataclass
class DaemonStats:
    gnc_steps: int = 0
    deadline_misses: int = 0
    loop_periods_s: list[float] = field(default_factory=list)
    gcs_commands: int = 0
    gcs_rejected: int = 0
    autopilot_losses: int = 0
    gcs_messages: int = 0
    gcs_refused: int = 0


def companion_heartbeat() -> Any:
    """The companion computer's HEARTBEAT on the autopilot link: an onboard controller, no autopilot of its own."""
    return mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID,
                                              0, 0, mavlink2.MAV_STATE_ACTIVE, 3)


class Daemon:
    def __init__(self, config: ServiceConfig, vessel: VesselParams | QuadrotorParams) -> None:
        self.cfg = config
        self.vessel = vessel
        self.kind = config.kind
        self.gnc: GncPipeline | QuadGncPipeline = self.kind.pipeline(vessel, config)
        self.ap = build_autopilot(config.adapter, config.rate_hz)
        self._upload_check = UploadCheck(self.kind.accept_item())
        self.missions = MissionServer(system_id=config.system_id, component_id=config.component_id,
                                      accept_item=self._upload_check)
        self._mode = Mode.HOLD
        self.mission_state = mavlink2.MISSION_STATE_NO_MISSION
        self.stats = DaemonStats()
        self.ap_lost = True
        self._ap_seen = False
        self._stop = asyncio.Event()
        self._tasks: list[asyncio.Task[Any]] = []
        self.ap_ep: MavlinkEndpoint | None = None
        self.gcs_ep: MavlinkEndpoint | None = None
        self._tlogs: list[TlogWriter] = []
        self._csv: GncCsvLog | None = None
        self._route: Route | QuadRoute | None = None
        self._last_out: GncOutput | Any | None = None
        self._period_s = 1.0 / config.rate_hz
        self._ack_events: dict[int, asyncio.Event] = {}
        self.store = MissionStore(config.state_dir) if config.state_dir else None
        self._persist_wanted = asyncio.Event()
        self.streams = StreamSchedule()
        self._requested: list[int] = []  # messages a REQUEST_MESSAGE asked for, sent after its ACK
        self._home_ne = (0.0, 0.0)
        self._signing_reported: dict[str, tuple[int, float]] = {}  # link -> (rejected count, time) last told
        self._guided_speed_mps = config.default_speed_mps
        self._started_s = time.monotonic()
        self.stats_path: Path | None = None  # <log_dir>/<stamp>-stats.json, written at shutdown and on SIGUSR1
        self.failsafe = FailsafeMonitor(config.failsafe)
        self.failsafe_action = Action.CONTINUE
        self._fs_active: frozenset[Cause] = frozenset()
        self._fs_stop = False  # a STOP_THRUST failsafe is in force: neutral demand in any mode
        self._fs_stop_causes: set[Cause] = set()
        self._last_gcs_heartbeat_s = -math.inf
        self._next_ap_heartbeat_s = -math.inf
        self._last_nav_rx_s = -math.inf
        self._battery_fraction = 1.0  # until the autopilot reports one: not monitored
        self._fence: Geofence | None = None
        self._fence_key: tuple[Any, ...] | None = None
        self._fence_last_m = math.inf  # clearance at the last known position
        # quadrotor failsafes: the landing route a failsafe started, the blind descent while navigation is gone
        self._fs_land_route: QuadRoute | None = None
        self._blind = BlindDescent(vessel) if self.kind.can_land else None
        self._blind_active = False
        self._quad_last_nav: NavState | None = None  # the last navigation frame flown on
        self._pwm_at_nav: np.ndarray | None = None  # the PWMs in force when that frame came
        self._pwm_since_nav: list[np.ndarray] = []  # the PWMs sent since, for the blind descent's prediction

    @property
    def mode(self) -> Mode:
        return self._mode

    @mode.setter
    def mode(self, mode: Mode) -> None:
        """A new mode is told at once: a HEARTBEAT now, so a mission shorter than the 1 s beat is still seen."""
        if mode == self._mode:
            return
        self._mode = mode
        if self.gcs_ep is not None:
            self._send_heartbeat()

    # ------------------------------------------------------------ lifecycle
    def request_stop(self) -> None:
        self._stop.set()

    async def run(self) -> int:
        cfg = self.cfg
        ap_tlog = gcs_tlog = None
        if cfg.log_dir:
            d = Path(cfg.log_dir)
            d.mkdir(parents=True, exist_ok=True)
            stamp = time.strftime("%Y%m%d-%H%M%S")
            ap_tlog = TlogWriter(d / f"{stamp}-autopilot.tlog")
            gcs_tlog = TlogWriter(d / f"{stamp}-gcs.tlog")
            self._tlogs = [ap_tlog, gcs_tlog]
            self._csv = GncCsvLog(d / f"{stamp}-gnc.csv")
            self.stats_path = d / f"{stamp}-stats.json"
        restored = self._restore_mission()
        self.ap_ep = await open_endpoint(cfg.autopilot.url, source_system=cfg.system_id,
                                         source_component=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER,
                                         tlog=ap_tlog, name="autopilot",
                                         signing=self._signing_policy(cfg.autopilot, "autopilot", _AP_LINK_ID))
        self.gcs_ep = await open_endpoint(cfg.gcs.url, source_system=cfg.system_id,
                                          source_component=cfg.component_id, tlog=gcs_tlog, name="gcs",
                                          signing=self._signing_policy(cfg.gcs, "gcs", _GCS_LINK_ID))
        log.info("uvpilot daemon: autopilot %s, ground stations %s, %s at %.0f Hz",
                 cfg.autopilot.url, cfg.gcs.url, "lockstep" if cfg.lockstep else "real time", cfg.rate_hz)
        if restored:
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE, restored)
        self._spawn(self._autopilot_rx(), "autopilot-rx")
        self._spawn(self._gcs_rx(), "gcs-rx")
        self._spawn(self._telemetry(), "gcs-telemetry")
        self._spawn(self._monitor(), "link-monitor")
        if not cfg.lockstep:
            self._spawn(self._gnc_timer(), "gnc-loop")
        if self.store is not None:
            self._spawn(self._store_writer(), "mission-store")
        try:
            await self._stop.wait()
        finally:
            await self._shutdown()
        return 0

    def _signing_policy(self, link: LinkConfig, name: str, link_id: int) -> SigningPolicy | None:
        """The link's signing policy from its key file (checked again here: it may have changed)."""
        if link.signing_key_file is None:
            return None
        try:
            key = load_key(link.signing_key_file)
        except SigningKeyError as exc:
            raise ConfigError(str(exc), file=self.cfg.source, field=f"{name}.signing_key_file") from None
        log.info("%s link: MAVLink 2 signing on (key file %s, link id %d)", name, link.signing_key_file, link_id)
        return SigningPolicy(key, link_id)

    def _report_signing(self, now: float) -> None:
        """A STATUSTEXT when a link rejected packets since the last one, rate-limited per link."""
        for ep, tag in ((self.ap_ep, "ap"), (self.gcs_ep, "gcs")):
            if ep is None or ep.signing is None:
                continue
            c = ep.signing.counters
            told, t_told = self._signing_reported.get(tag, (0, -math.inf))
            if c.rejected != told and now - t_told >= _SIGNING_REPORT_PERIOD_S:
                self._signing_reported[tag] = (c.rejected, now)
                self._statustext(mavlink2.MAV_SEVERITY_WARNING,
                                 f"{tag} rejected {c.rejected_unsigned} unsigned {c.rejected_bad_signature} "
                                 f"badsig {c.rejected_replay} replay")

    def _restore_mission(self) -> str:
        """Seed the mission server from disk; the vehicle stays in HOLD until an explicit start."""
        if self.store is None:
            return ""
        try:
            stored = self.store.load()
        except ValueError as exc:
            log.error("%s", exc)
            return "uvpilot: stored mission unreadable, none loaded"
        if stored is not None and stored.fence:
            try:
                self.missions.seed_fence(stored.fence)
            except ValueError as exc:
                log.error("stored fence not loaded: %s", exc)
        if stored is None or not stored.items:
            return ""
        self.missions.seed(stored.items, stored.current_seq)
        self.mission_state = mavlink2.MISSION_STATE_PAUSED if stored.current_seq > 0 else \
            mavlink2.MISSION_STATE_NOT_STARTED
        return f"uvpilot: restored mission, {len(stored.items)} items, current {stored.current_seq}"

    def _persist(self) -> None:
        """Ask the store writer to save the mission; never blocks the GNC loop on the disk."""
        if self.store is not None:
            self._persist_wanted.set()

    async def _store_writer(self) -> None:
        """Writes the latest mission state off the event loop; later requests supersede earlier ones."""
        while True:
            await self._persist_wanted.wait()
            self._persist_wanted.clear()
            snapshot = (self.missions.items, self.missions.current_seq, self.missions.fence_items)  # on the loop thread
            error = await asyncio.to_thread(self._save, *snapshot)
            if error:
                self._statustext(mavlink2.MAV_SEVERITY_ERROR, "uvpilot: could not store the mission")

    def _save(self, items: tuple[Any, ...], current_seq: int, fence: tuple[Any, ...] = ()) -> str:
        """Runs on a worker thread: touches only the store; returns an error text or ''."""
        if self.store is None:
            return ""
        try:
            self.store.save(items, current_seq, fence)
        except OSError as exc:  # a full or read-only disk must not stop the vehicle
            log.error("could not store the mission: %s", exc)
            return str(exc)
        return ""

    def _spawn(self, coro: Any, name: str) -> None:
        task = asyncio.create_task(coro, name=name)
        task.add_done_callback(self._task_done)
        self._tasks.append(task)

    def _task_done(self, task: asyncio.Task[Any]) -> None:
        if task.cancelled():
            return
        exc = task.exception()
        if exc is not None:
            log.error("task %s failed: %r", task.get_name(), exc, exc_info=exc)
            self.request_stop()

    async def _shutdown(self) -> None:
        self._send_neutral()
        self._send_ap(self.ap.disengage(time.monotonic()))
        self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: shutting down, thrust stopped")
        await asyncio.sleep(0.05)  # let the last datagrams leave
        for t in self._tasks:
            t.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        if self._persist_wanted.is_set():
            self._save(self.missions.items, self.missions.current_seq, self.missions.fence_items)  # last change
        for ep in (self.ap_ep, self.gcs_ep):
            if ep is not None:
                log.info("%s link: %s", ep.name, ep.stats)
                if ep.signing is not None:
                    log.info("%s link signing: %s", ep.name, ep.signing.counters.summary())
                ep.close()
        st = self.stats
        log.info("gnc: %d steps, %d deadline misses, %d ground-station commands (%d dropped), %d autopilot losses",
                 st.gnc_steps, st.deadline_misses, st.gcs_commands, st.gcs_rejected, st.autopilot_losses)
        if self._csv is not None:
            self._csv.close()
        for tl in self._tlogs:
            tl.close()
        self.write_stats()

    def run_summary(self) -> dict[str, Any]:
        """Counters, loop timing and mission state now, as :mod:`uvpilot.service.run_stats` lays them out."""
        st = self.stats
        links = {ep.name: link_counters(ep.stats, ep.mav.total_bytes_sent)
                 for ep in (self.ap_ep, self.gcs_ep) if ep is not None}
        state = self._reported_mission_state()
        state_enum = mavlink2.enums["MISSION_STATE"].get(state)
        return build_run_summary(
            rate_hz=self.cfg.rate_hz, lockstep=self.cfg.lockstep, uptime_s=time.monotonic() - self._started_s,
            gnc_steps=st.gnc_steps, deadline_misses=st.deadline_misses, loop_periods_s=st.loop_periods_s,
            gcs_messages=st.gcs_messages, gcs_commands=st.gcs_commands, gcs_rejected=st.gcs_rejected,
            gcs_refused=st.gcs_refused, autopilot_losses=st.autopilot_losses, links=links,
            mission={"state": state, "state_name": state_enum.name if state_enum is not None else str(state),
                     "mode": self.mode.name, "items": len(self.missions.items),
                     "current_seq": self.missions.current_seq})

    def write_stats(self) -> None:
        """Write the run summary to :attr:`stats_path` (nothing without a log directory)."""
        if self.stats_path is None:
            return
        try:
            write_run_summary(self.stats_path, self.run_summary())
        except OSError as exc:  # a full disk must not turn a clean shutdown into a crash
            log.error("could not write %s: %s", self.stats_path, exc)
            return
        log.info("run summary: %s", self.stats_path)

    # ------------------------------------------------------------ autopilot
    async def _autopilot_rx(self) -> None:
        assert self.ap_ep is not None
        while True:
            msg = await self.ap_ep.recv()
            if msg is None:
                continue
            now = time.monotonic()
            if msg.get_type() == "COMMAND_ACK" and not self._ack_for_us(msg):
                continue  # an answer to another companion's command
            if msg.get_type() == "COMMAND_ACK":
                ev = self._ack_events.get(msg.command)
                if ev is not None:
                    ev.set()
            nav = self.ap.handle(msg, now)
            self._note_autopilot(msg, now)
            if not self._ap_seen and self.ap.identity is not None:
                self._ap_seen = True
                self._last_nav_rx_s = max(self._last_nav_rx_s, now)  # nav_stale_s of grace for the first frame
                self.ap_ep.send(self.ap.request_origin())
            if nav is not None and self.cfg.lockstep:
                self._gnc_step(nav, self._period_s)

    async def _gnc_timer(self) -> None:
        loop = asyncio.get_running_loop()
        next_t = loop.time()
        last = None
        while True:
            next_t += self._period_s
            delay = next_t - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
            else:
                self.stats.deadline_misses += 1
                if delay < -self._period_s:  # far behind: skip, do not burst
                    next_t = loop.time()
            now = loop.time()
            if last is not None and len(self.stats.loop_periods_s) < 1_000_000:
                self.stats.loop_periods_s.append(now - last)
            last = now
            if self.ap_lost:
                if not self._quad_blind_step(self._period_s):
                    self._send_neutral()  # reaches the autopilot if only its downlink died
                continue
            nav = self.ap.nav
            if nav is not None:
                self._gnc_step(nav, self._period_s)

    def _with_heartbeat(self, msgs: list[Any], now: float) -> list[Any]:
        """One companion HEARTBEAT a second on the autopilot link, from the start (a listening autopilot
        learns where we are); an adapter that composes its own (a firmware's) is left to send it."""
        if any(m.get_type() == "HEARTBEAT" for m in msgs):
            self._next_ap_heartbeat_s = now + _AP_HEARTBEAT_PERIOD_S
        elif now >= self._next_ap_heartbeat_s:
            self._next_ap_heartbeat_s = now + _AP_HEARTBEAT_PERIOD_S
            msgs = [companion_heartbeat(), *msgs]
        return msgs

    def _send_neutral(self) -> None:
        if self.ap_ep is not None and self.ap.identity is not None:
            self._send_ap(self.ap.neutral(time.monotonic()))

    def _send_ap(self, msgs: list[Any]) -> None:
        if self.ap_ep is not None:
            for m in msgs:
                self.ap_ep.send(m)

    def _on_autopilot_event(self, ev: AutopilotEvent) -> None:
        """Rebooted, control taken or engage failed: hold, report, and do not take control back."""
        log.warning("autopilot: %s", ev.detail)
        if self.mode in _STEERED:
            if self.mode == Mode.AUTO:
                self.mission_state = mavlink2.MISSION_STATE_PAUSED
            self.mode = Mode.HOLD
            self.gnc.stop()
            self._send_mission_current()
        self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, f"uvpilot: {ev.text}, holding")

    def _flying(self) -> bool:
        # a quadrotor cannot stop its thrust in the air: in HOLD it hovers where it is (in lockstep the
        # world waits instead, as it does for a boat that holds)
        steered = self.mode in _STEERED or (self.kind.hovers_in_hold and self.mode == Mode.HOLD
                                            and not self.cfg.lockstep)
        return (steered and self.ap.armed and not self.ap_lost and not self._fs_stop and self.gnc.active
                and self.ap.in_control)

    def _gnc_step(self, nav: NavState, dt_s: float) -> None:
        assert self.ap_ep is not None
        if self.kind.can_land and self._quad_nav_gap(nav, dt_s):
            return  # no navigation: the blind descent was sent instead
        if not self._flying():
            if not self.cfg.lockstep:
                self._send_neutral()
            return
        out = self.gnc.step(nav, dt_s)
        self.stats.gnc_steps += 1
        self._last_out = out
        if self.kind.can_land:
            self._quad_after_step(out, nav)
        g = out.guidance
        if g is not None and self._route is not None and self.mode == Mode.AUTO:
            for idx in g.reached:
                self._send_gcs(mavlink2.MAVLink_mission_item_reached_message(self._route.mission_seq[idx]))
            if g.finished:
                # a mission ending in NAV_RETURN_TO_LAUNCH keeps station at home (RTL); others stop (HOLD)
                self.mode = Mode.RTL if self._route.hold_at_end else Mode.HOLD
                self.mission_state = mavlink2.MISSION_STATE_COMPLETE
                self.missions.set_current(0)  # a new start flies the mission again from the top
                self._persist()
                self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: mission complete")
                self._send_mission_current()
            elif g.reached:
                self.missions.set_current(self._route.mission_seq[g.target_index])
                self._persist()  # a restart resumes from the waypoint being flown to
                self._send_mission_current()
        self._send_ap(self.ap.setpoints(out, nav, time.monotonic()))
        if self._csv is not None:
            self._csv.write(self._log_row(nav, out), time.monotonic())

    @staticmethod
    def _log_row(nav: NavState, out: GncOutput) -> dict[str, float]:
        """The daemon has no truth: its rows carry the navigation solution in the truth columns."""
        return {
            "t_s": nav.t_s, "north_m": nav.north_m, "east_m": nav.east_m, "psi_rad": nav.yaw_rad,
            "u_mps": nav.surge_mps, "v_mps": nav.sway_mps, "r_rad_s": nav.yaw_rate_rad_s,
            "crab_rad": math.atan2(nav.sway_mps, nav.surge_mps) if nav.speed_over_ground_mps > 1e-6 else 0.0,
            "rudder_saturated": float(abs(getattr(out.command, "steering", 0.0)) >= 1.0),
            **decision_columns(out.command, out.guidance, out.tau_r_nm),
        }

    async def _monitor(self) -> None:
        while True:
            await asyncio.sleep(0.1)
            now = time.monotonic()
            if self._ap_seen:  # before the first autopilot HEARTBEAT the daemon is booting: nothing to guard
                self._apply_failsafe(self.failsafe.step(self._failsafe_inputs(now)))
            self._send_ap(self._with_heartbeat(self.ap.periodic(now), now))
            for ev in self.ap.pop_events():
                self._on_autopilot_event(ev)
            self._poll_missions(now)
            self._report_signing(now)

    # ------------------------------------------------------------ failsafes
    def _note_autopilot(self, msg: Any, now: float) -> None:
        """Failsafe inputs from the autopilot: when navigation frames arrive, and the battery."""
        ident = self.ap.identity
        if ident is None or msg.get_srcSystem() != ident.system_id:
            return
        mtype = msg.get_type()
        if mtype in ("LOCAL_POSITION_NED", "ATTITUDE") and self.ap.nav is not None:
            self._last_nav_rx_s = now  # a re-sent lockstep frame counts: the solution is current
        elif mtype in ("SYS_STATUS", "BATTERY_STATUS") and msg.battery_remaining >= 0:  # -1: not reported
            self._battery_fraction = min(1.0, msg.battery_remaining / 100.0)

    def _failsafe_inputs(self, now: float) -> FailsafeInputs:
        return FailsafeInputs(
            t_s=now, last_gcs_heartbeat_s=self._last_gcs_heartbeat_s,
            last_autopilot_heartbeat_s=self.ap.last_heartbeat_s, last_nav_s=self._last_nav_rx_s,
            battery_fraction=self._battery_fraction, fence_clearance_m=self._fence_clearance_m(),
            actuator_fault_unrecoverable=self._actuator_failed(), gcs_required=True)

    def _fence_clearance_m(self) -> float:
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

    def _actuator_failed(self) -> bool:
        """The last controller estimate says an actuator is beyond compensation (see failsafe.py)."""
        if self._last_out is None:
            return False
        return self.kind.actuator_failed(self.vessel, self._last_out, self.cfg.failsafe)

    def _apply_failsafe(self, d: FailsafeDecision) -> None:
        """Report every raised / cleared cause, then act on the selected action when it changes."""
        actions = self.cfg.failsafe.actions
        for text, cause, raised in d.events:
            if not raised:
                sev = mavlink2.MAV_SEVERITY_NOTICE
            elif actions[cause] == Action.CONTINUE:
                sev = mavlink2.MAV_SEVERITY_WARNING
            else:
                sev = mavlink2.MAV_SEVERITY_CRITICAL
            self._statustext(sev, text)
            if cause == Cause.AUTOPILOT_LOST and raised:
                self.stats.autopilot_losses += 1
                self.ap.forget_frames()  # frames from before the loss are not trusted
            elif cause == Cause.AUTOPILOT_LOST:
                self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: autopilot link regained")
        self.ap_lost = Cause.AUTOPILOT_LOST in d.active
        self._fs_active = d.active
        prev, act = self.failsafe_action, d.action
        if self.kind.can_land:
            act = self._quad_action(act)  # no stop thrust in the air
        self.failsafe_action = act
        if act == Action.STOP_THRUST:
            self._fs_stop = True
            self._fs_stop_causes |= {c for c in d.active if actions[c] == Action.STOP_THRUST}
        elif self._fs_stop:
            self._release_stop()
        if act == prev:
            return
        reason = ", ".join(sorted(c.value for c in d.active if actions[c] == d.action))
        if self._quad_landing() and act < Action.LAND:
            return  # a failsafe landing goes on when its cause clears or a milder one comes
        if act == Action.HOLD:
            self._failsafe_hold(reason)
        elif act == Action.LAND:
            self._failsafe_land(reason)
        elif act == Action.RETURN and self._return_to_launch(reason) != mavlink2.MAV_RESULT_ACCEPTED:
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: cannot return: {reason}"[:50])

    def _release_stop(self) -> None:
        """A STOP_THRUST ended: resume after a data-path gap, otherwise hold."""
        causes, self._fs_stop_causes = self._fs_stop_causes, set()
        self._fs_stop = False
        if causes <= RESUMES_ON_CLEAR:
            if self.mode in _STEERED:
                self.gnc.resume_controllers()  # no stale derivative kick after the gap
        else:
            self._failsafe_hold(", ".join(sorted(c.value for c in causes)))

    def _failsafe_hold(self, reason: str) -> None:
        if self.mode not in _STEERED:
            return
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.mode = Mode.HOLD
        self.gnc.stop()
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: holding: {reason}"[:50])
        self._send_mission_current()

    # ------------------------------------------------------------ quadrotor failsafes
    def _quad_on_ground(self) -> bool:
        """Disarmed, not flown, landed by the pipeline, or shown on the ground by the last frame flown on."""
        if not self.ap.armed or not self.gnc.active:
            return True
        if self._last_out is not None and self._last_out.diag.get("landed") == 1.0:
            return True
        nav = self._quad_last_nav
        return not self._blind_active and nav is not None and nav_on_ground(nav, self._landed_altitude_m())

    def _landed_altitude_m(self) -> float:
        assert self.cfg.reference is not None
        return self.cfg.reference.landed_altitude_m

    def _quad_action(self, act: Action) -> Action:
        """STOP_THRUST acts only on the ground; in the air it is LAND (said once when it changes)."""
        applied = self.kind.failsafe_action(act, self._quad_on_ground())
        if applied != act and self.failsafe_action != applied:
            self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, "uvpilot: no stop thrust in the air: landing")
        return applied

    def _quad_landing(self) -> bool:
        """A landing a failsafe started is being flown (a ground-station command replaces the route)."""
        return self._fs_land_route is not None and self.gnc.route is self._fs_land_route

    def _failsafe_land(self, reason: str) -> None:
        """Descend where the vehicle is (mode LAND, the pipeline's land leg); blind while navigation is gone."""
        nav = self.ap.nav or self._quad_last_nav
        if self._quad_on_ground() or nav is None or self._quad_landing():
            return  # nothing to land, or landing already
        assert self.cfg.reference is not None
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        route = land_here_route(self.cfg.reference.vertical_speed_mps)
        self._fs_land_route = route
        self.gnc.start(route, nav)
        self.mode = Mode.LAND  # ArduCopter's LAND (9) / PX4's AUTO.LAND in the HEARTBEAT
        self._send_ap(self.ap.engage(time.monotonic()))
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: landing: {reason}"[:50])
        self._send_mission_current()

    def _land_here(self, reason: str) -> int:
        """A ground station's LAND (the mode, or MAV_CMD_NAV_LAND here): the failsafe's landing, commanded."""
        if self._fs_stop:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        if self.ap.nav is None or self.ap_lost or self._quad_on_ground():
            return mavlink2.MAV_RESULT_DENIED  # nothing to land, or nothing to land on
        self._failsafe_land(reason)
        return mavlink2.MAV_RESULT_ACCEPTED

    def _quad_return_and_land(self) -> int:
        """RTL for a quadrotor: fly home at the present altitude and land there."""
        nav = self.ap.nav
        if self._fs_stop:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        if nav is None or not self.ap.armed or self.ap_lost:
            return mavlink2.MAV_RESULT_DENIED
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        self.gnc.start(return_and_land_route(self._home_ne, -nav.down_m, self.cfg.default_speed_mps), nav)
        self._guided_speed_mps = self.cfg.default_speed_mps
        self.mode = Mode.RTL
        self._send_ap(self.ap.engage(time.monotonic()))
        if self.cfg.lockstep:
            self._gnc_step(nav, self._period_s)
        return mavlink2.MAV_RESULT_ACCEPTED

    def _quad_after_step(self, out: Any, nav: NavState) -> None:
        """Remember the frame flown on; a failsafe landing or an RTL that has landed leaves the mode for HOLD."""
        if self._quad_last_nav is None or nav.t_s != self._quad_last_nav.t_s:
            self._pwm_at_nav = self._pwm_since_nav[-1] if self._pwm_since_nav else None
            self._pwm_since_nav = []
        self._quad_last_nav = nav
        if len(self._pwm_since_nav) < 1000:  # 10 s at 100 Hz: a prediction that old is not worth replaying
            self._pwm_since_nav.append(np.asarray(out.pwm, dtype=float).copy())
        if out.diag.get("landed") == 1.0 and self.mode in (Mode.GUIDED, Mode.RTL, Mode.LAND):
            self.mode = Mode.HOLD  # idle on the ground; HOLD does not take off again
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: landed, motors idle")

    def _quad_in_air(self) -> bool:
        return self.ap.armed and self.gnc.active and not self._quad_on_ground()

    def _quad_nav_gap(self, nav: NavState, dt_s: float) -> bool:
        """True when the navigation is stale in the air and the blind descent was sent for this period.

        When fresh frames come back after a blind descent: on the ground the motors idle, in
        the air the landing goes on closed loop from where the vehicle is.
        """
        stale = time.monotonic() - self._last_nav_rx_s > self.cfg.failsafe.nav_stale_s
        if stale and not self.cfg.lockstep:
            return self._quad_blind_step(dt_s)
        if self._blind_active:
            self._blind_active = False
            self._quad_last_nav, self._pwm_since_nav = nav, []
            if nav_on_ground(nav, self._landed_altitude_m()):
                self.gnc.disengage()
                self.mode = Mode.HOLD
                self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: navigation back: on the ground, idle")
            else:
                assert self.cfg.reference is not None
                if not self._quad_landing():
                    self._fs_land_route = land_here_route(self.cfg.reference.vertical_speed_mps)
                assert self._fs_land_route is not None
                self.gnc.start(self._fs_land_route, nav)
                self.gnc.resume_controllers()
                self.mode = Mode.LAND
                self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: navigation back: landing")
        return False

    def _quad_blind_step(self, dt_s: float) -> bool:
        """In the air without navigation: send one period of the blind descent; False when not applicable."""
        if self._blind is None or not isinstance(self.ap, ActuatorAutopilot) or self.ap.identity is None:
            return False  # a flight controller (ArduCopter, PX4) runs its own failsafe on a neutral target
        if not self._blind_active:
            if not (self.ap.armed and self.gnc.active) or self._quad_on_ground():
                return False
            last = self._quad_last_nav
            self._blind.reset(last, self._pwm_at_nav, self._pwm_since_nav, self._period_s)
            self._blind_active = True
            self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, "uvpilot: no navigation: blind descent")
        q = self.vessel
        assert isinstance(q, QuadrotorParams)
        cmd = MotorCommand.from_pwm(self._blind.step(dt_s), q.pwm_min, q.pwm_max).clamped().wire_rounded()
        frame_t = self._quad_last_nav.t_s if self._quad_last_nav is not None else 0.0
        self._send_ap([self.ap.demand(cmd, frame_t)])
        return True

    def _on_fence_changed(self) -> None:
        n = len(self.missions.fence_items)
        if n:
            text = f"uvpilot: fence uploaded, {n} items"
        elif self.cfg.fence_items:
            text = "uvpilot: fence cleared, configured fence in force"
        else:
            text = "uvpilot: fence cleared"
        self._statustext(mavlink2.MAV_SEVERITY_INFO, text)

    def _system_status(self) -> int:
        """HEARTBEAT system_status: EMERGENCY with an actuator failure acted on, CRITICAL in a failsafe."""
        if self.ap_lost:
            return mavlink2.MAV_STATE_CRITICAL if self._ap_seen else mavlink2.MAV_STATE_BOOT
        if self.failsafe_action != Action.CONTINUE:
            acting = self.cfg.failsafe.actions.get(Cause.ACTUATOR_FAULT) != Action.CONTINUE
            if Cause.ACTUATOR_FAULT in self._fs_active and acting:
                return mavlink2.MAV_STATE_EMERGENCY  # it has lost control over part of the vehicle
            return mavlink2.MAV_STATE_CRITICAL
        return mavlink2.MAV_STATE_ACTIVE if self.ap.armed else mavlink2.MAV_STATE_STANDBY

    def _poll_missions(self, now: float) -> None:
        for m in self.missions.poll(now):
            self._send_gcs(m)

    # ------------------------------------------------------------ ground stations
    def _send_gcs(self, msg: Any) -> None:
        if self.gcs_ep is not None:
            self.gcs_ep.send(msg)

    def _statustext(self, severity: int, text: str) -> None:
        log.info("%s", text)
        self._send_gcs(mavlink2.MAVLink_statustext_message(severity, text.encode()[:50]))

    def _send_mission_current(self) -> None:
        """The mission server's current item is kept on the waypoint being flown to."""
        state, seq = self._reported_mission_state(), self.missions.current_seq
        if state == mavlink2.MISSION_STATE_COMPLETE and self._route is not None:
            seq = self._route.mission_seq[-1]  # done: report the last item reached, as PX4 does and MAVSDK expects
        self._send_gcs(mavlink2.MAVLink_mission_current_message(seq, len(self.missions.items), state, 0))

    def _reported_mission_state(self) -> int:
        if not self.missions.items:
            return mavlink2.MISSION_STATE_NO_MISSION
        return self.mission_state

    async def _telemetry(self) -> None:
        while True:
            now = time.monotonic()
            for msg_id in self.streams.due(now):
                self._send_stream(msg_id)
            await asyncio.sleep(min(0.2, max(0.005, self.streams.next_due_s(time.monotonic()) - time.monotonic())))

    def _send_stream(self, msg_id: int) -> bool:
        """Send one message of a stream (or on request); False when there is nothing to send yet."""
        nav = self.ap.nav
        if msg_id == mavlink2.MAVLINK_MSG_ID_HEARTBEAT:
            self._send_heartbeat()
        elif msg_id == mavlink2.MAVLINK_MSG_ID_SYS_STATUS:
            self._send_sys_status()
        elif msg_id == mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT:
            self._send_mission_current()
        elif msg_id == mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            self._send_gcs(self._autopilot_version())
        elif msg_id == mavlink2.MAVLINK_MSG_ID_HOME_POSITION:
            home = self._home_position()
            if home is None:
                return False
            self._send_gcs(home)
        elif nav is None:
            return False
        elif msg_id == mavlink2.MAVLINK_MSG_ID_ATTITUDE:
            self._send_gcs(telemetry.attitude(nav))
        elif msg_id == mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            self._send_gcs(telemetry.local_position_ned(nav))
        elif msg_id == mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            if self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
                return False
            self._send_gcs(telemetry.global_position_int(nav, self.ap.origin_lat_deg, self.ap.origin_lon_deg))
        elif msg_id == mavlink2.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT:
            if self._last_out is None or self._last_out.guidance is None or self.mode not in _STEERED:
                return False
            self._send_nav_controller(nav, self._last_out)
        else:
            return False
        return True

    def _autopilot_version(self) -> Any:
        """Only the capabilities uvpilot really has."""
        caps = (mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE)
        major, minor, patch = (int(x) for x in __version__.split(".")[:3])
        sw = (major << 24) | (minor << 16) | (patch << 8) | mavlink2.FIRMWARE_VERSION_TYPE_DEV
        return mavlink2.MAVLink_autopilot_version_message(caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
                                                          self.cfg.system_id)

    def _home_position(self) -> Any | None:
        """Home is where the vehicle was armed (the origin before that)."""
        if self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
            return None
        n, e = self._home_ne
        lat, lon = geodetic_from_ned(n, e, self.ap.origin_lat_deg, self.ap.origin_lon_deg)
        return mavlink2.MAVLink_home_position_message(
            int(round(float(lat) * 1e7)), int(round(float(lon) * 1e7)), 0, float(n), float(e), 0.0,
            [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0)

    def _send_heartbeat(self) -> None:
        base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink2.MAV_MODE_FLAG_GUIDED_ENABLED
        if self.mode in (Mode.AUTO, Mode.RTL, Mode.LAND):
            base |= mavlink2.MAV_MODE_FLAG_AUTO_ENABLED
        if self.ap.armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        state = self._system_status()
        self._send_gcs(mavlink2.MAVLink_heartbeat_message(
            self.kind.mav_type, mavlink2.MAV_AUTOPILOT_GENERIC, base,
            encode_custom_mode(self.mode, self.cfg.mode_encoding, self.kind.modes), state, 3))

    def _send_sys_status(self) -> None:
        sensors = mavlink2.MAV_SYS_STATUS_SENSOR_GPS | mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
        health = 0 if self.ap_lost else sensors
        self._send_gcs(mavlink2.MAVLink_sys_status_message(sensors, sensors, health, 0, 0, -1, -1,
                                                           0, 0, 0, 0, 0, 0))

    def _send_nav_controller(self, nav: NavState, out: GncOutput) -> None:
        g = out.guidance
        assert g is not None
        self._send_gcs(telemetry.nav_controller_output(g.heading_cmd_rad, g.wp_dist_m,
                                                       g.speed_cmd_mps - nav.speed_over_ground_mps, g.xtrack_m))

    async def _gcs_rx(self) -> None:
        assert self.gcs_ep is not None
        while True:
            msg = await self.gcs_ep.recv()
            if msg is None:
                continue
            self.stats.gcs_messages += 1
            try:
                await self._handle_gcs(msg)
            except (ValueError, TypeError, OverflowError, KeyError, IndexError) as exc:
                # a well-formed packet with values we cannot use: drop it, never crash
                self.stats.gcs_rejected += 1
                log.warning("dropped %s from GCS: %s", msg.get_type(), exc)

    def _ack_for_us(self, msg: Any) -> bool:
        """A COMMAND_ACK from the autopilot answers us (or is broadcast, 0, as MAVLink 1 senders leave it)."""
        ts, tc = getattr(msg, "target_system", 0), getattr(msg, "target_component", 0)
        return ts in (0, self.cfg.system_id) and tc in (0, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER)

    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.cfg.system_id) and tc in (0, self.cfg.component_id)

    async def _handle_gcs(self, msg: Any) -> None:
        mtype = msg.get_type()
        now = time.monotonic()
        if mtype == "HEARTBEAT":
            if msg.type == mavlink2.MAV_TYPE_GCS:
                self._last_gcs_heartbeat_s = now  # what the ground-station-loss failsafe watches
            return
        if mtype.startswith("MISSION_"):
            self._upload_check.note(msg, msg.get_srcSystem(), msg.get_srcComponent())
            before = (self.missions.revision, self.missions.current_seq, self.missions.fence_revision)
            for reply in self.missions.handle(msg, now, msg.get_srcSystem(), msg.get_srcComponent()):
                self._send_gcs(reply)
            if self.missions.revision != before[0]:
                self._on_mission_changed()
            if self.missions.fence_revision != before[2]:
                self._on_fence_changed()
            if (self.missions.revision, self.missions.current_seq, self.missions.fence_revision) != before:
                self._persist()
            return
        if mtype in ("COMMAND_LONG", "COMMAND_INT") and self._for_us(msg):
            self.stats.gcs_commands += 1
            self._requested = []
            result = await self._command(msg)
            for wanted in self._requested:  # REQUEST_MESSAGE: answer what we can, refuse the rest
                if not (self.streams.supports(wanted) or wanted == mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION):
                    result = mavlink2.MAV_RESULT_UNSUPPORTED
            if result != mavlink2.MAV_RESULT_ACCEPTED:
                self.stats.gcs_refused += 1
            self._send_gcs(mavlink2.MAVLink_command_ack_message(
                msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
            if result == mavlink2.MAV_RESULT_ACCEPTED:
                for wanted in self._requested:
                    if not self._send_stream(wanted):
                        log.info("requested message %d not available yet", wanted)
        elif mtype == "SET_MODE" and msg.target_system == self.cfg.system_id:
            mode = decode_set_mode(int(msg.base_mode), int(msg.custom_mode), 0, self.kind.modes)
            if mode is not None:
                self._set_mode(mode)

    def _on_mission_changed(self) -> None:
        """A new, cleared or re-pointed mission: never keep flying the old one."""
        if self.mode == Mode.AUTO:
            self.mode = Mode.HOLD
            self.gnc.stop()
            self._statustext(mavlink2.MAV_SEVERITY_WARNING, "uvpilot: mission changed, holding")
        self._route = None
        self.mission_state = (mavlink2.MISSION_STATE_NOT_STARTED if self.missions.items
                              else mavlink2.MISSION_STATE_NO_MISSION)
        self._send_mission_current()

    async def _command(self, msg: Any) -> int:
        c = msg.command
        if msg.get_type() == "COMMAND_INT":
            # x, y are degE7 in a global frame; as floats here they are only used by DO_REPOSITION
            p = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        else:
            p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        handled = self._guidance_command(msg, c, p)
        if handled is not None:
            return handled
        if c == mavlink2.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] not in (0.0, 1.0):
                return mavlink2.MAV_RESULT_DENIED
            return await self._arm(p[0] == 1.0)
        if c == mavlink2.MAV_CMD_MISSION_START:
            first = int(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None
            return self._start_mission(first)
        if c == mavlink2.MAV_CMD_DO_SET_MODE:
            sub = p[2] if math.isfinite(p[2]) else 0.0  # an unused param3 may come as NaN
            if not all(math.isfinite(x) and x == int(x) for x in (p[0], p[1], sub)):
                return mavlink2.MAV_RESULT_DENIED
            mode = decode_set_mode(int(p[0]), int(p[1]), int(sub), self.kind.modes)  # ArduPilot or PX4
            return mavlink2.MAV_RESULT_UNSUPPORTED if mode is None else self._set_mode(mode)
        if c == mavlink2.MAV_CMD_DO_PAUSE_CONTINUE:
            if p[0] not in (0.0, 1.0):  # the spec has 0 pause, 1 continue; anything else is not a request
                return mavlink2.MAV_RESULT_DENIED
            return self._set_mode(Mode.AUTO if p[0] == 1.0 else Mode.HOLD)
        if c == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self.streams.set_interval(int(p[0]), p[1]) if math.isfinite(p[0]) else mavlink2.MAV_RESULT_DENIED
        if c in (mavlink2.MAV_CMD_REQUEST_MESSAGE, mavlink2.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES):
            wanted = mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION if c != mavlink2.MAV_CMD_REQUEST_MESSAGE else p[0]
            if not math.isfinite(wanted):
                return mavlink2.MAV_RESULT_DENIED
            self._requested.append(int(wanted))  # sent after the ACK, as the protocol asks
            return mavlink2.MAV_RESULT_ACCEPTED
        return mavlink2.MAV_RESULT_UNSUPPORTED

    def _arm_refused(self, arm: bool, why: str) -> None:
        """Say why an arm (or disarm) request failed, as ArduPilot's "PreArm: ..." does."""
        self._statustext(mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: {'arm' if arm else 'disarm'} refused: {why}"[:50])

    async def _arm(self, arm: bool) -> int:
        if self.ap_lost or self.ap.identity is None or self.ap_ep is None:
            self._arm_refused(arm, "autopilot not connected")
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        if not arm:
            self.mode = Mode.HOLD
            self.gnc.stop()
            if self.mission_state == mavlink2.MISSION_STATE_ACTIVE:
                self.mission_state = mavlink2.MISSION_STATE_PAUSED
        ev = asyncio.Event()
        self._ack_events[mavlink2.MAV_CMD_COMPONENT_ARM_DISARM] = ev
        self.ap.acks.pop(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, None)
        self.ap_ep.send(self.ap.arm_command(arm))
        try:
            await asyncio.wait_for(ev.wait(), _AP_ACK_WAIT_S)
        except asyncio.TimeoutError:
            self._arm_refused(arm, "no answer from autopilot")
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        finally:
            self._ack_events.pop(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, None)
        result = self.ap.acks.get(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, mavlink2.MAV_RESULT_FAILED)
        if result != mavlink2.MAV_RESULT_ACCEPTED:
            self._arm_refused(arm, f"autopilot refused (result {result})")
        if result == mavlink2.MAV_RESULT_ACCEPTED:
            self.ap.armed = arm  # the autopilot's next HEARTBEAT will confirm it
            if arm and self.ap.nav is not None:
                self._home_ne = (self.ap.nav.north_m, self.ap.nav.east_m)
                home = self._home_position()
                if home is not None:
                    self._send_gcs(home)
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: armed" if arm else "uvpilot: disarmed")
        return result

    def _set_mode(self, custom_mode: Mode) -> int:
        if custom_mode == Mode.HOLD:
            if self.mode in _STEERED:
                if self.mode == Mode.AUTO:
                    self.mission_state = mavlink2.MISSION_STATE_PAUSED
                self.mode = Mode.HOLD
                self.gnc.stop()
            return mavlink2.MAV_RESULT_ACCEPTED
        if custom_mode == Mode.AUTO:
            return self._start_mission(None)
        if custom_mode == Mode.GUIDED:
            if self.mode == Mode.GUIDED:
                return mavlink2.MAV_RESULT_ACCEPTED
            nav = self.ap.nav
            if nav is None or not self.ap.armed or self.ap_lost:
                return mavlink2.MAV_RESULT_DENIED
            return self._fly_to((nav.north_m, nav.east_m), self.cfg.default_speed_mps, Mode.GUIDED)
        if custom_mode == Mode.RTL:
            return self._return_to_launch("mode change")
        if custom_mode == Mode.LAND and self.kind.can_land:
            return self._land_here("mode change")
        return mavlink2.MAV_RESULT_UNSUPPORTED

    # ------------------------------------------------------------ guided, return to launch
    def _max_speed_mps(self) -> float:
        """The fastest a guided target may ask for (the vehicle kind's limit)."""
        return self.kind.max_speed_mps(self.vessel, self.cfg)

    def _fly_to(self, target_ne: tuple[float, float], speed_mps: float, mode: Mode) -> int:
        """Fly straight to ``target_ne`` and keep station there, in ``mode`` (GUIDED or RTL)."""
        nav = self.ap.nav
        if self._fs_stop:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED  # a stop-thrust failsafe is in force
        if nav is None or not self.ap.armed or self.ap_lost:
            return mavlink2.MAV_RESULT_DENIED
        if self.mode == Mode.AUTO:
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
        route = Route(np.array([target_ne], dtype=float), (speed_mps,), (None,), (0,), (), True)
        self.gnc.start(route, nav)
        self._guided_speed_mps = speed_mps
        self.mode = mode
        self._send_ap(self.ap.engage(time.monotonic()))  # a real autopilot must be in its guided mode too
        if self.cfg.lockstep:
            self._gnc_step(nav, self._period_s)  # answer the frame the autopilot is waiting on
        return mavlink2.MAV_RESULT_ACCEPTED

    def _return_to_launch(self, reason: str) -> int:
        """Fly to home (where armed) and keep station there (a quadrotor lands); the mission, if any, is paused."""
        if self.kind.can_land:
            result = self._quad_return_and_land()
        else:
            result = self._fly_to(self._home_ne, self.cfg.default_speed_mps, Mode.RTL)
        if result == mavlink2.MAV_RESULT_ACCEPTED:
            self._statustext(mavlink2.MAV_SEVERITY_NOTICE, f"uvpilot: returning to launch ({reason})"[:50])
        return result

    def _guidance_command(self, msg: Any, c: int, p: tuple[float, ...]) -> int | None:
        """Commands of modes and guidance; None for a command this does not handle."""
        if c == mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return self._return_to_launch("commanded")
        if c == mavlink2.MAV_CMD_NAV_LAND and self.kind.can_land:
            # here only: latitude/longitude 0 or NaN (ArduCopter's "current location"); elsewhere is a mission's job
            if not all(x == 0.0 or math.isnan(x) for x in (p[4], p[5])):
                return mavlink2.MAV_RESULT_UNSUPPORTED
            return self._land_here("commanded")
        if c == mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT:
            return self._set_mission_current(p[0])
        if c == mavlink2.MAV_CMD_DO_CHANGE_SPEED:
            return self._change_speed(p[1])
        if c == mavlink2.MAV_CMD_DO_REPOSITION:
            return self._reposition(msg, p)
        return None

    def _set_mission_current(self, seq_f: float) -> int:
        n = len(self.missions.items)
        if not (math.isfinite(seq_f) and seq_f == int(seq_f) and 0 <= seq_f < n):
            return mavlink2.MAV_RESULT_FAILED  # the spec's answer for a seq out of range or no mission
        seq = int(seq_f)
        if self.mode == Mode.AUTO:
            result = self._start_mission(seq)  # re-route from that item, sends MISSION_CURRENT
            if result != mavlink2.MAV_RESULT_ACCEPTED:
                return result
        else:
            self.missions.set_current(seq)
            self._persist()
            self._send_mission_current()
        return mavlink2.MAV_RESULT_ACCEPTED

    def _change_speed(self, speed_mps: float) -> int:
        if speed_mps == -1.0:
            return mavlink2.MAV_RESULT_ACCEPTED  # "no change"
        if not (math.isfinite(speed_mps) and speed_mps > 0) or speed_mps > self._max_speed_mps():
            return mavlink2.MAV_RESULT_DENIED
        if self.mode not in _STEERED or not self.gnc.active:
            return mavlink2.MAV_RESULT_DENIED  # nothing is being flown to apply it to
        self.gnc.set_speed(speed_mps)
        self._guided_speed_mps = speed_mps
        return mavlink2.MAV_RESULT_ACCEPTED

    def _reposition(self, msg: Any, p: tuple[float, ...]) -> int:
        change_mode = int(p[1]) & mavlink2.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE if math.isfinite(p[1]) else 0
        if self.mode != Mode.GUIDED and not change_mode:
            return mavlink2.MAV_RESULT_DENIED
        speed = p[0]
        if speed == -1.0 or math.isnan(speed) or speed == 0.0:
            speed = self._guided_speed_mps if self.mode == Mode.GUIDED else self.cfg.default_speed_mps
        elif not (math.isfinite(speed) and 0 < speed <= self._max_speed_mps()):
            return mavlink2.MAV_RESULT_DENIED
        if msg.get_type() == "COMMAND_INT":
            if msg.frame not in (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT,
                                 mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT):
                return mavlink2.MAV_RESULT_UNSUPPORTED
            lat, lon = p[4] / 1e7, p[5] / 1e7
        else:
            lat, lon = p[4], p[5]
        if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90 and abs(lon) <= 180):
            return mavlink2.MAV_RESULT_DENIED
        if self.ap.origin_lat_deg is None or self.ap.origin_lon_deg is None:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED  # no origin to place the target yet
        n, e = ned_from_geodetic(lat, lon, self.ap.origin_lat_deg, self.ap.origin_lon_deg)
        if math.hypot(float(n), float(e)) > _MAX_REPOSITION_M:
            return mavlink2.MAV_RESULT_DENIED
        return self._fly_to((float(n), float(e)), float(speed), Mode.GUIDED)

    def _start_mission(self, first_seq: int | None) -> int:
        nav = self.ap.nav
        if not self.missions.items or not self.ap.armed or self.ap_lost or nav is None:
            return mavlink2.MAV_RESULT_DENIED
        if self._fs_stop:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED  # no thrust may be given now
        try:
            route = self._route_from(first_seq)
        except ValueError as exc:
            self._statustext(mavlink2.MAV_SEVERITY_ERROR, f"uvpilot: mission rejected: {exc}"[:50])
            return mavlink2.MAV_RESULT_DENIED
        if route is None:
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED  # no origin yet for a global mission
        self._route = route
        self.gnc.start(route, nav)
        self.missions.set_current(route.mission_seq[0])
        self._persist()
        self.mode = Mode.AUTO
        self.mission_state = mavlink2.MISSION_STATE_ACTIVE
        self._send_ap(self.ap.engage(time.monotonic()))
        self._statustext(mavlink2.MAV_SEVERITY_INFO, f"uvpilot: mission started, {len(route)} waypoints")
        self._send_mission_current()
        if self.cfg.lockstep:
            self._gnc_step(nav, self._period_s)  # answer the frame the autopilot is waiting on
        return mavlink2.MAV_RESULT_ACCEPTED

    def _route_from(self, first_seq: int | None) -> Route | QuadRoute | None:
        items = self.missions.items
        needs_origin = any(it.frame != mavlink2.MAV_FRAME_LOCAL_NED for it in items
                           if it.command in (mavlink2.MAV_CMD_NAV_WAYPOINT, mavlink2.MAV_CMD_NAV_LOITER_TIME))
        if needs_origin and self.ap.origin_lat_deg is None:
            if self.ap_ep is not None:
                self.ap_ep.send(self.ap.request_origin())
            return None
        lat = self.ap.origin_lat_deg if self.ap.origin_lat_deg is not None else 0.0
        lon = self.ap.origin_lon_deg if self.ap.origin_lon_deg is not None else 0.0
        start = first_seq if first_seq is not None else self.missions.current_seq
        # flown in execution order from ``start`` (DO_JUMPs expanded); RTL goes to where armed
        return self.kind.items_route(items, lat, lon, self.cfg.default_speed_mps, home_ne=self._home_ne,
                                     first_seq=start)


def install_signal_handlers(daemon: Daemon) -> None:
    """SIGINT/SIGTERM stop the daemon cleanly (neutral demand, logs closed)."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, daemon.request_stop)
    loop.add_signal_handler(signal.SIGUSR1, daemon.write_stats)  # a snapshot of the run summary, keeps running
