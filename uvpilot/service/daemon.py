"""``uvpilot run``: the companion-computer daemon.

It hosts one :class:`VehicleContext` per vehicle, each built from its own service
configuration: one per daemon on a companion board (the default), several for a
ground-side coordinator or a test rig, all on one event loop. A vehicle owns two MAVLink
links. Towards the autopilot it is a companion computer (component
MAV_COMP_ID_ONBOARD_COMPUTER) that reads the navigation solution and sends actuator
demands. Towards ground stations it *is* the vehicle (component 1). Each vehicle sends its
own HEARTBEAT, with its own system id, on both its links; a ground station sees each as its
own system.

What a vehicle does (modes, arming, mission execution, the MAV_CMD table, failsafe
reactions, landing, what the telemetry says) is decided by its pure
:class:`~uvpilot.supervisor.supervisor.Supervisor`. The daemon only moves bytes and time:
it turns what arrives and what the clock says into supervisor events, and carries out the
actions that come back. It owns the sockets, the tasks and the clocks; each vehicle has its
own logs (tlog, CSV, run summary), signing reports and mission store. When vehicles share a
log directory, each file name carries the vehicle's system id.

A vehicle's GNC loop runs at its ``rate_hz`` on the wall clock, or, with ``lockstep``, once
per navigation frame its autopilot sends (the SITL then advances only when our demand for
that frame has arrived). Its monitor ticks every 0.1 s of the wall clock; in lockstep the
failsafe causes about the vehicle's state are judged on the frames' simulated time instead, by
its supervisor (:mod:`uvpilot.supervisor.monitor_clock`). Every task belongs to one vehicle, is
named after it, cancelled on shutdown, and its exceptions are logged. A task that fails makes
its own vehicle safe (neutral demand, autopilot disengaged, its other tasks stopped); the
other vehicles fly on, and the daemon stops when none is left.

A formation member also has peer links (``formation.peers`` to send on, ``formation.listen``
to hear on): what its supervisor sends to its peers goes out on every peer link, and every
message heard on any of them is handed to its supervisor. In lockstep a FOLLOW step that
waits for its neighbours' states of its frame (``AwaitNeighbours``) is completed by its
``neighbour-wait`` task: when the peer messages it needs have come (an event set by the
peer receivers), or after ``formation.frame_wait_s``.

Started by systemd (``Type=notify``, deploy/uvpilot.service), the daemon says READY=1 once every
vehicle's links are open, keeps a STATUS line, kicks the watchdog from its GNC loops' passes and
says STOPPING=1 on the way out (:mod:`uvpilot.service.sd_notify`); without ``$NOTIFY_SOCKET``
none of this happens.
"""

from __future__ import annotations

import asyncio
import logging
import math
import os
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import LinkConfig, ServiceConfig
from uvpilot.errors import ConfigError, SynthesisError
from uvpilot.loading.configs import check_hostable
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.signing import SigningKeyError, SigningPolicy, load_key
from uvpilot.mavlink.statustext import StatusTextIds, statustext_messages
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.models.vessel import VesselParams
from uvpilot.control.cached_only import DesignNotCached
from uvpilot.service.design_worker import (DesignFailed, DesignOutcomeFailed, DesignWorker, PendingDesign,
                                           cached_only)
from uvpilot.service.gnc_log import GncCsvLog
from uvpilot.service.log_rotation import RotatingTlogWriter, rotating_text_handler
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.param_service import VehicleParameters
from uvpilot.service.run_stats import build_run_summary, link_counters, write_run_summary
from uvpilot.service.sd_notify import DaemonNotifications
from uvpilot.supervisor.events import (Action, AnswerGcs, AutopilotAnswered, AutopilotSilent, AwaitAutopilotAck,
                                       AwaitNeighbours, ControlTick, Counted, Event, FromAutopilot, FromGcs, FromPeer,
                                       LogLine, MissionLoaded, MonitorTick, NeighboursWaited, PersistMission,
                                       Redesign, RecordGncRow, Resynthesize, SendAutopilot, SendGcs, SendPeers,
                                       ShuttingDown, StatusText, TelemetryTick)
from uvpilot.supervisor.param_ramp import RampedPipeline
from uvpilot.supervisor.supervisor import Supervisor
from uvpilot.vehicles.resynthesis import ResynthesisRequest

if TYPE_CHECKING:  # a quadrotor daemon's build imports it; a boat's never needs it
    from uvpilot.models.quadrotor import QuadrotorParams

__all__ = ["Daemon", "DaemonStats", "VehicleContext"]

