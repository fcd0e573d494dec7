"""A quadrotor's failsafes end to end: ``uvpilot sitl --vehicle quadrotor`` + ``uvpilot run``
+ a pymavlink ground station on loopback. Slow: each flies for a while.

The dead-downlink test runs in real time, because wall-clock timeouts are what it tests (the
0.5 s navigation and 1.5 s autopilot timeouts, the blind descent's length). The battery test
runs in lockstep: its cause is the SITL's battery, drained over simulated armed time, and its
reaction (return, land at home) is flown by the same supervisor and pipeline in either clock;
in lockstep the battery monitor ticks on simulated time, so its timing is asserted to the frame,
read from the daemon's tlogs.

The autopilot link passes through :class:`Relay`, which can drop the SITL -> daemon direction
(heartbeats and navigation) while the daemon's demands still reach the SITL: that is a dead
downlink, the one loss after which the daemon can still do anything. A SITL killed or
suspended hears nothing, and then nothing the daemon sends matters: the SITL's motors go to
pwm_min 1 s after the last demand and it falls (uvpilot/sitl/mavlink_peer.py); a real
flight controller's own failsafe is what saves a vehicle from a dead uplink.
"""

from __future__ import annotations

import asyncio
import io
import math
import os
import select
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from test_e2e_failsafe import Gcs, _upload_fence, frame_of_text, tlog_messages
from uvpilot.mavlink.fence_items import circle_item
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.loading.missions import load_mission
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import announce_and_wait, start_mission
from uvpilot.vehicles.modes import Mode, encode_custom_mode
from uvpilot.vehicles.registry import vehicle_kind
from uvpilot.sitl.trace import Trace

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]

COPTER = vehicle_kind("quadrotor").modes
HOLD = encode_custom_mode(Mode.HOLD, "ardupilot", COPTER)  # Copter's LOITER, 5
GUIDED = encode_custom_mode(Mode.GUIDED, "ardupilot", COPTER)
RTL = encode_custom_mode(Mode.RTL, "ardupilot", COPTER)

CONFIG = """\
vehicle: quadrotor
airframe: thesis-4.1
autopilot: {{url: "udpin:127.0.0.1:{ap}", heartbeat_timeout_s: 1.5}}
gcs: {{url: "udpin:127.0.0.1:{gcs}", heartbeat_timeout_s: 5}}
loop: {{rate_hz: 100, lockstep: {lockstep}}}
speed_mps: 1.0
guidance: {{lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3}}
control: {{law: quad-baseline}}
log: {{dir: "{log}"}}
{failsafe}
"""

MISSION = """\
vehicle: quadrotor
airframe: thesis-4.1
speed_mps: 1.0
takeoff: {{altitude_m: {up}}}
guidance: {{lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3}}
control: {{law: quad-baseline}}
waypoints:
  - {{north_m: {north}, east_m: {east}, up_m: {up}, loiter_s: 300}}
sim:
  start: {{north_m: 0, east_m: 0, up_m: 0}}
  duration_s: 600
"""


