"""``uvpilot run``: the companion-computer daemon.

It owns two MAVLink links per vehicle. Towards the autopilot it is a companion computer
(component MAV_COMP_ID_ONBOARD_COMPUTER) that reads the navigation solution and
sends actuator demands. Towards ground stations it *is* the vehicle (component 1).

What the vehicle does (modes, arming, mission execution, the MAV_CMD table, failsafe
reactions, landing, what the telemetry says) is decided by its pure
:class:`~uvpilot.supervisor.supervisor.Supervisor`. The daemon only moves bytes and time:
it hosts one :class:`VehicleContext` per vehicle (links, adapter, pipeline, supervisor),
turns what arrives and what the clock says into supervisor events, and carries out the
actions that come back. It owns the sockets, the tasks, the clock, the logs (tlog, CSV, run
summary), the signing reports and the mission store's disk I/O.

The GNC loop runs at ``rate_hz`` on the wall clock, or, with ``lockstep``, once per
navigation frame the autopilot sends (the SITL then advances only when our demand
for that frame has arrived). The monitor ticks every 0.1 s. Every task is owned, named,
cancelled on shutdown, and its exceptions are logged.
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

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import LinkConfig, ServiceConfig
from uvpilot.errors import ConfigError
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.signing import SigningKeyError, SigningPolicy, load_key
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.models.signals import NavState
from uvpilot.models.vessel import VesselParams
from uvpilot.service.gnc_log import GncCsvLog
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.run_stats import build_run_summary, link_counters, write_run_summary
from uvpilot.supervisor.events import (Action, AnswerGcs, AutopilotAnswered, AutopilotSilent, AwaitAutopilotAck,
                                       ControlTick, Counted, Event, FailsafeDecided, FromAutopilot, FromGcs,
                                       LogLine, MissionLoaded, MonitorTick, PersistMission, RecordGncRow,
                                       SendAutopilot, SendGcs, ShuttingDown, StatusText, TelemetryTick)
from uvpilot.supervisor.failsafe import FailsafeDecision
from uvpilot.supervisor.supervisor import CommandArgs, Supervisor
from uvpilot.vehicles.modes import Mode

__all__ = ["Daemon", "DaemonStats", "VehicleContext"]

log = logging.getLogger("uvpilot.daemon")

_MONITOR_PERIOD_S = 0.1
#: a STATUSTEXT about rejected unsigned/forged/replayed packets at most this often per link
_SIGNING_REPORT_PERIOD_S = 5.0
#: the link ids we sign with: autopilot 0, ground stations 1
_AP_LINK_ID, _GCS_LINK_ID = 0, 1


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


@dataclass
class VehicleContext:
    """One vehicle the daemon hosts: its links, its autopilot adapter, its pipeline and its supervisor."""

    name: str
    supervisor: Supervisor
    stats: DaemonStats = field(default_factory=DaemonStats)
    ap_ep: MavlinkEndpoint | None = None
    gcs_ep: MavlinkEndpoint | None = None
    csv: GncCsvLog | None = None
    ack_events: dict[int, asyncio.Event] = field(default_factory=dict)

    @property
    def autopilot(self) -> Any:
        return self.supervisor.ap

    @property
    def pipeline(self) -> Any:
        return self.supervisor.gnc

    def send_gcs(self, msg: Any) -> None:
        if self.gcs_ep is not None:
            self.gcs_ep.send(msg)

    def send_autopilot(self, msgs: tuple[Any, ...] | list[Any]) -> None:
        if self.ap_ep is not None:
            for m in msgs:
                self.ap_ep.send(m)


def _forwarded(name: str, doc: str) -> property:
    """A daemon attribute that is the (single) vehicle's supervisor's ``name``; setting it runs what follows."""
    def get(self: "Daemon") -> Any:
        return getattr(self.vehicle.supervisor, name)

    def put(self: "Daemon", value: Any) -> None:
        setattr(self.vehicle.supervisor, name, value)
        self._execute(self.vehicle, self.vehicle.supervisor.take_actions())

    return property(get, put, doc=doc)


class Daemon:
    """The asyncio service hosting one vehicle (the structure holds a list of :class:`VehicleContext`)."""

    def __init__(self, config: ServiceConfig, vessel: VesselParams | QuadrotorParams) -> None:
        self._cfg = config
        self.vessel = vessel
        self.kind = config.kind
        pipeline = self.kind.pipeline(vessel, config)
        supervisor = Supervisor(config, vessel, build_autopilot(config.adapter, config.rate_hz), pipeline)
        self.vehicles: list[VehicleContext] = [VehicleContext("vehicle", supervisor)]
        self._stop = asyncio.Event()
        self._tasks: list[asyncio.Task[Any]] = []
        self._tlogs: list[TlogWriter] = []
        self._period_s = 1.0 / config.rate_hz
        self.store = MissionStore(config.state_dir) if config.state_dir else None
        self._persist_wanted = asyncio.Event()
        self._signing_reported: dict[str, tuple[int, float]] = {}  # link -> (rejected count, time) last told
        self._started_s = time.monotonic()
        self.stats_path: Path | None = None  # <log_dir>/<stamp>-stats.json, written at shutdown and on SIGUSR1

    # ------------------------------------------------------------ the one vehicle, as the tests drive it
    @property
    def vehicle(self) -> VehicleContext:
        """The vehicle of a one-vehicle daemon (the default, and the only configuration there is)."""
        return self.vehicles[0]

    @property
    def sup(self) -> Supervisor:
        return self.vehicle.supervisor

    @property
    def cfg(self) -> ServiceConfig:
        return self._cfg

    @cfg.setter
    def cfg(self, config: ServiceConfig) -> None:
        self._cfg = config
        self.sup.cfg = config

    @property
    def stats(self) -> DaemonStats:
        return self.vehicle.stats

    @property
    def ap_ep(self) -> MavlinkEndpoint | None:
        return self.vehicle.ap_ep

    @ap_ep.setter
    def ap_ep(self, ep: MavlinkEndpoint | None) -> None:
        self.vehicle.ap_ep = ep

    @property
    def gcs_ep(self) -> MavlinkEndpoint | None:
        return self.vehicle.gcs_ep

    @gcs_ep.setter
    def gcs_ep(self, ep: MavlinkEndpoint | None) -> None:
        self.vehicle.gcs_ep = ep

    ap = property(lambda self: self.sup.ap, doc="The vehicle's autopilot adapter.")
    gnc = property(lambda self: self.sup.gnc, doc="The vehicle's GNC pipeline.")
    missions = property(lambda self: self.sup.missions, doc="The vehicle's mission server.")
    streams = property(lambda self: self.sup.streams, doc="The vehicle's telemetry schedule.")
    failsafe = property(lambda self: self.sup.failsafe, doc="The vehicle's failsafe monitor.")
    mode = _forwarded("mode", "The vehicle's mode.")
    mission_state = _forwarded("mission_state", "MISSION_STATE of the mission.")
    ap_lost = _forwarded("ap_lost", "The autopilot link is lost (or not yet heard).")
    failsafe_action = _forwarded("failsafe_action", "The failsafe action in force.")
    _ap_seen = _forwarded("ap_seen", "The autopilot has been heard once.")
    _home_ne = _forwarded("home_ne", "Home (where armed), local north/east, m.")
    _fs_stop = _forwarded("fs_stop", "A stop-thrust failsafe is in force.")
    _fs_land_route = _forwarded("fs_land_route", "The landing route a failsafe started.")
    _blind = _forwarded("blind", "The blind descent of a vehicle that lands (None otherwise).")
    _blind_active = _forwarded("blind_active", "The blind descent is being flown.")
    _quad_last_nav = _forwarded("last_flown_nav", "The last navigation frame flown on.")
    _last_nav_rx_s = _forwarded("last_nav_rx_s", "When the last navigation frame arrived, s.")
    _last_out = _forwarded("last_out", "The pipeline's last output.")

    def _now(self) -> float:
        return time.monotonic()

    def _apply_failsafe(self, d: FailsafeDecision) -> None:
        self._deliver(self.vehicle, FailsafeDecided(d))

    def _call(self, fn: Any, *args: Any) -> Any:
        """Run one supervisor method at the daemon's time and carry out what it decided."""
        result = fn(*args)
        self._execute(self.vehicle, self.sup.take_actions())
        return result

    def _set_mode(self, mode: Mode) -> int:
        return self._call(self.sup.at(self._now()).set_mode, mode)

    def _start_mission(self, first_seq: int | None) -> int:
        return self._call(self.sup.at(self._now()).start_mission, first_seq)

    def _return_to_launch(self, reason: str) -> int:
        return self._call(self.sup.at(self._now()).return_to_launch, reason)

    def _guidance_command(self, msg: Any, c: int, p: tuple[float, ...]) -> int | None:
        """The MAV_RESULT of one command the vehicle handles; None for one it does not."""
        if c not in self.sup.commands:
            return None
        return self._call(self.sup.at(self._now()).run_command, CommandArgs(msg, c, p))

    def _quad_blind_step(self, dt_s: float) -> bool:
        return self._call(self.sup.at(self._now()).blind_step, dt_s)

    def _quad_nav_gap(self, nav: NavState, dt_s: float) -> bool:
        return self._call(self.sup.at(self._now()).nav_gap, nav, dt_s)

    def _quad_landing(self) -> bool:
        return self.sup.landing_in_progress()

    def _flying(self) -> bool:
        return self.sup.flying()

    def _system_status(self) -> int:
        return self.sup.system_status()

    def _fence_clearance_m(self) -> float:
        return self.sup.fence_clearance_m()

    def _actuator_failed(self) -> bool:
        return self.sup.actuator_failed()

    def _ack_for_us(self, msg: Any) -> bool:
        return self.sup.ack_for_us(msg)

    def _send_ap(self, msgs: list[Any]) -> None:
        self.vehicle.send_autopilot(msgs)

    # ------------------------------------------------------------ events in, actions out
    def _deliver(self, ctx: VehicleContext, event: Event) -> AwaitAutopilotAck | None:
        """Hand ``event`` to the vehicle's supervisor now and carry out its actions."""
        try:
            actions = ctx.supervisor.handle(event, self._now())
        except Exception:
            self._execute(ctx, ctx.supervisor.take_actions())  # what it did decide before the error
            raise
        return self._execute(ctx, actions)

    def _execute(self, ctx: VehicleContext, actions: list[Action]) -> AwaitAutopilotAck | None:
        """Carry out ``actions`` in order; the autopilot answer one of them waits for, if any."""
        wait: AwaitAutopilotAck | None = None
        for a in actions:
            if isinstance(a, SendGcs):
                ctx.send_gcs(a.msg)
            elif isinstance(a, SendAutopilot):
                # the one vehicle's go through _send_ap, which a test may replace to watch them
                (self._send_ap if ctx is self.vehicle else ctx.send_autopilot)(list(a.msgs))
            elif isinstance(a, StatusText):
                self._statustext(ctx, a.severity, a.text)
            elif isinstance(a, AnswerGcs):
                if a.result != mavlink2.MAV_RESULT_ACCEPTED:
                    ctx.stats.gcs_refused += 1
                ctx.send_gcs(mavlink2.MAVLink_command_ack_message(
                    a.command, a.result, 0, 0, a.target_system, a.target_component))
            elif isinstance(a, AwaitAutopilotAck):
                ctx.ack_events[a.command] = asyncio.Event()
                wait = a
            elif isinstance(a, Counted):
                setattr(ctx.stats, a.name, getattr(ctx.stats, a.name) + 1)
            elif isinstance(a, RecordGncRow):
                if ctx.csv is not None:
                    ctx.csv.write(a.row, self._now())
            elif isinstance(a, PersistMission):
                if self.store is not None:
                    self._persist_wanted.set()  # the store writer saves it off the control loop
            elif isinstance(a, LogLine):
                log.log(a.level, "%s", a.text)
        return wait

    async def _wait_autopilot(self, ctx: VehicleContext, wait: AwaitAutopilotAck | None) -> None:
        """Wait (at most ``timeout_s``) for the answer an action asked for, and deliver it; repeat."""
        while wait is not None:
            ev = ctx.ack_events[wait.command]
            try:
                await asyncio.wait_for(ev.wait(), wait.timeout_s)
                event: Event = AutopilotAnswered(wait.command)
            except asyncio.TimeoutError:
                event = AutopilotSilent(wait.command)
            finally:
                ctx.ack_events.pop(wait.command, None)
            wait = self._deliver(ctx, event)

    def _statustext(self, ctx: VehicleContext, severity: int, text: str) -> None:
        log.info("%s", text)
        ctx.send_gcs(mavlink2.MAVLink_statustext_message(severity, text.encode()[:50]))

    # ------------------------------------------------------------ lifecycle
    def request_stop(self) -> None:
        self._stop.set()

    async def run(self) -> int:
        cfg = self.cfg
        ctx = self.vehicle
        ap_tlog = gcs_tlog = None
        if cfg.log_dir:
            d = Path(cfg.log_dir)
            d.mkdir(parents=True, exist_ok=True)
            stamp = time.strftime("%Y%m%d-%H%M%S")
            ap_tlog = TlogWriter(d / f"{stamp}-autopilot.tlog")
            gcs_tlog = TlogWriter(d / f"{stamp}-gcs.tlog")
            self._tlogs = [ap_tlog, gcs_tlog]
            ctx.csv = GncCsvLog(d / f"{stamp}-gnc.csv")
            self.stats_path = d / f"{stamp}-stats.json"
        stored = self._load_mission()
        ctx.ap_ep = await open_endpoint(cfg.autopilot.url, source_system=cfg.system_id,
                                        source_component=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER,
                                        tlog=ap_tlog, name="autopilot",
                                        signing=self._signing_policy(cfg.autopilot, "autopilot", _AP_LINK_ID))
        ctx.gcs_ep = await open_endpoint(cfg.gcs.url, source_system=cfg.system_id,
                                         source_component=cfg.component_id, tlog=gcs_tlog, name="gcs",
                                         signing=self._signing_policy(cfg.gcs, "gcs", _GCS_LINK_ID))
        log.info("uvpilot daemon: autopilot %s, ground stations %s, %s at %.0f Hz",
                 cfg.autopilot.url, cfg.gcs.url, "lockstep" if cfg.lockstep else "real time", cfg.rate_hz)
        if stored is not None:
            self._deliver(ctx, stored)
        for c in self.vehicles:
            self._spawn(self._autopilot_rx(c), "autopilot-rx")
            self._spawn(self._gcs_rx(c), "gcs-rx")
            self._spawn(self._telemetry(c), "gcs-telemetry")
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

    def _report_signing(self, ctx: VehicleContext, now: float) -> None:
        """A STATUSTEXT when a link rejected packets since the last one, rate-limited per link."""
        for ep, tag in ((ctx.ap_ep, "ap"), (ctx.gcs_ep, "gcs")):
            if ep is None or ep.signing is None:
                continue
            c = ep.signing.counters
            told, t_told = self._signing_reported.get(tag, (0, -math.inf))
            if c.rejected != told and now - t_told >= _SIGNING_REPORT_PERIOD_S:
                self._signing_reported[tag] = (c.rejected, now)
                self._statustext(ctx, mavlink2.MAV_SEVERITY_WARNING,
                                 f"{tag} rejected {c.rejected_unsigned} unsigned {c.rejected_bad_signature} "
                                 f"badsig {c.rejected_replay} replay")

    # ------------------------------------------------------------ the mission store (disk)
    def _load_mission(self) -> MissionLoaded | None:
        """What the store holds, for the supervisor to seed; the vehicle stays in HOLD until an explicit start."""
        if self.store is None:
            return None
        try:
            stored = self.store.load()
        except ValueError as exc:
            log.error("%s", exc)
            return MissionLoaded(error=True)
        if stored is None:
            return None
        return MissionLoaded(tuple(stored.items), stored.current_seq, tuple(stored.fence or ()))

    async def _store_writer(self) -> None:
        """Writes the latest mission state off the event loop; later requests supersede earlier ones."""
        missions = self.missions
        while True:
            await self._persist_wanted.wait()
            self._persist_wanted.clear()
            snapshot = (missions.items, missions.current_seq, missions.fence_items)  # on the loop thread
            error = await asyncio.to_thread(self._save, *snapshot)
            if error:
                self._statustext(self.vehicle, mavlink2.MAV_SEVERITY_ERROR, "uvpilot: could not store the mission")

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

    # ------------------------------------------------------------ tasks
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
        for ctx in self.vehicles:
            self._deliver(ctx, ShuttingDown())
        await asyncio.sleep(0.05)  # let the last datagrams leave
        for t in self._tasks:
            t.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        if self._persist_wanted.is_set():
            self._save(self.missions.items, self.missions.current_seq, self.missions.fence_items)  # last change
        for ctx in self.vehicles:
            self._close(ctx)
        self.write_stats()

    def _close(self, ctx: VehicleContext) -> None:
        for ep in (ctx.ap_ep, ctx.gcs_ep):
            if ep is not None:
                log.info("%s link: %s", ep.name, ep.stats)
                if ep.signing is not None:
                    log.info("%s link signing: %s", ep.name, ep.signing.counters.summary())
                ep.close()
        st = ctx.stats
        log.info("gnc: %d steps, %d deadline misses, %d ground-station commands (%d dropped), %d autopilot losses",
                 st.gnc_steps, st.deadline_misses, st.gcs_commands, st.gcs_rejected, st.autopilot_losses)
        if ctx.csv is not None:
            ctx.csv.close()
        for tl in self._tlogs:
            tl.close()

    def run_summary(self) -> dict[str, Any]:
        """Counters, loop timing and mission state now, as :mod:`uvpilot.service.run_stats` lays them out."""
        st, sup = self.stats, self.sup
        links = {ep.name: link_counters(ep.stats, ep.mav.total_bytes_sent)
                 for ep in (self.ap_ep, self.gcs_ep) if ep is not None}
        state = sup.reported_mission_state()
        state_enum = mavlink2.enums["MISSION_STATE"].get(state)
        return build_run_summary(
            rate_hz=self.cfg.rate_hz, lockstep=self.cfg.lockstep, uptime_s=time.monotonic() - self._started_s,
            gnc_steps=st.gnc_steps, deadline_misses=st.deadline_misses, loop_periods_s=st.loop_periods_s,
            gcs_messages=st.gcs_messages, gcs_commands=st.gcs_commands, gcs_rejected=st.gcs_rejected,
            gcs_refused=st.gcs_refused, autopilot_losses=st.autopilot_losses, links=links,
            mission={"state": state, "state_name": state_enum.name if state_enum is not None else str(state),
                     "mode": sup.mode.name, "items": len(sup.missions.items),
                     "current_seq": sup.missions.current_seq})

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

    # ------------------------------------------------------------ the loops: bytes and time in
    async def _autopilot_rx(self, ctx: VehicleContext) -> None:
        assert ctx.ap_ep is not None
        while True:
            msg = await ctx.ap_ep.recv()
            if msg is None:
                continue
            if msg.get_type() == "COMMAND_ACK" and ctx.supervisor.ack_for_us(msg):
                ev = ctx.ack_events.get(msg.command)
                if ev is not None:
                    ev.set()
            self._deliver(ctx, FromAutopilot(msg))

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
                for ctx in self.vehicles:
                    ctx.stats.deadline_misses += 1
                if delay < -self._period_s:  # far behind: skip, do not burst
                    next_t = loop.time()
            now = loop.time()
            for ctx in self.vehicles:
                if last is not None and len(ctx.stats.loop_periods_s) < 1_000_000:
                    ctx.stats.loop_periods_s.append(now - last)
                self._deliver(ctx, ControlTick(self._period_s))
            last = now

    async def _monitor(self) -> None:
        while True:
            await asyncio.sleep(_MONITOR_PERIOD_S)
            for ctx in self.vehicles:
                self._deliver(ctx, MonitorTick())
                self._report_signing(ctx, self._now())

    async def _telemetry(self, ctx: VehicleContext) -> None:
        streams = ctx.supervisor.streams
        while True:
            self._deliver(ctx, TelemetryTick())
            await asyncio.sleep(min(0.2, max(0.005, streams.next_due_s(time.monotonic()) - time.monotonic())))

    async def _gcs_rx(self, ctx: VehicleContext) -> None:
        assert ctx.gcs_ep is not None
        while True:
            msg = await ctx.gcs_ep.recv()
            if msg is None:
                continue
            ctx.stats.gcs_messages += 1
            if ctx.supervisor.command_for_us(msg):
                ctx.stats.gcs_commands += 1
            try:
                # an arm waits here for the autopilot's answer: the next message is handled after it
                await self._wait_autopilot(ctx, self._deliver(ctx, FromGcs(msg)))
            except (ValueError, TypeError, OverflowError, KeyError, IndexError) as exc:
                # a well-formed packet with values we cannot use: drop it, never crash
                ctx.stats.gcs_rejected += 1
                log.warning("dropped %s from GCS: %s", msg.get_type(), exc)


def install_signal_handlers(daemon: Daemon) -> None:
    """SIGINT/SIGTERM stop the daemon cleanly (neutral demand, logs closed)."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, daemon.request_stop)
    loop.add_signal_handler(signal.SIGUSR1, daemon.write_stats)  # a snapshot of the run summary, keeps running
