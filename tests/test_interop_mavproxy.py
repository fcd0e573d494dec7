"""MAVProxy (the real mavproxy.py from PyPI) loads a waypoint file, arms and flies it through the daemon.

The daemon runs with the default ``gcs.mode_encoding: ardupilot``: its HEARTBEAT says
MAV_AUTOPILOT_GENERIC and MAV_TYPE_SURFACE_BOAT, so pymavlink names its custom modes
with ArduPilot Rover's table (HOLD 4, AUTO 10), and MAVProxy's ``mode AUTO`` sends
DO_SET_MODE(param1 = 1, param2 = 10, param3 = 0); and it follows ArduPilot's mission
convention, item 0 the home (a WPL file's home row, which ``wp load`` sends), stored and
downloaded but never flown. With ``px4`` there is no home item. MAVProxy is driven on its
stdin, the way a person types at its prompt; it is always stopped by the test.
"""

from __future__ import annotations

import asyncio
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import INTEROP_HOME_DEG, wait_vehicle_ready, write_global_mission
from uvpilot.geo import geodetic_from_ned
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import mission_to_items, waypoint_seqs
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.mission_formats.wpl import dump_wpl
from uvpilot.service.demo import stop_process

MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
pytestmark = [pytest.mark.slow, pytest.mark.timeout(90),
              pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is not installed")]

#: a 30 m x 20 m box, 4 NAV_WAYPOINTs; about 70 s of simulated time at 1.5 m/s, so AUTO
#: spans several of the daemon's 1 Hz HEARTBEATs even in lockstep
WAYPOINTS_NE = [(30.0, 0.0), (60.0, 0.0), (60.0, 20.0), (30.0, 20.0)]


def _write_qgc_wpl(path: Path, home_deg: tuple[float, float], waypoints_deg: list[tuple[float, float]]) -> None:
    """QGC WPL 110: seq, current, frame, command, param1-4, lat, lon, alt, autocontinue (tab-separated).

    Row 0 is the home as Mission Planner writes it (current, MAV_FRAME_GLOBAL, altitude above
    sea level). Frame 6 is MAV_FRAME_GLOBAL_RELATIVE_ALT_INT; param2 is the 3 m acceptance
    radius; param4 (yaw) NaN leaves the heading to the guidance.
    """
    home = f"0\t1\t0\t16\t0\t0\t0\t0\t{home_deg[0]:.7f}\t{home_deg[1]:.7f}\t12.5\t1"
    rows = [f"{i}\t0\t{mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}\t{mavlink2.MAV_CMD_NAV_WAYPOINT}\t0\t3\t0\tnan"
            f"\t{lat:.7f}\t{lon:.7f}\t0\t1" for i, (lat, lon) in enumerate(waypoints_deg, start=1)]
    path.write_text("QGC WPL 110\n" + "\n".join([home, *rows]) + "\n")


class _MavProxy:
    """mavproxy.py on a pipe: type a line, wait for a line matching a pattern."""

    def __init__(self, master: str, cwd: Path) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(MAVPROXY), "--master", master, "--source-system", "255", "--no-state",
             "--state-basedir", str(cwd)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=cwd)
        self.lines: list[str] = []
        self._q: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())
            self._q.put(line.rstrip())

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> re.Match[str] | None:
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self._q.get(timeout=left)
            except queue.Empty:
                break
            m = re.search(pattern, line)
            if m is not None:
                return m
        return None

    def stop(self) -> int | None:
        if self.proc.stdin is not None and not self.proc.stdin.closed:
            self.proc.stdin.close()  # EOF at its prompt ends MAVProxy's input loop
        return stop_process(self.proc)

    def output(self) -> str:
        return "\n".join(self.lines[-60:])


def _wait(conn, mtype: str, timeout_s: float):  # type: ignore[no-untyped-def]
    return conn.recv_match(type=mtype, blocking=True, timeout=timeout_s)