_MONITOR_PERIOD_S = 0.1
#: a STATUSTEXT about rejected unsigned/forged/replayed packets at most this often per link
_SIGNING_REPORT_PERIOD_S = 5.0
#: the link ids we sign with: autopilot 0, ground stations 1
_AP_LINK_ID, _GCS_LINK_ID, _LISTEN_LINK_ID, _PEER_LINK_ID0 = 0, 1, 2, 3  # peer i signs as link 3 + i
#: one PARAM_VALUE of a streamed list this often (200 a second: a 45-parameter list in under 0.25 s)
_PARAM_STREAM_PERIOD_S = 0.005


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
    """One vehicle the daemon hosts: its configuration, links, supervisor, logs, mission store and tasks.

    Build one with :meth:`build`; the daemon opens its links and logs when it runs.
    """

    cfg: ServiceConfig
    supervisor: Supervisor
    store: MissionStore | None = None
    stats: DaemonStats = field(default_factory=DaemonStats)
    ap_ep: MavlinkEndpoint | None = None
    gcs_ep: MavlinkEndpoint | None = None
    peer_eps: list[MavlinkEndpoint] = field(default_factory=list)  # formation.peers: sent on and heard on
    listen_ep: MavlinkEndpoint | None = None  # formation.listen: heard on
    peer_heard: asyncio.Event = field(default_factory=asyncio.Event)  # set when a peer message was delivered
    neighbour_waits: "asyncio.Queue[AwaitNeighbours]" = field(default_factory=asyncio.Queue)
    csv: GncCsvLog | None = None
    tlogs: list[TlogWriter] = field(default_factory=list)
    stats_path: Path | None = None  # <log_dir>/<stamp>[-sys<id>]-stats.json, written at shutdown and on SIGUSR1
    ack_events: dict[int, asyncio.Event] = field(default_factory=dict)
    persist_wanted: asyncio.Event = field(default_factory=asyncio.Event)
    signing_reported: dict[str, tuple[int, float]] = field(default_factory=dict)  # link -> (rejected, time) told
    tasks: list[asyncio.Task[Any]] = field(default_factory=list)
    failed: bool = False  # one of its tasks raised: made safe, no longer served
    statustext_ids: StatusTextIds = field(default_factory=StatusTextIds)  # ids of its chunked STATUSTEXTs
    params: VehicleParameters | None = None  # its MAVLink parameters (uvpilot.service.param_service)
    param_stream_wanted: asyncio.Event = field(default_factory=asyncio.Event)
    pending: PendingDesign | None = None  # its design is being solved; it flies the fallback law meanwhile
    design_worker: DesignWorker | None = None
    redesign_task: asyncio.Task[None] | None = None  # a parameter's re-design being solved (the present one flies)
    resynthesis_task: asyncio.Task[None] | None = None  # a settled fault estimate's re-design being solved

    @classmethod
    def build(cls, config: ServiceConfig, params: VesselParams | QuadrotorParams) -> "VehicleContext":
        """The vehicle of ``config`` with ``params`` (its kind's vessel or airframe): pipeline, adapter, supervisor.

        When the law's design is not cached and the kind has a simple law that needs none, the
        pipeline flies that law and ``pending`` says so; the daemon then solves the design in a
        worker process (:mod:`uvpilot.service.design_worker`). Otherwise the design is solved here.
        """
        vparams, config = VehicleParameters.restore(config, config.kind.speed_band_mps(params, config))
        pending: PendingDesign | None = None
        try:
            with cached_only():
                gnc = config.kind.pipeline(params, config)
        except DesignNotCached as exc:
            waiting = config.kind.pipeline_awaiting_design(params, config)
            if waiting is None:
                gnc = config.kind.pipeline(params, config)  # the kind has no fallback: solve before flying
            else:
                gnc, fallback = waiting
                pending = PendingDesign(config, params, str(exc), fallback)
        pipeline = RampedPipeline(gnc, config.kind, config, vparams.table)
        supervisor = Supervisor(config, params, build_autopilot(config.adapter, config.rate_hz), pipeline)
        vparams.attach(supervisor, pipeline)
        ctx = cls(config, supervisor, MissionStore.for_config(config) if config.state_dir else None, params=vparams,
                  pending=pending)
        for level, text in vparams.report:
            ctx.log.log(level, "%s", text)
        return ctx

    @property
    def name(self) -> str:
        """``sys<id>``: unique in a daemon, since its vehicles' system ids are (loading.configs.check_hostable)."""
        return f"sys{self.cfg.system_id}"

    @property
    def log(self) -> logging.Logger:
        return logging.getLogger(f"uvpilot.daemon.{self.name}")

    def send_gcs(self, msg: Any) -> None:
        if self.gcs_ep is not None:
            self.gcs_ep.send(msg)

    def send_autopilot(self, msgs: tuple[Any, ...] | list[Any]) -> None:
        if self.ap_ep is not None:
            for m in msgs:
                self.ap_ep.send(m)

    def send_peers(self, msgs: tuple[Any, ...]) -> None:
        for ep in self.peer_eps:
            for m in msgs:
                ep.send(m)

    @property
    def heard_eps(self) -> list[MavlinkEndpoint]:
        """The links a formation member hears its peers on."""
        return self.peer_eps + ([self.listen_ep] if self.listen_ep is not None else [])


