"""``uvpilot run``: the companion-computer daemon.

It owns two MAVLink links. Towards the autopilot it is a companion computer
(component MAV_COMP_ID_ONBOARD_COMPUTER) that reads the navigation solution and
sends actuator demands. Towards ground stations it *is* the vehicle (component 1):
HEARTBEAT, position and attitude, the mission protocol, MISSION_CURRENT,
MISSION_ITEM_REACHED, NAV_CONTROLLER_OUTPUT, STATUSTEXT, and the arm / mission
start / hold commands.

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

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import ServiceConfig
from uvpilot.gnc import GncOutput, GncParams, GncPipeline
from uvpilot.guidance.route import Route
from uvpilot import __version__
from uvpilot.geo import geodetic_from_ned
from uvpilot.mavlink import telemetry
from uvpilot.mavlink.autopilot import AutopilotEvent, build_autopilot
from uvpilot.mavlink.mission_items import accept_item, items_to_route
from uvpilot.mavlink.mission_protocol import MissionServer
from uvpilot.mavlink.tlog import TlogWriter
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.models.signals import NavState
from uvpilot.models.vessel import VesselParams
from uvpilot.service.gnc_log import GncCsvLog
from uvpilot.sitl.trace import decision_columns
from uvpilot.service.mission_store import MissionStore
from uvpilot.service.streams import StreamSchedule
from uvpilot.service.modes import Mode

__all__ = ["Daemon", "DaemonStats"]

log = logging.getLogger("uvpilot.daemon")

_NAV_STALE_S = 0.5
_AP_ACK_WAIT_S = 0.4


@dataclass
class DaemonStats:
    gnc_steps: int = 0
    deadline_misses: int = 0
    loop_periods_s: list[float] = field(default_factory=list)
    gcs_commands: int = 0
    gcs_rejected: int = 0
    autopilot_losses: int = 0


class Daemon:
    def __init__(self, config: ServiceConfig, vessel: VesselParams) -> None:
        self.cfg = config
        self.vessel = vessel
        self.gnc = GncPipeline(GncParams(vessel=vessel, guidance=config.guidance, control=config.control))
        self.ap = build_autopilot(config.adapter, config.rate_hz)
        self.missions = MissionServer(system_id=config.system_id, component_id=config.component_id,
                                      accept_item=accept_item)
        self.mode = Mode.HOLD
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
        self._route: Route | None = None
        self._last_out: GncOutput | None = None
        self._period_s = 1.0 / config.rate_hz
        self._ack_events: dict[int, asyncio.Event] = {}
        self.store = MissionStore(config.state_dir) if config.state_dir else None
        self._persist_wanted = asyncio.Event()
        self.streams = StreamSchedule()
        self._requested: list[int] = []  # messages a REQUEST_MESSAGE asked for, sent after its ACK
        self._home_ne = (0.0, 0.0)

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
        restored = self._restore_mission()
        self.ap_ep = await open_endpoint(cfg.autopilot.url, source_system=cfg.system_id,
                                         source_component=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER,
                                         tlog=ap_tlog, name="autopilot")
        self.gcs_ep = await open_endpoint(cfg.gcs.url, source_system=cfg.system_id,
                                          source_component=cfg.component_id, tlog=gcs_tlog, name="gcs")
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

    def _restore_mission(self) -> str:
        """Seed the mission server from disk; the vehicle stays in HOLD until an explicit start."""
        if self.store is None:
            return ""
        try:
            stored = self.store.load()
        except ValueError as exc:
            log.error("%s", exc)
            return "uvpilot: stored mission unreadable, none loaded"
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
            snapshot = (self.missions.items, self.missions.current_seq)  # taken on the loop thread
            error = await asyncio.to_thread(self._save, *snapshot)
            if error:
                self._statustext(mavlink2.MAV_SEVERITY_ERROR, "uvpilot: could not store the mission")

    def _save(self, items: tuple[Any, ...], current_seq: int) -> str:
        """Runs on a worker thread: touches only the store; returns an error text or ''."""
        if self.store is None:
            return ""
        try:
            self.store.save(items, current_seq)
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
            self._save(self.missions.items, self.missions.current_seq)  # the last change reaches the disk
        for ep in (self.ap_ep, self.gcs_ep):
            if ep is not None:
                log.info("%s link: %s", ep.name, ep.stats)
                ep.close()
        st = self.stats
        log.info("gnc: %d steps, %d deadline misses, %d ground-station commands (%d dropped), %d autopilot losses",
                 st.gnc_steps, st.deadline_misses, st.gcs_commands, st.gcs_rejected, st.autopilot_losses)
        if self._csv is not None:
            self._csv.close()
        for tl in self._tlogs:
            tl.close()

    # ------------------------------------------------------------ autopilot
    async def _autopilot_rx(self) -> None:
        assert self.ap_ep is not None
        while True:
            msg = await self.ap_ep.recv()
            if msg is None:
                continue
            now = time.monotonic()
            if msg.get_type() == "COMMAND_ACK":
                ev = self._ack_events.get(msg.command)
                if ev is not None:
                    ev.set()
            nav = self.ap.handle(msg, now)
            if not self._ap_seen and self.ap.identity is not None:
                self._ap_seen = True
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
                self._send_neutral()  # reaches the autopilot if only its downlink died
                continue
            nav = self.ap.nav
            if nav is not None:
                self._gnc_step(nav, self._period_s)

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
        if self.mode == Mode.AUTO:
            self.mode = Mode.HOLD
            self.gnc.stop()
            self.mission_state = mavlink2.MISSION_STATE_PAUSED
            self._send_mission_current()
        self._statustext(mavlink2.MAV_SEVERITY_CRITICAL, f"uvpilot: {ev.text}, holding")

    def _flying(self) -> bool:
        return (self.mode == Mode.AUTO and self.ap.armed and not self.ap_lost and self.gnc.active
                and self.ap.in_control)

    def _gnc_step(self, nav: NavState, dt_s: float) -> None:
        assert self.ap_ep is not None
        if not self._flying():
            if not self.cfg.lockstep:
                self._send_neutral()
            return
        out = self.gnc.step(nav, dt_s)
        self.stats.gnc_steps += 1
        self._last_out = out
        g = out.guidance
        if g is not None and self._route is not None:
            for idx in g.reached:
                self._send_gcs(mavlink2.MAVLink_mission_item_reached_message(self._route.mission_seq[idx]))
            if g.finished:
                self.mode = Mode.HOLD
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
            "rudder_saturated": float(abs(out.command.steering) >= 1.0),
            **decision_columns(out.command, out.guidance, out.tau_r_nm),
        }

    async def _monitor(self) -> None:
        timeout = self.cfg.autopilot.heartbeat_timeout_s
        while True:
            await asyncio.sleep(0.1)
            now = time.monotonic()
            alive = self.ap.link_alive(now, timeout)
            if alive and self.ap_lost:
                self.ap_lost = False
                if self._ap_seen and self.stats.autopilot_losses:
                    self.gnc.resume_controllers()
                    self._statustext(mavlink2.MAV_SEVERITY_NOTICE, "uvpilot: autopilot link regained")
            elif not alive and not self.ap_lost:
                self.ap_lost = True
                self.stats.autopilot_losses += 1
                self.ap.forget_frames()
                self._statustext(mavlink2.MAV_SEVERITY_CRITICAL,
                                 f"uvpilot: autopilot link lost > {timeout:g} s, thrust stopped")
            self._send_ap(self.ap.periodic(now))
            for ev in self.ap.pop_events():
                self._on_autopilot_event(ev)
            self._poll_missions(now)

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
        self._send_gcs(mavlink2.MAVLink_mission_current_message(
            self.missions.current_seq, len(self.missions.items), self._reported_mission_state(), 0))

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
            if self._last_out is None or self._last_out.guidance is None or self.mode != Mode.AUTO:
                return False
            self._send_nav_controller(nav, self._last_out)
        else:
            return False
        return True

    def _autopilot_version(self) -> Any:
        """Only the capabilities uvpilot really has."""
        caps = mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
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
        if self.mode == Mode.AUTO:
            base |= mavlink2.MAV_MODE_FLAG_AUTO_ENABLED
        if self.ap.armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        if self.ap_lost:
            state = mavlink2.MAV_STATE_CRITICAL if self._ap_seen else mavlink2.MAV_STATE_BOOT
        else:
            state = mavlink2.MAV_STATE_ACTIVE if self.ap.armed else mavlink2.MAV_STATE_STANDBY
        self._send_gcs(mavlink2.MAVLink_heartbeat_message(
            mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC, base, int(self.mode), state, 3))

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
            try:
                await self._handle_gcs(msg)
            except (ValueError, TypeError, OverflowError, KeyError, IndexError) as exc:
                # a well-formed packet with values we cannot use: drop it, never crash
                self.stats.gcs_rejected += 1
                log.warning("dropped %s from GCS: %s", msg.get_type(), exc)

    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.cfg.system_id) and tc in (0, self.cfg.component_id)

    async def _handle_gcs(self, msg: Any) -> None:
        mtype = msg.get_type()
        now = time.monotonic()
        if mtype.startswith("MISSION_"):
            before = (self.missions.revision, self.missions.current_seq)
            for reply in self.missions.handle(msg, now, msg.get_srcSystem(), msg.get_srcComponent()):
                self._send_gcs(reply)
            if self.missions.revision != before[0]:
                self._on_mission_changed()
            if (self.missions.revision, self.missions.current_seq) != before:
                self._persist()
            return
        if mtype == "COMMAND_LONG" and self._for_us(msg):
            self.stats.gcs_commands += 1
            self._requested = []
            result = await self._command(msg)
            for wanted in self._requested:  # REQUEST_MESSAGE: answer what we can, refuse the rest
                if not (self.streams.supports(wanted) or wanted == mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION):
                    result = mavlink2.MAV_RESULT_UNSUPPORTED
            self._send_gcs(mavlink2.MAVLink_command_ack_message(
                msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))
            if result == mavlink2.MAV_RESULT_ACCEPTED:
                for wanted in self._requested:
                    if not self._send_stream(wanted):
                        log.info("requested message %d not available yet", wanted)
        elif mtype == "SET_MODE" and msg.target_system == self.cfg.system_id:
            self._set_mode(int(msg.custom_mode))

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
        p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        if c == mavlink2.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] not in (0.0, 1.0):
                return mavlink2.MAV_RESULT_DENIED
            return await self._arm(p[0] == 1.0)
        if c == mavlink2.MAV_CMD_MISSION_START:
            first = int(p[0]) if math.isfinite(p[0]) and p[0] > 0 else None
            return self._start_mission(first)
        if c == mavlink2.MAV_CMD_DO_SET_MODE:
            if not math.isfinite(p[1]):
                return mavlink2.MAV_RESULT_DENIED
            return self._set_mode(int(p[1]))
        if c == mavlink2.MAV_CMD_DO_PAUSE_CONTINUE:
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

    async def _arm(self, arm: bool) -> int:
        if self.ap_lost or self.ap.identity is None or self.ap_ep is None:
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
            return mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
        finally:
            self._ack_events.pop(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, None)
        result = self.ap.acks.get(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, mavlink2.MAV_RESULT_FAILED)
        if result == mavlink2.MAV_RESULT_ACCEPTED:
            self.ap.armed = arm  # the autopilot's next HEARTBEAT will confirm it
            if arm and self.ap.nav is not None:
                self._home_ne = (self.ap.nav.north_m, self.ap.nav.east_m)
                home = self._home_position()
                if home is not None:
                    self._send_gcs(home)
            self._statustext(mavlink2.MAV_SEVERITY_INFO, "uvpilot: armed" if arm else "uvpilot: disarmed")
        return result

    def _set_mode(self, custom_mode: int) -> int:
        if custom_mode == Mode.HOLD:
            if self.mode == Mode.AUTO:
                self.mode = Mode.HOLD
                self.gnc.stop()
                self.mission_state = mavlink2.MISSION_STATE_PAUSED
            return mavlink2.MAV_RESULT_ACCEPTED
        if custom_mode == Mode.AUTO:
            return self._start_mission(None)
        return mavlink2.MAV_RESULT_UNSUPPORTED

    def _start_mission(self, first_seq: int | None) -> int:
        nav = self.ap.nav
        if not self.missions.items or not self.ap.armed or self.ap_lost or nav is None:
            return mavlink2.MAV_RESULT_DENIED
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

    def _route_from(self, first_seq: int | None) -> Route | None:
        items = self.missions.items
        needs_origin = any(it.frame != mavlink2.MAV_FRAME_LOCAL_NED for it in items
                           if it.command == mavlink2.MAV_CMD_NAV_WAYPOINT)
        if needs_origin and self.ap.origin_lat_deg is None:
            if self.ap_ep is not None:
                self.ap_ep.send(self.ap.request_origin())
            return None
        lat = self.ap.origin_lat_deg if self.ap.origin_lat_deg is not None else 0.0
        lon = self.ap.origin_lon_deg if self.ap.origin_lon_deg is not None else 0.0
        route = items_to_route(list(items), lat, lon, self.cfg.default_speed_mps)
        start = first_seq if first_seq is not None else self.missions.current_seq
        keep = [i for i, s in enumerate(route.mission_seq) if s >= start]
        if not keep:
            raise ValueError(f"no waypoint at or after item {start}")
        if len(keep) == len(route):
            return route
        return Route(route.waypoints_ne[keep], tuple(route.speeds_mps[i] for i in keep),
                     tuple(route.acceptance_radii_m[i] for i in keep), tuple(route.mission_seq[i] for i in keep))


def install_signal_handlers(daemon: Daemon) -> None:
    """SIGINT/SIGTERM stop the daemon cleanly (neutral demand, logs closed)."""
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        loop.add_signal_handler(sig, daemon.request_stop)