def test_mavproxy_loads_a_waypoint_file_arms_and_flies_it_in_auto(make_stack, tmp_path: Path):
    mission, waypoints_deg = write_global_mission(tmp_path, WAYPOINTS_NE)
    stack = make_stack(mission, lockstep=True, path="straight")
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    wpl = tmp_path / "box.waypoints"
    # a home 55 m south of the start: flown first, it would be a 110 m detour and a fifth waypoint
    home_deg = tuple(float(v) for v in geodetic_from_ned(-55.0, 0.0, *INTEROP_HOME_DEG))
    _write_qgc_wpl(wpl, home_deg, waypoints_deg)
    mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
    try:
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        assert mp.expect(r"Mode HOLD", 10.0), mp.output()
        mp.send(f"wp load {wpl}")
        loaded = mp.expect(r"Sent all (\d+) waypoints", 10.0)
        assert loaded is not None and int(loaded.group(1)) == 5, mp.output()  # the home row is sent as item 0
        assert mp.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", 5.0), mp.output()
        mp.send("arm throttle")
        assert mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", 5.0), mp.output()
        assert mp.expect(r"(?:^|> )ARMED$", 5.0), mp.output()
        mp.send("mode AUTO")
        assert mp.expect(r"DO_SET_MODE: ACCEPTED", 5.0), mp.output()
        assert mp.expect(r"uvpilot: mission complete", 60.0), mp.output() + stack.logs()
        # the daemon's STATUSTEXT at the start (before or after the mode's ACK): the home is not flown
        started = [int(m.group(1)) for line in mp.lines if (m := re.search(r"mission started, (\d+) waypoints", line))]
        assert started == [4], mp.output()
        # the daemon's own account, on a second ground-station link
        watch = mavutil.mavlink_connection(f"udpout:127.0.0.1:{stack.gcs_port}", source_system=254,
                                           dialect="common")
        try:
            watch.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = _wait(watch, "HEARTBEAT", 5.0)
            mc = _wait(watch, "MISSION_CURRENT", 5.0)
        finally:
            watch.close()
    finally:
        rc = mp.stop()
    # the modes the prompt went through ("HOLD> ", ...; MAVProxy's own "MAV> " before a vehicle): MAVProxy
    # announces "Mode X" at most every 2 s, so a lockstep mission may start unannounced, but its prompt
    # follows every HEARTBEAT's mode
    prompts = [p for line in mp.lines for p in re.findall(r"(?<!\S)([A-Z]+)> ", line) if p != "MAV"]
    modes = [p for i, p in enumerate(prompts) if i == 0 or p != prompts[i - 1]]
    assert modes == ["HOLD", "AUTO", "HOLD"], mp.output()
    # MISSION_CURRENT changes that MAVProxy announced: items 1..4 while flying, none back to the home, 0
    reported = [int(m.group(1)) for line in mp.lines if (m := re.search(r"(?:^|> )waypoint (\d+)$", line))]
    assert reported == [1, 2, 3, 4], mp.output()
    assert hb is not None and hb.custom_mode == 4 and hb.autopilot == mavlink2.MAV_AUTOPILOT_GENERIC
    assert hb.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
    # the last item reached is 4 of 4: MISSION_CURRENT.total leaves the home item out, as the protocol asks
    assert mc is not None and (mc.seq, mc.total, mc.mission_state) == (4, 4, mavlink2.MISSION_STATE_COMPLETE)
    assert rc is not None  # MAVProxy is gone (it ends on EOF at its prompt, or is killed)
    assert stack.stop() == (0, 0), stack.logs()


# ---------------------------------------------------------------- round trips through MAVProxy's files

#: a box with a 4 m acceptance radius and a slower leg, on a 1e-6 deg grid: MAVProxy's ``wp save`` writes
#: positions with %f (6 decimals), so these survive it exactly
GRID_WAYPOINTS_NE = [(30.0, 0.0), (60.0, 0.0), (60.0, 20.0), (30.0, 20.0)]