class Daemon:
    """The asyncio service hosting ``vehicles`` (configurations one daemon can host together, else ConfigError)."""

    def __init__(self, vehicles: Sequence[VehicleContext], notify: DaemonNotifications | None = None) -> None:
        if not vehicles:
            raise ValueError("a daemon hosts at least one vehicle")
        check_hostable([v.cfg for v in vehicles])
        self.vehicles = list(vehicles)
        self._stop = asyncio.Event()
        self._started_s = time.monotonic()
        # systemd's notification socket and watchdog (uvpilot.service.sd_notify); inert without $NOTIFY_SOCKET
        self.notify = notify if notify is not None else DaemonNotifications.from_environ(
            os.environ, os.getpid(), [v.name for v in self.vehicles])
        self._text_logs: dict[str, logging.Handler] = {}  # <log_dir>/<prefix>-daemon.log per vehicle, rotated

    def _now(self) -> float:
        return time.monotonic()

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
                ctx.send_autopilot(a.msgs)
            elif isinstance(a, SendPeers):
                ctx.send_peers(a.msgs)
            elif isinstance(a, AwaitNeighbours):
                ctx.neighbour_waits.put_nowait(a)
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
                if ctx.store is not None:
                    ctx.persist_wanted.set()  # the store writer saves it off the control loop
            elif isinstance(a, LogLine):
                ctx.log.log(a.level, "%s", a.text)
            elif isinstance(a, Redesign):
                self._start_redesign(ctx, a)
            elif isinstance(a, Resynthesize):
                self._start_resynthesis(ctx, a)
        return wait

    def _start_resynthesis(self, ctx: VehicleContext, a: Resynthesize) -> None:
        """Solve ``a``'s re-design in a worker; one still running for an earlier level is given up (the newest wins)."""
        if ctx.resynthesis_task is not None and not ctx.resynthesis_task.done():
            ctx.resynthesis_task.cancel()  # its worker is ended by the task's own clean-up
        self._spawn(ctx, self._resynthesize(ctx, a.request), "resynthesis")
        ctx.resynthesis_task = ctx.tasks[-1]

    def _start_redesign(self, ctx: VehicleContext, a: Redesign) -> None:
        """Solve for ``a`` in a worker; a re-design still running for an earlier value is given up (the newest wins)."""
        if ctx.redesign_task is not None and not ctx.redesign_task.done():
            ctx.redesign_task.cancel()  # its worker is ended by the task's own clean-up
        self._spawn(ctx, self._redesign(ctx, a), "redesign")
        ctx.redesign_task = ctx.tasks[-1]

    async def _wait_autopilot(self, ctx: VehicleContext, wait: AwaitAutopilotAck | None) -> None:
        """Wait (at most ``timeout_s``) for the answer an action asked for, and deliver it; repeat."""
        while wait is not None:
            ev = ctx.ack_events[wait.command]
            try:
                async with asyncio.timeout(wait.timeout_s):  # asyncio.wait_for can swallow a cancel (3.11)
                    await ev.wait()
                event: Event = AutopilotAnswered(wait.command)
            except TimeoutError:
                event = AutopilotSilent(wait.command)
            finally:
                ctx.ack_events.pop(wait.command, None)
            wait = self._deliver(ctx, event)

    def _statustext(self, ctx: VehicleContext, severity: int, text: str) -> None:
        ctx.log.info("%s", text)
        for msg in statustext_messages(severity, text, ctx.statustext_ids):
            ctx.send_gcs(msg)

    # ------------------------------------------------------------ lifecycle
    def request_stop(self) -> None:
        self._stop.set()

    async def run(self) -> int:
        """Open every vehicle's logs and links, serve them until stopped; 1 when a vehicle failed, else 0."""
        stamp = time.strftime("%Y%m%d-%H%M%S")
        try:
            for ctx in self.vehicles:
                self._open_logs(ctx, stamp)
            for ctx in self.vehicles:  # every link before any task: a port taken stops the daemon, not one vehicle
                await self._open_links(ctx)
        except BaseException:
            for ctx in self.vehicles:
                self._close(ctx)
            raise
        try:
            for ctx in self.vehicles:
                self._start(ctx)
            self.notify.ready(self._now(), self.service_status())
            await self._stop.wait()
        finally:
            self.notify.stopping(self._now())
            await self._shutdown()
            self.notify.close()
        return 1 if any(ctx.failed for ctx in self.vehicles) else 0

    def _open_logs(self, ctx: VehicleContext, stamp: str) -> None:
        if not ctx.cfg.log_dir:
            return
        d = Path(ctx.cfg.log_dir)
        d.mkdir(parents=True, exist_ok=True)
        shared = sum(1 for v in self.vehicles if v.cfg.log_dir and Path(v.cfg.log_dir).resolve() == d.resolve()) > 1
        prefix = f"{stamp}-{ctx.name}" if shared else stamp
        rot = ctx.cfg.log_rotation  # log.max_bytes, log.keep: every file below rotates by size
        ctx.tlogs = [RotatingTlogWriter(d / f"{prefix}-autopilot.tlog", rot),
                     RotatingTlogWriter(d / f"{prefix}-gcs.tlog", rot)]
        ctx.csv = GncCsvLog(d / f"{prefix}-gnc.csv", tuple(ctx.supervisor.gnc.fault_estimates()), rotation=rot)
        self._text_logs[ctx.name] = handler = rotating_text_handler(d / f"{prefix}-daemon.log", rot)
        ctx.log.addHandler(handler)
        ctx.stats_path = d / f"{prefix}-stats.json"

    async def _open_links(self, ctx: VehicleContext) -> None:
        cfg = ctx.cfg
        ap_tlog, gcs_tlog = ctx.tlogs if ctx.tlogs else (None, None)
        ctx.ap_ep = await open_endpoint(cfg.autopilot.url, source_system=cfg.system_id,
                                        source_component=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER,
                                        tlog=ap_tlog, name="autopilot", dialect=ctx.supervisor.ap.dialect,
                                        signing=self._signing_policy(ctx, cfg.autopilot, "autopilot", _AP_LINK_ID))
        ctx.gcs_ep = await open_endpoint(cfg.gcs.url, source_system=cfg.system_id,
                                         source_component=cfg.component_id, tlog=gcs_tlog, name="gcs",
                                         signing=self._signing_policy(ctx, cfg.gcs, "gcs", _GCS_LINK_ID))
        fcfg = cfg.formation
        if fcfg is not None:
            if fcfg.listen is not None:
                ctx.listen_ep = await open_endpoint(
                    fcfg.listen.url, source_system=cfg.system_id, source_component=cfg.component_id,
                    name="peers-in", signing=self._signing_policy(ctx, fcfg.listen, "formation", _LISTEN_LINK_ID))
            for i, link in enumerate(fcfg.peers):
                ctx.peer_eps.append(await open_endpoint(
                    link.url, source_system=cfg.system_id, source_component=cfg.component_id, name=f"peer{i}",
                    signing=self._signing_policy(ctx, link, "formation", _PEER_LINK_ID0 + i)))
            ctx.log.info("formation %s, member %s: peers %s, listening on %s", fcfg.fleet, fcfg.member,
                         ", ".join(p.url for p in fcfg.peers) or "none",
                         fcfg.listen.url if fcfg.listen is not None else "the peer links")
        ctx.log.info("uvpilot daemon: autopilot %s, ground stations %s, system %d, %s at %.0f Hz",
                     cfg.autopilot.url, cfg.gcs.url, cfg.system_id, "lockstep" if cfg.lockstep else "real time",
                     cfg.rate_hz)

    def _start(self, ctx: VehicleContext) -> None:
        """Seed the stored mission and start the vehicle's tasks."""
        stored = self._load_mission(ctx)
        if stored is not None:
            self._deliver(ctx, stored)
        self._spawn(ctx, self._autopilot_rx(ctx), "autopilot-rx")
        self._spawn(ctx, self._gcs_rx(ctx), "gcs-rx")
        self._spawn(ctx, self._telemetry(ctx), "gcs-telemetry")
        self._spawn(ctx, self._monitor(ctx), "link-monitor")
        if not ctx.cfg.lockstep:
            self._spawn(ctx, self._gnc_timer(ctx), "gnc-loop")
        if ctx.store is not None:
            self._spawn(ctx, self._store_writer(ctx), "mission-store")
        if ctx.params is not None:
            self._spawn(ctx, self._param_stream(ctx), "param-stream")
        for ep in ctx.heard_eps:
            self._spawn(ctx, self._peer_rx(ctx, ep), f"{ep.name}-rx")
        if ctx.cfg.formation is not None:
            self._spawn(ctx, self._neighbour_waiter(ctx), "neighbour-wait")
        if ctx.pending is not None:
            self._spawn(ctx, self._solve_design(ctx), "design-worker")

    async def _solve_design(self, ctx: VehicleContext) -> None:
        """Solve the pending design in a worker process, then hand the pipeline to the designed law."""
        pending = ctx.pending
        assert pending is not None
        self._statustext(ctx, mavlink2.MAV_SEVERITY_WARNING,
                         f"uvpilot: design not cached, flying {pending.fallback_law} until it is solved")
        ctx.log.warning("%s: solving it in a worker process; %s flies meanwhile", pending.reason, pending.fallback_law)
        t0 = self._now()
        outcome = await self._solve_and_adopt(ctx, pending)
        ctx.pending = None
        if isinstance(outcome, DesignOutcomeFailed):
            self._statustext(ctx, mavlink2.MAV_SEVERITY_ERROR, f"uvpilot: {outcome.short}, staying on "
                                                                f"{pending.fallback_law}")
            ctx.log.error("%s; %s flies on", outcome.detail, pending.fallback_law)
            return
        law, solve_s = outcome
        waited_s = self._now() - t0
        self._statustext(ctx, mavlink2.MAV_SEVERITY_INFO,
                         f"uvpilot: design ready after {waited_s:.1f} s, {law} takes over")
        ctx.log.info("design solved in %.1f s (%.1f s after start): %s takes over from %s at the next step",
                     solve_s, waited_s, law, pending.fallback_law)

    async def _redesign(self, ctx: VehicleContext, a: Redesign) -> None:
        """A parameter that enters the law's LMI design was set: solve the new design in a worker process while
        the present one flies on, then hand over; if it cannot be solved, the parameter goes back."""
        law = str(ctx.cfg.control.law)
        pending = PendingDesign(a.config, ctx.supervisor.vessel, f"{a.name} = {a.value:g}", law)
        self._statustext(ctx, mavlink2.MAV_SEVERITY_NOTICE,
                         f"uvpilot: {a.name} {a.value:g}: re-designing {law}; its present design flies until then")
        ctx.log.info("%s: re-designing %s in a worker process; the present design flies meanwhile", pending.reason, law)
        t0 = self._now()
        outcome = await self._solve_and_adopt(ctx, pending)
        if isinstance(outcome, DesignOutcomeFailed):
            self._statustext(ctx, mavlink2.MAV_SEVERITY_ERROR,
                             f"uvpilot: {a.name} {a.value:g}: {outcome.short}; {a.name} back to its value before")
            ctx.log.error("%s; the present design flies on and %s goes back", outcome.detail, a.name)
            if ctx.params is not None:
                self._execute(ctx, ctx.params.revert(a.previous, a.name))
            return
        _, solve_s = outcome
        self._statustext(ctx, mavlink2.MAV_SEVERITY_INFO,
                         f"uvpilot: {a.name} {a.value:g}: design ready after {self._now() - t0:.1f} s, "
                         f"{law} flies it")
        ctx.log.info("re-design for %s solved in %.1f s: %s flies it from the next step", pending.reason,
                     solve_s, law)

    async def _resynthesize(self, ctx: VehicleContext, req: ResynthesisRequest) -> None:
        """A fault estimate settled: solve the law's re-design for it in a worker process while its present gain
        flies, then hand the new design to the pipeline at the next step; if it cannot, the present gain flies on."""
        self._statustext(ctx, mavlink2.MAV_SEVERITY_NOTICE, req.started_text())
        ctx.log.info("%s at t = %.2f s: re-designing %s in a worker process; its present gain flies meanwhile",
                     req.reason, req.t_s, req.law)
        t0 = self._now()
        worker = DesignWorker(PendingDesign(ctx.supervisor.cfg, ctx.supervisor.vessel, req.reason, req.law,
                                            job=req.solve))
        try:
            worker.start()
            solve_s = await worker.wait()
        except DesignFailed as exc:
            self._statustext(ctx, mavlink2.MAV_SEVERITY_ERROR, req.failed_text("re-design failed"))
            ctx.log.error("re-design for %s failed (%s); the present %s gain flies on", req.reason, exc, req.law)
            return
        finally:
            worker.stop()
        try:
            with cached_only():  # from the cache the worker filled: no solve on the event loop
                design = req.solve()
            ctx.supervisor.gnc.adopt_resynthesis(req, design)
        except (DesignNotCached, SynthesisError, ValueError) as exc:
            self._statustext(ctx, mavlink2.MAV_SEVERITY_ERROR, req.failed_text("re-design not usable"))
            ctx.log.error("the re-design for %s could not be used (%s); the present %s gain flies on", req.reason,
                          exc, req.law)
            return
        waited_s = self._now() - t0
        self._statustext(ctx, mavlink2.MAV_SEVERITY_INFO, req.in_use_text(waited_s))
        ctx.log.info("re-design for %s solved in %.2f s in the worker; the new %s gain flies from the next step, "
                     "%.2f s after the estimate settled", req.reason, solve_s, req.law, waited_s)

    async def _solve_and_adopt(self, ctx: VehicleContext, pending: PendingDesign
                               ) -> tuple[str, float] | DesignOutcomeFailed:
        """``pending``'s design solved in a worker process and flown from the next step: (the law, solve s);
        or why not (the pipeline then flies on as it was)."""
        worker = ctx.design_worker = DesignWorker(pending)
        try:
            worker.start()
            solve_s = await worker.wait()
        except DesignFailed as exc:
            return DesignOutcomeFailed("design failed", f"design failed ({exc})")
        finally:
            worker.stop()
            ctx.design_worker = None
        try:
            # from the cache the worker filled: no solve on the event loop; with the numbers in force now (a
            # ground station may have set some while it solved; one the design is made from means a design
            # that is not cached, and its own re-design follows)
            with cached_only():
                law = ctx.cfg.kind.adopt_design(ctx.supervisor.gnc.pipeline, pending.params, ctx.supervisor.cfg)
        except (DesignNotCached, SynthesisError, ValueError) as exc:  # e.g. the cache directory not writable
            return DesignOutcomeFailed("design not usable", f"the solved design could not be loaded ({exc})")
        return law, solve_s

    def _signing_policy(self, ctx: VehicleContext, link: LinkConfig, name: str,
                        link_id: int) -> SigningPolicy | None:
        """The link's signing policy from its key file (checked again here: it may have changed)."""
        if link.signing_key_file is None:
            return None
        try:
            key = load_key(link.signing_key_file)
        except SigningKeyError as exc:
            raise ConfigError(str(exc), file=ctx.cfg.source, field=f"{name}.signing_key_file") from None
        ctx.log.info("%s link: MAVLink 2 signing on (key file %s, link id %d)", name, link.signing_key_file, link_id)
        return SigningPolicy(key, link_id)

    def _report_signing(self, ctx: VehicleContext, now: float) -> None:
        """A STATUSTEXT when a link rejected packets since the last one, rate-limited per link."""
        links = [(ctx.ap_ep, "ap"), (ctx.gcs_ep, "gcs"), *((ep, ep.name) for ep in ctx.heard_eps)]
        for ep, tag in links:
            if ep is None or ep.signing is None:
                continue
            c = ep.signing.counters
            told, t_told = ctx.signing_reported.get(tag, (0, -math.inf))
            if c.rejected != told and now - t_told >= _SIGNING_REPORT_PERIOD_S:
                ctx.signing_reported[tag] = (c.rejected, now)
                self._statustext(ctx, mavlink2.MAV_SEVERITY_WARNING,
                                 f"{tag} rejected {c.rejected_unsigned} unsigned {c.rejected_bad_signature} "
                                 f"badsig {c.rejected_replay} replay")

    # ------------------------------------------------------------ the mission store (disk)
    def _load_mission(self, ctx: VehicleContext) -> MissionLoaded | None:
        """What the store holds, for the supervisor to seed; the vehicle stays in HOLD until an explicit start."""
        if ctx.store is None:
            return None
        try:
            stored = ctx.store.load()
        except ValueError as exc:  # unreadable, or not this vehicle's: set aside by the store, never flown
            ctx.log.error("%s", exc)
            return MissionLoaded(error=True, report=getattr(exc, "summary", str(exc)))
        if stored is None:
            return None
        ctx.log.info("restored %s from %s", stored.describe(), ctx.store.path)
        return MissionLoaded(tuple(stored.items), stored.current_seq, tuple(stored.fence or ()),
                             report=stored.describe())

    async def _store_writer(self, ctx: VehicleContext) -> None:
        """Writes the latest mission state off the event loop; later requests supersede earlier ones."""
        missions = ctx.supervisor.missions
        while True:
            await ctx.persist_wanted.wait()
            ctx.persist_wanted.clear()
            snapshot = (missions.items, missions.current_seq, missions.fence_items)  # on the loop thread
            error = await asyncio.to_thread(self._save, ctx, *snapshot)
            if error:
                self._statustext(ctx, mavlink2.MAV_SEVERITY_ERROR, "uvpilot: could not store the mission")

    def _save(self, ctx: VehicleContext, items: tuple[Any, ...], current_seq: int, fence: tuple[Any, ...] = ()) -> str:
        """Runs on a worker thread: touches only the vehicle's store; returns an error text or ''."""
        if ctx.store is None:
            return ""
        try:
            ctx.store.save(items, current_seq, fence)
        except OSError as exc:  # a full or read-only disk must not stop the vehicle
            ctx.log.error("could not store the mission: %s", exc)
            return str(exc)
        return ""

    # ------------------------------------------------------------ tasks
    def _spawn(self, ctx: VehicleContext, coro: Any, name: str) -> None:
        task = asyncio.create_task(coro, name=f"{ctx.name}/{name}")
        task.add_done_callback(lambda t: self._task_done(ctx, t))
        ctx.tasks.append(task)

    def _task_done(self, ctx: VehicleContext, task: asyncio.Task[Any]) -> None:
        if task.cancelled():
            return
        exc = task.exception()
        if exc is not None:
            ctx.log.error("task %s failed: %r", task.get_name(), exc, exc_info=exc)
            self._fail(ctx)

    def _fail(self, ctx: VehicleContext) -> None:
        """A task of ``ctx`` failed: make that vehicle safe and stop serving it; the others go on."""
        if ctx.failed:
            return
        ctx.failed = True
        self.notify.failed(ctx.name)
        for t in ctx.tasks:
            t.cancel()
        self._make_safe(ctx)
        self._statustext(ctx, mavlink2.MAV_SEVERITY_EMERGENCY, "uvpilot: internal error, vehicle stopped")
        others = [v.name for v in self.vehicles if not v.failed]
        if others:
            ctx.log.error("%s stopped; still serving %s", ctx.name, ", ".join(others))
        else:
            self.request_stop()

    def _make_safe(self, ctx: VehicleContext) -> None:
        """Neutral demand, autopilot disengaged, told to the ground stations; logged if even that fails."""
        try:
            self._deliver(ctx, ShuttingDown())
        except Exception:
            ctx.log.exception("could not stop %s's thrust", ctx.name)

    async def _shutdown(self) -> None:
        for ctx in self.vehicles:
            if not ctx.failed:
                self._make_safe(ctx)
        await asyncio.sleep(0.05)  # let the last datagrams leave
        tasks = [t for ctx in self.vehicles for t in ctx.tasks]
        for t in tasks:
            t.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
        for ctx in self.vehicles:
            if ctx.persist_wanted.is_set():  # the last change
                m = ctx.supervisor.missions
                self._save(ctx, m.items, m.current_seq, m.fence_items)
            self._close(ctx)
        self.write_stats()

    def _close(self, ctx: VehicleContext) -> None:
        for ep in (ctx.ap_ep, ctx.gcs_ep, *ctx.heard_eps):
            if ep is not None and not ep.closed:
                ctx.log.info("%s link: %s", ep.name, ep.stats)
                if ep.signing is not None:
                    ctx.log.info("%s link signing: %s", ep.name, ep.signing.counters.summary())
                ep.close()
        st = ctx.stats
        ctx.log.info("gnc: %d steps, %d deadline misses, %d ground-station commands (%d dropped), "
                     "%d autopilot losses", st.gnc_steps, st.deadline_misses, st.gcs_commands, st.gcs_rejected,
                     st.autopilot_losses)
        if ctx.csv is not None:
            ctx.csv.close()
        for tl in ctx.tlogs:
            tl.close()
        handler = self._text_logs.pop(ctx.name, None)
        if handler is not None:
            ctx.log.removeHandler(handler)
            handler.close()

    def run_summary(self, ctx: VehicleContext) -> dict[str, Any]:
        """The vehicle's counters, loop timing and mission state now, laid out by :mod:`uvpilot.service.run_stats`."""
        st, sup = ctx.stats, ctx.supervisor
        links = {ep.name: link_counters(ep.stats, ep.mav.total_bytes_sent)
                 for ep in (ctx.ap_ep, ctx.gcs_ep) if ep is not None}
        state = sup.reported_mission_state()
        state_enum = mavlink2.enums["MISSION_STATE"].get(state)
        return build_run_summary(
            rate_hz=ctx.cfg.rate_hz, lockstep=ctx.cfg.lockstep, uptime_s=time.monotonic() - self._started_s,
            gnc_steps=st.gnc_steps, deadline_misses=st.deadline_misses, loop_periods_s=st.loop_periods_s,
            gcs_messages=st.gcs_messages, gcs_commands=st.gcs_commands, gcs_rejected=st.gcs_rejected,
            gcs_refused=st.gcs_refused, autopilot_losses=st.autopilot_losses, links=links,
            mission={"state": state, "state_name": state_enum.name if state_enum is not None else str(state),
                     "mode": sup.mode.name, "items": len(sup.missions.items),
                     "current_seq": sup.missions.current_seq})

    def service_status(self) -> str:
        """One line for ``systemctl status``: each vehicle's mode, autopilot link and mission."""
        parts = []
        for ctx in self.vehicles:
            sup = ctx.supervisor
            if ctx.failed:
                parts.append(f"{ctx.name}: stopped after an internal error")
                continue
            link = f"waiting for the autopilot on {ctx.cfg.autopilot.url}" if not sup.ap_seen else \
                "autopilot lost" if sup.ap_lost else "autopilot up"
            parts.append(f"{ctx.name}: {sup.mode.name}, {link}, mission {len(sup.missions.items)} items")
        return "; ".join(parts)

    def write_stats(self) -> None:
        """Write each vehicle's run summary to its ``stats_path`` (nothing for a vehicle without a log directory)."""
        for ctx in self.vehicles:
            if ctx.stats_path is None:
                continue
            try:
                write_run_summary(ctx.stats_path, self.run_summary(ctx))
            except OSError as exc:  # a full disk must not turn a clean shutdown into a crash
                ctx.log.error("could not write %s: %s", ctx.stats_path, exc)
                continue
            ctx.log.info("run summary: %s", ctx.stats_path)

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
            ctx.supervisor.handled(self._now())  # in lockstep the wait for the next frame starts now
            if ctx.cfg.lockstep:
                self.notify.loop_ran(ctx.name, self._now())  # in lockstep the GNC loop runs on these messages

    async def _peer_rx(self, ctx: VehicleContext, ep: MavlinkEndpoint) -> None:
        while True:
            msg = await ep.recv()
            if msg is None:
                continue
            self._deliver(ctx, FromPeer(msg))
            ctx.peer_heard.set()

    async def _neighbour_waiter(self, ctx: VehicleContext) -> None:
        """Complete each lockstep FOLLOW step's wait: its neighbours' states came, or its bound passed."""
        loop = asyncio.get_running_loop()
        while True:
            wait = await ctx.neighbour_waits.get()
            deadline = loop.time() + wait.timeout_s
            while True:
                ctx.peer_heard.clear()
                remaining = deadline - loop.time()
                if ctx.supervisor.neighbours_ready(wait.frame_ms) or remaining <= 0:
                    break
                try:
                    async with asyncio.timeout(remaining):  # asyncio.wait_for can swallow a cancel (3.11)
                        await ctx.peer_heard.wait()
                except TimeoutError:
                    break
            self._deliver(ctx, NeighboursWaited(wait.frame_ms))

    async def _gnc_timer(self, ctx: VehicleContext) -> None:
        loop = asyncio.get_running_loop()
        period_s = 1.0 / ctx.cfg.rate_hz
        next_t = loop.time()
        last = None
        while True:
            next_t += period_s
            delay = next_t - loop.time()
            if delay > 0:
                await asyncio.sleep(delay)
            else:
                ctx.stats.deadline_misses += 1
                if delay < -period_s:  # far behind: skip, do not burst
                    next_t = loop.time()
            now = loop.time()
            if last is not None and len(ctx.stats.loop_periods_s) < 1_000_000:
                ctx.stats.loop_periods_s.append(now - last)
            self._deliver(ctx, ControlTick(period_s))
            self.notify.loop_ran(ctx.name, self._now())
            last = now

    async def _monitor(self, ctx: VehicleContext) -> None:
        while True:
            await asyncio.sleep(_MONITOR_PERIOD_S)
            self._deliver(ctx, MonitorTick())
            self._report_signing(ctx, self._now())
            self.notify.tick(self._now(), [self.service_status()])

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
                if ctx.params is not None and ctx.params.server.for_us(msg):
                    self._execute(ctx, ctx.params.handle(msg))
                    if ctx.params.server.streaming:
                        ctx.param_stream_wanted.set()
                    continue
                # an arm waits here for the autopilot's answer: the next message is handled after it
                await self._wait_autopilot(ctx, self._deliver(ctx, FromGcs(msg)))
            except (ValueError, TypeError, OverflowError, KeyError, IndexError) as exc:
                # a well-formed packet with values we cannot use: drop it, never crash
                ctx.stats.gcs_rejected += 1
                ctx.log.warning("dropped %s from GCS: %s", msg.get_type(), exc)

    async def _param_stream(self, ctx: VehicleContext) -> None:
        """Send a PARAM_REQUEST_LIST's values one at a time, paced (a later request restarts the list)."""
        assert ctx.params is not None
        while True:
            await ctx.param_stream_wanted.wait()
            ctx.param_stream_wanted.clear()
            while (msg := ctx.params.server.next_streamed()) is not None:
                ctx.send_gcs(msg)
                await asyncio.sleep(_PARAM_STREAM_PERIOD_S)


def install_signal_handlers(daemon: Daemon) -> None:
    """SIGINT/SIGTERM stop the daemon cleanly (neutral demands, logs closed)."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, daemon.request_stop)
    loop.add_signal_handler(signal.SIGUSR1, daemon.write_stats)  # a snapshot of the run summaries, keeps running