class Relay:
    """UDP between the SITL (udpout to ``port``) and the daemon (udpin ``daemon_port``); ``drop_down``
    discards what the SITL sends while the daemon's packets still reach it. It reads the SITL's
    LOCAL_POSITION_NED (dropped or not) to map the wall clock onto the simulated one."""

    def __init__(self, daemon_port: int) -> None:
        self.sitl_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sitl_side.bind(("127.0.0.1", 0))
        self.daemon_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.daemon_side.bind(("127.0.0.1", 0))
        self.port = self.sitl_side.getsockname()[1]
        self.daemon_addr = ("127.0.0.1", daemon_port)
        self.drop_down = False
        self._sitl_addr: tuple[str, int] | None = None
        self._parser = mavlink2.MAVLink(None)
        self.clock: list[tuple[float, float]] = []  # (wall s, simulated s) of each SITL frame
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="test-relay", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            ready, _, _ = select.select([self.sitl_side, self.daemon_side], [], [], 0.05)
            for s in ready:
                data, addr = s.recvfrom(65536)
                if s is self.sitl_side:
                    self._sitl_addr = addr
                    self._note_frames(data)
                    if not self.drop_down:
                        self.daemon_side.sendto(data, self.daemon_addr)
                elif self._sitl_addr is not None:
                    self.sitl_side.sendto(data, self._sitl_addr)

    def _note_frames(self, data: bytes) -> None:
        try:
            msgs = self._parser.parse_buffer(data) or []
        except mavlink2.MAVError:
            return
        now = time.monotonic()
        self.clock += [(now, m.time_boot_ms / 1000.0) for m in msgs if m.get_type() == "LOCAL_POSITION_NED"]

    def sim_time_s(self, wall_s: float) -> float:
        """The simulated time at ``wall_s`` (monotonic), from the nearest frame (the SITL runs at x1)."""
        walls = np.array([w for w, _ in self.clock])
        i = int(np.argmin(np.abs(walls - wall_s)))
        return self.clock[i][1] + (wall_s - self.clock[i][0])

    def close(self) -> None:
        self._stop = True
        self._thread.join(2.0)
        self.sitl_side.close()
        self.daemon_side.close()


class QuadStack:
    """SITL + daemon in real time (or in lockstep), the autopilot link through a :class:`Relay`, in ``tmp``."""

    def __init__(self, tmp: Path, cache_home: Path, failsafe_yaml: str, north: float, east: float, up: float,
                 battery_endurance_s: float = 7200.0, lockstep: bool = False) -> None:
        self.tmp = tmp
        self.cache_home = cache_home  # the daemon's XDG_CACHE_HOME: its LMI cache, shared between runs
        ap_port, self.gcs_port = free_udp_ports(2)
        self.relay = Relay(ap_port)
        self.mission = tmp / "quad.yaml"
        self.mission.write_text(MISSION.format(north=north, east=east, up=up))
        self.config = tmp / "service.yaml"
        self.config.write_text(CONFIG.format(ap=ap_port, gcs=self.gcs_port, log=tmp / "daemon",
                                             failsafe=failsafe_yaml, lockstep="true" if lockstep else "false"))
        clock = ["--lockstep"] if lockstep else ["--speedup", "1"]
        self.daemon = self._popen("daemon.log", "run", "--config", str(self.config))
        self.sitl = self._popen("sitl.log", "sitl", "--vehicle", "quadrotor", "--airframe", "thesis-4.1",
                                "--mission-sim", str(self.mission), "--connect",
                                f"udpout:127.0.0.1:{self.relay.port}", *clock, "--log",
                                str(tmp / "sitl"), "--battery-endurance-s", str(battery_endurance_s))

    def _popen(self, log: str, *args: str) -> subprocess.Popen:  # type: ignore[type-arg]
        env = dict(os.environ, PYTHONUNBUFFERED="1", XDG_CACHE_HOME=str(self.cache_home))
        return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=(self.tmp / log).open("w"),
                                stderr=subprocess.STDOUT, cwd=self.tmp, env=env)

    def stop(self) -> list[int | None]:
        codes = [stop_process(self.sitl), stop_process(self.daemon)]
        self.relay.close()
        return codes

    def logs(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(self.tmp.glob("*.log")))

    def truth(self) -> Trace:
        return Trace.read_csv(self.tmp / "sitl" / "sitl-truth.csv")


@pytest.fixture()
def cache(quad_synthesis_dir) -> Path:
    """The XDG_CACHE_HOME whose uvpilot/synthesis holds the suite's shared quadrotor designs."""
    return quad_synthesis_dir.parents[1]