def _grid_mission(tmp: Path) -> Path:
    lat0, lon0 = INTEROP_HOME_DEG
    rows = []
    for k, (n, e) in enumerate(GRID_WAYPOINTS_NE):
        lat, lon = (round(float(v), 6) for v in geodetic_from_ned(n, e, lat0, lon0))
        extra = ", acceptance_radius_m: 4" if k == 1 else ", speed_mps: 1.25" if k == 2 else ""
        rows.append(f"  - {{lat_deg: {lat:.6f}, lon_deg: {lon:.6f}{extra}}}")
    path = tmp / "grid.yaml"
    path.write_text(f"""vehicle: usv
vessel: thesis-3.1
frame: global
home: {{lat_deg: {lat0}, lon_deg: {lon0}, alt_m: 0}}
speed_mps: 1.5
path: straight
waypoints:
{chr(10).join(rows)}
sim:
  start: {{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}}
  duration_s: 300
  seed: 3
""")
    return path


def _wpl_items(path: Path) -> list[MissionItem]:
    """Each row of a WPL file as the MISSION_ITEM_INT a ground station sends for it (x, y rounded to degE7)."""
    out = []
    for line in path.read_text().splitlines()[1:]:
        if not line.strip() or line.startswith("#"):
            continue
        c = line.split()
        msg = mavlink2.MAVLink_mission_item_message(1, 1, int(c[0]), int(c[2]), int(c[3]), int(c[1]), int(c[11]),
                                                    *(float(v) for v in c[4:11]))
        out.append(MissionItem.from_msg(msg))
    return out


def _route(m):  # type: ignore[no-untyped-def]
    """What a WPL file holds of a mission: frame, speed, waypoints (position, radius, speed)."""
    return m.frame, m.speed_mps, tuple((w.a, w.b, w.acceptance_radius_m, w.speed_mps) for w in m.waypoints)


async def _upload(url: str, items: list[MissionItem]) -> int:
    ep = await open_endpoint(url, source_system=254, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        return await upload_mission(ep, items, 1, 1, timeout_s=10.0)
    finally:
        ep.close()


@pytest.mark.parametrize("encoding", ["ardupilot", "px4"])
def test_wp_save_after_a_uvpilot_upload_and_wp_load_then_wp_save_are_exact(make_stack, tmp_path: Path, encoding):
    home_item = encoding == "ardupilot"
    yaml_path = _grid_mission(tmp_path)
    mission = load_mission(yaml_path)
    stack = make_stack(yaml_path, lockstep=True, path="straight", mode_encoding=encoding)
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
    try:
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        # 1. uvpilot mission upload's items, downloaded by MAVProxy into a file
        items = mission_to_items(mission, home_item=home_item)
        assert asyncio.run(_upload(stack.gcs_url, items)) == mavlink2.MAV_MISSION_ACCEPTED
        downloaded = tmp_path / "downloaded.waypoints"
        mp.send(f"wp save {downloaded}")
        saved = mp.expect(r"Saved (\d+) waypoints to", 10.0)
        assert saved is not None and int(saved.group(1)) == len(items), mp.output()
        # 2. a file uvpilot wrote, loaded by MAVProxy and saved back from the vehicle
        ours = tmp_path / "ours.waypoints"
        ours.write_text(dump_wpl(mission, home_item=home_item))
        mp.send(f"wp load {ours}")
        loaded = mp.expect(r"Sent all (\d+) waypoints", 10.0)
        assert loaded is not None and int(loaded.group(1)) == len(_wpl_items(ours)), mp.output()
        assert mp.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", 5.0), mp.output()
        back = tmp_path / "back.waypoints"
        mp.send(f"wp save {back}")
        assert mp.expect(r"Saved (\d+) waypoints to", 10.0), mp.output()
    finally:
        mp.stop()
    # item by item: what was uploaded is what MAVProxy saved, and what it loaded it saved back
    assert _wpl_items(downloaded) == items
    assert _wpl_items(back) == _wpl_items(ours)
    # and uvpilot reads each file as the mission, counting what the vehicle flies (the home row is not a waypoint)
    for path in (downloaded, ours, back):
        m = load_mission(path, config=stack.config)
        assert _route(m) == _route(mission), path
        assert len(m.waypoints) == len(waypoint_seqs(mission)) == 4
        if home_item:
            assert m.home == mission.home
    assert stack.stop() == (0, 0), stack.logs()