async def _fly(stack: QuadStack) -> Gcs:
    ep = await open_endpoint(f"udpout:127.0.0.1:{stack.gcs_port}", source_system=255,
                             source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    assert await announce_and_wait(ep, 1, timeout_s=60.0) is not None, stack.logs()
    return Gcs(ep)


async def _start(gcs: Gcs, stack: QuadStack) -> None:
    items = mission_to_items(load_mission(stack.mission))
    assert await upload_mission(gcs.ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
    for _ in range(40):  # until the SITL's frames and origin have reached the daemon
        if await start_mission(gcs.ep, 1, out=io.StringIO()):
            return
        await asyncio.sleep(0.5)
    raise AssertionError(stack.logs())


async def _texts(gcs: Gcs, timeout_s: float, until: str) -> dict[str, float]:
    """Every STATUSTEXT until one containing ``until`` (or the timeout): text -> when it first arrived."""
    seen: dict[str, float] = {}
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = await gcs.ep.recv(timeout_s=max(0.01, deadline - time.monotonic()))
        if m is not None and m.get_type() == "STATUSTEXT":
            text = m.text if isinstance(m.text, str) else m.text.decode()
            seen.setdefault(text, time.monotonic())
            if until in text:
                break
    return seen


async def test_fence_breach_hovers_then_lost_navigation_descends_blind_and_lands(tmp_path, cache):
    fs = "failsafe: {clear_after_s: 1, fence: {margin_m: 2, clear_m: 1}}"
    stack = QuadStack(tmp_path, cache, fs, north=15.0, east=0.0, up=3.0)
    gcs = None
    try:
        gcs = await _fly(stack)
        # a 6 m circle about home; the leg to 15 m north breaches at 6 - 2 = 4 m from home
        fence = [circle_item((0.0, 0.0), 6.0, inclusion=True, frame=mavlink2.MAV_FRAME_LOCAL_NED, seq=0)]
        assert await _upload_fence(gcs.ep, fence) == mavlink2.MAV_MISSION_ACCEPTED
        await _start(gcs, stack)
        breach, _ = await gcs.wait("STATUSTEXT", 40.0, "failsafe: geofence breach: hold")
        assert breach is not None, stack.logs()
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.custom_mode == HOLD, stack.logs()
        await asyncio.sleep(4.0)
        pos = await gcs.fresh("LOCAL_POSITION_NED", 1.0)
        assert pos is not None
        # hovering: braked from the 1 m/s leg (the carrot stops at the breach point, 4 m out, plus the
        # braking overshoot), at the mission's 3 m, and still after 4 s
        assert 3.5 < math.hypot(pos.x, pos.y) < 6.0, (pos.x, pos.y)
        assert -pos.z == pytest.approx(3.0, abs=0.2) and math.hypot(pos.vx, pos.vy, pos.vz) < 0.2, pos
        # the downlink dies for 3.5 s: no navigation, no heartbeats (autopilot lost after the 1.5 s timeout;
        # 1 s, the SITL's heartbeat period, is lost now and then to scheduling on a loaded machine)
        stack.relay.drop_down = True
        t_cut = time.monotonic()
        texts = await _texts(gcs, 3.5, "\0")  # read as they come: their arrival times place the blind window
        stack.relay.drop_down = False
        texts = {**await _texts(gcs, 25.0, "landed, motors idle"), **texts}
        await asyncio.sleep(0.5)  # the idle demands that follow the text reach the SITL before it stops
        sim_of = stack.relay.sim_time_s
    finally:
        if gcs is not None:
            gcs.close()
        codes = stack.stop()
    assert codes == [0, 0], stack.logs()
    for text in ("failsafe: navigation data stale: land", "failsafe: autopilot link lost: land",
                 "uvpilot: no navigation: blind descent", "uvpilot: navigation back: landing",
                 "uvpilot: landed, motors idle"):
        assert text in texts, (text, texts, stack.logs())
    assert "crashed" not in (tmp_path / "sitl.log").read_text()
    t_blind, t_back = texts["uvpilot: no navigation: blind descent"], texts["uvpilot: navigation back: landing"]
    # the blind descent starts at the 0.5 s navigation timeout (the autopilot timeout, 1.5 s after the last
    # heartbeat, which left 0-1 s before the cut, is never earlier); it ends when the autopilot-lost cause
    # clears, clear_after_s = 1 s after the first heartbeat heard after the 3.5 s cut (0-1 s later), the
    # monitor stepping every 0.1 s: 3.5 + [0, 1] + 1 + [0, 0.1] - 0.5 = 4.0 .. 5.1 s, and scheduling slack
    assert 0.45 <= t_blind - t_cut <= 0.8, t_blind - t_cut
    window_s = t_back - t_blind
    assert 3.9 <= window_s <= 5.4, window_s
    tr = stack.truth()
    up, vu, t = tr.column("up_m"), tr.column("vu_mps"), tr.column("t_s")
    t0, t1 = sim_of(t_blind), sim_of(t_back)
    blind = (t >= t0) & (t <= t1)
    # sink rate: BlindDescent accelerates at 0.5 m/s^2 to 0.4 m/s (0.8 s, +0.07 s motor lag 1/omega_m);
    # from 1.5 s in the model says 0.4 m/s (the lag delays the thrust change but keeps its integral); the
    # profile is timed by the daemon's 100 Hz wall-clock period, the world by the SITL's: 10 % of timing
    # error over the 0.8 s start is 0.04 m/s, hence 0.05
    steady = (t >= t0 + 1.5) & (t <= t1)
    assert np.all(np.abs(vu[steady] + 0.4) < 0.05), (vu[steady].min(), vu[steady].max())
    # height lost: 0.4 m/s for the window less the 0.4 s a 0.5 m/s^2 start costs (0.16 m over 0.8 s instead
    # of 0.32), within 0.15 m (0.03 m of motor lag, and the statustexts' arrival times place the window
    # within a 0.1 s monitor step at each end: 0.4 m/s x 0.2 s = 0.08 m)
    lost_m = up[blind][0] - up[blind][-1]
    assert lost_m == pytest.approx(0.4 * (window_s - 0.4), abs=0.15), (lost_m, window_s)
    # levelled on the predicted attitude: the prediction replays the PWMs sent since the last frame through
    # the model, but the SITL applies them on its own clock (UDP latency, its 10 ms steps against the daemon's
    # timer), so it is off by a little, more on a busy machine: 0.011 rad measured idle, 0.033 with three test
    # workers on two cores. Four equal PWMs instead (no levelling) let the vehicle's pitch rate at the cut run
    # on: 0.12 rad and 5 m/s after 4.5 s, and a crash, in an earlier run.
    late = (t >= t0 + 3.0) & (t <= t1 - 0.2)
    tilt = np.hypot(tr.column("roll_rad")[late], tr.column("pitch_rad")[late])
    assert tilt.max() < 0.06, tilt.max()
    # nothing brakes the horizontal speed: what it had at the cut (< 0.2 m/s, checked above) plus g x tilt x
    # time. Typically 0.011 rad x 9.81 m/s^2 x 5 s = 0.5 m/s (0.65 m/s in all), 1.25 and 1.84 m/s seen on loaded
    # machines, where the prediction's timing is worse. The bound follows from the tilt bound just asserted over
    # the longest window, 0.2 + 9.81 x 0.06 x 5.4 = 3.4 m/s, and still parts a levelled descent from the
    # unlevelled one's 5 m/s after 4.5 s (an earlier bound took 0.03 rad for the tilt, under the 0.06 it allows)
    assert np.hypot(tr.column("vn_mps")[blind], tr.column("ve_mps")[blind]).max() < 0.2 + 9.81 * 0.06 * 5.4
    # still in the air when navigation came back: 3 m - 0.4 m/s x (5.4 - 0.4) s = 1.0 m at the latest
    assert up[blind].min() > 0.8
    # never faster down than the 0.5 m/s touchdown speed: the blind sink and the pipeline's 0.5 m/s land leg
    assert vu.min() > -0.55, vu.min()
    # landed where navigation came back: the land leg descends at that north/east and the landing counts only
    # within its 0.5 m acceptance radius (+ < 0.4 m/s x 0.1 s of placing t_back within a monitor step)
    n, e = tr.column("north_m"), tr.column("east_m")
    i_back = int(np.searchsorted(t, t1))
    assert up[-1] == 0.0 and math.hypot(n[-1] - n[i_back], e[-1] - e[i_back]) < 0.55, (n[-1], e[-1])
    assert tr.column("cmd_front")[-1] == 0.0  # motors idle on the ground


async def test_battery_low_returns_home_and_lands(tmp_path, cache):
    # the SITL drains 100 % over 3000 s of armed time here and reports whole percent: 99 % after 15 s
    # (round(100 (1 - t / 3000)) = 99 for t > 15 s); 0.99 < 0.995 is low, so the return starts ~15 s in,
    # after the 2 m climb (4 s at 0.5 m/s) and the 5 m leg (6.3 s at 0.8 m/s). In lockstep the world's
    # clock starts when the vehicle arms (an unarmed world stands at t = 0), so simulated time is armed time.
    fs = "failsafe: {battery_low_fraction: 0.995, battery_clear_fraction: 1.0}"
    stack = QuadStack(tmp_path, cache, fs, north=4.0, east=3.0, up=2.0, battery_endurance_s=3000.0, lockstep=True)
    gcs = None
    try:
        gcs = await _fly(stack)
        await _start(gcs, stack)
        low, _ = await gcs.wait("STATUSTEXT", 40.0, "failsafe: battery low: return")
        assert low is not None, stack.logs()
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.custom_mode == RTL
        texts = await _texts(gcs, 30.0, "landed, motors idle")
        hb = await gcs.fresh("HEARTBEAT", 2.0)  # also lets the idle demands reach the SITL before it stops
    finally:
        if gcs is not None:
            gcs.close()
        codes = stack.stop()
    assert codes == [0, 0], stack.logs()
    assert "uvpilot: landed, motors idle" in texts, (texts, stack.logs())
    # in lockstep the battery is judged on simulated time (uvpilot/supervisor/monitor_clock.py): on the first
    # frame of each 0.1 s, before its GNC step. The first 1 Hz SYS_STATUS after 15 s is the one at 16 s, sent
    # after that frame's navigation, so the first tick to read it is the frame at 16.1 s, exactly
    statuses = tlog_messages(tmp_path / "daemon", "autopilot", ["LOCAL_POSITION_NED", "SYS_STATUS"])
    first_low = next(i for i, m in enumerate(statuses) if m.get_type() == "SYS_STATUS" and m.battery_remaining < 100)
    sent_with = [m for m in statuses[:first_low] if m.get_type() == "LOCAL_POSITION_NED"][-1]
    assert (statuses[first_low].battery_remaining, sent_with.time_boot_ms) == (99, 16000)
    assert frame_of_text(tmp_path / "daemon", "failsafe: battery low: return").time_boot_ms == 16100
    assert hb is not None and hb.custom_mode == HOLD  # landed: HOLD with idle motors does not take off again
    assert "crashed" not in (tmp_path / "sitl.log").read_text()
    tr = stack.truth()
    n, e, up = tr.column("north_m"), tr.column("east_m"), tr.column("up_m")
    assert math.hypot(n.max(), e.max()) > 4.5  # it had reached the 5 m-away waypoint
    # landed at home: the land leg descends at home's north/east (resolved from the return point, reached
    # within the 0.5 m acceptance radius), and the landing counts within 0.5 m of it
    assert up[-1] == 0.0 and math.hypot(n[-1], e[-1]) < 0.5, (n[-1], e[-1])
    assert tr.column("cmd_front")[-1] == 0.0
    assert tr.column("vu_mps").min() > -0.55  # the land leg's 0.5 m/s, never a fall
