"""End to end over real loopback sockets: SITL process + daemon process + a ground-station client.

These fly whole missions, so they are marked slow (they still run in CI).
"""

from __future__ import annotations

import asyncio
import math
import dataclasses
import random
import re
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items, waypoint_seqs
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.loading.missions import load_mission
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]
ROOT = Path(__file__).resolve().parents[1]


async def _gcs(url: str):  # type: ignore[no-untyped-def]
    ep = await open_endpoint(url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, "no HEARTBEAT from the daemon"
    return ep


def _compare_with_in_process(mission_path: Path, sitl_csv: Path) -> float:
    """Largest position/heading difference between the MAVLink run's truth and the in-process run."""
    over = Trace.read_csv(sitl_csv)
    local = run_mission(load_mission(mission_path)).trace
    n = min(len(over), len(local))
    # the MAVLink world may run on a few frames after the mission ends (the boat holds, answered with
    # neutral demands, until the test stops the stack); every frame of the in-process run is in it
    assert n > 1000 and len(local) - len(over) <= 1, (len(over), len(local))
    assert np.array_equal(over.column("t_s")[:n], local.column("t_s")[:n])
    return max(float(np.max(np.abs(over.column(c)[:n] - local.column(c)[:n])))
               for c in ("north_m", "east_m", "psi_rad", "u_mps", "v_mps", "r_rad_s"))


async def test_lockstep_mission_over_mavlink_equals_the_in_process_run(make_stack, tmp_path):
    mpath = ROOT / "missions/thesis/alos-scenario1.yaml"
    mission = load_mission(mpath)
    stack = make_stack(mpath, lockstep=True, path="hermite")
    ep = await _gcs(stack.gcs_url)
    try:
        items = mission_to_items(mission)
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1)
        progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=90.0)
    finally:
        ep.close()
    assert progress.completed, stack.logs()
    assert progress.reached == list(waypoint_seqs(mission))  # MISSION_ITEM_REACHED for items 1..4, in order
    assert any(abs(x) > 0.05 for x in progress.xtrack_samples)  # NAV_CONTROLLER_OUTPUT carries xtrack_error
    assert any("mission complete" in t for t in progress.statustext)
    sitl_rc, daemon_rc = stack.stop()
    assert (sitl_rc, daemon_rc) == (0, 0), stack.logs()  # SIGTERM shuts both down cleanly
    # same mission, same seed: the lockstep MAVLink run is the in-process run, to the last bit
    assert _compare_with_in_process(mpath, tmp_path / "sitl/sitl-truth.csv") == 0.0
    # the daemon's ground-station .tlog is readable by the standard MAVLink tool
    tlog = next((tmp_path / "daemon").glob("*-gcs.tlog"))
    dump = subprocess.run([sys.executable, str(Path(sys.executable).parent / "mavlogdump.py"),
                           "--types", "HEARTBEAT,MISSION_ITEM_REACHED", str(tlog)],
                          capture_output=True, text=True, timeout=60)
    assert dump.returncode == 0 and "MISSION_ITEM_REACHED" in dump.stdout and "HEARTBEAT" in dump.stdout


async def test_cli_upload_of_a_global_frame_survey_completes_and_matches_in_process(make_stack, tmp_path):
    mpath = ROOT / "missions/lake-survey.yaml"
    stack = make_stack(mpath, lockstep=True, path="straight")
    ep = await _gcs(stack.gcs_url)  # a second ground station, watching
    try:
        upload = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "uvpilot.cli", "mission", "upload", str(mpath), "--connect", stack.gcs_url,
            "--start", stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT, cwd=ROOT)
        out, _ = await asyncio.wait_for(upload.communicate(), timeout=60)
        assert upload.returncode == 0, out.decode()
        # ArduPilot's home item 0 (the default gcs.mode_encoding), a speed, 10 waypoints
        assert "uploaded 12 items" in out.decode() and "mission started" in out.decode()
        progress = await watch_mission(ep, MissionProgress(12), wall_timeout_s=120.0)
    finally:
        ep.close()
    assert progress.completed, stack.logs()
    assert progress.reached == list(range(2, 12))  # home 0, speed 1, the 10 waypoints 2..11
    assert stack.stop() == (0, 0)
    assert _compare_with_in_process(mpath, tmp_path / "sitl/sitl-truth.csv") == 0.0


async def test_autopilot_link_loss_stops_thrust_says_so_and_resumes(make_stack, tmp_path):
    mpath = ROOT / "missions/lake-survey.yaml"
    # two of the SITL's 1 s heartbeat periods: one period is lost now and then to scheduling on a loaded machine
    stack = make_stack(mpath, lockstep=False, speedup=1.0, heartbeat_timeout_s=2.0)
    ep = await _gcs(stack.gcs_url)
    garbage = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        items = mission_to_items(load_mission(mpath))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1)
        rng = random.Random(5)
        for _ in range(200):  # hostile bytes at the ground-station port mid-mission
            garbage.sendto(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))),
                           ("127.0.0.1", stack.gcs_port))
        await asyncio.sleep(2.0)
        stack.suspend_sitl()
        t_suspend = time.time()
        lost = await _wait_statustext(ep, "autopilot link lost", 6.0)
        t_lost = time.time()
        assert lost, stack.logs()
        assert t_lost - t_suspend < 2.0 + 1.5  # timeout 2 s, monitor period 0.1 s, heartbeat period 1 s
        hb = await _wait_msg(ep, "HEARTBEAT", 2.0)
        assert hb is not None and hb.system_status == mavlink2.MAV_STATE_CRITICAL
        await asyncio.sleep(1.5)
        t_resume = time.time()
        stack.resume_sitl()
        assert await _wait_statustext(ep, "autopilot link regained", 4.0), stack.logs()
        mc = await _wait_msg(ep, "MISSION_CURRENT", 3.0)
        assert mc is not None and mc.mission_state == mavlink2.MISSION_STATE_ACTIVE
        await asyncio.sleep(1.0)
    finally:
        garbage.close()
        ep.close()
    assert stack.daemon is not None and stack.daemon.poll() is None, "the daemon died"
    assert stack.stop()[1] == 0
    # from the moment it declared the link lost until the SITL came back, no thrust was demanded
    throttles = _demands(next((tmp_path / "daemon").glob("*-autopilot.tlog")))
    during = [th for t, th in throttles if t_lost <= t <= t_resume]
    before = [th for t, th in throttles if t < t_suspend]
    assert during and all(th == 0.0 for th in during)
    assert max(before) > 0.1  # it was driving before


def _demands(tlog: Path) -> list[tuple[float, float]]:
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    out = []
    while (m := conn.recv_match(type="SET_ACTUATOR_CONTROL_TARGET")) is not None:
        out.append((m._timestamp, float(m.controls[3])))
    return out


async def _wait_msg(ep, mtype: str, timeout_s: float):  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = await ep.recv(timeout_s=max(0.01, deadline - time.monotonic()))
        if m is not None and m.get_type() == mtype:
            return m
    return None


async def _wait_statustext(ep, text: str, timeout_s: float) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = await _wait_msg(ep, "STATUSTEXT", deadline - time.monotonic())
        if m is not None and text in (m.text if isinstance(m.text, str) else m.text.decode()):
            return True
    return False


async def test_sigkill_mid_mission_restart_reports_the_same_mission_and_resumes_only_on_start(make_stack, tmp_path):
    from uvpilot.mavlink.gcs_client import download_mission
    from uvpilot.vehicles.modes import Mode

    mpath = ROOT / "missions/lake-survey.yaml"
    items = mission_to_items(load_mission(mpath))
    stack = make_stack(mpath, lockstep=True, path="straight", state_dir=tmp_path / "state")
    ep = await _gcs(stack.gcs_url)
    try:
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1)
        before = MissionProgress(len(items))
        deadline = time.monotonic() + 60
        while len(before.reached) < 3 and time.monotonic() < deadline:
            await watch_mission(ep, before, wall_timeout_s=0.5)
        assert len(before.reached) >= 3, stack.logs()
        stack.kill_daemon()
        # The store writer runs off the GNC loop, so a SIGKILL in the milliseconds between a
        # MISSION_ITEM_REACHED and the write of the next current item finds the one before:
        # the restart then resumes towards the waypoint just reached, never further back.
        allowed = (before.reached[-1] + 1, before.reached[-1])
        stack.start_daemon("daemon-2.log")
        assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None
        # the same mission, item by item, from the restarted daemon
        got = await download_mission(ep, 1, 1, timeout_s=10.0)
        assert [dataclasses.replace(it, current=0) for it in got] == [dataclasses.replace(it, current=0) for it in items]
        marked = [it.seq for it in got if it.current]  # the download marks the current item
        assert len(marked) == 1 and marked[0] in allowed, (marked, before.reached)
        current_at_kill = marked[0]
        mc = await _wait_msg(ep, "MISSION_CURRENT", 3.0)
        assert mc is not None and mc.seq == current_at_kill and mc.total == len(items) - 1  # home not counted
        assert mc.mission_state == mavlink2.MISSION_STATE_PAUSED
        hb = await _wait_msg(ep, "HEARTBEAT", 3.0)
        assert hb is not None and hb.custom_mode == Mode.HOLD
        assert await _wait_msg(ep, "MISSION_ITEM_REACHED", 1.5) is None  # not moving on its own
        # the explicit start, from a second ground station: start_mission reads its endpoint until the
        # COMMAND_ACK and drops what comes before it, and the daemon may report the waypoint it resumes on
        # (the one just reached at the kill) before it acknowledges; ep keeps every report for the watch
        commander = await _gcs(stack.gcs_url)
        try:
            assert await start_mission(commander, 1)
        finally:
            commander.close()
        after = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=120.0)
    finally:
        ep.close()
    assert after.completed, stack.logs()
    assert after.reached == list(range(current_at_kill, len(items)))
    # the restart said what it restored, and whose it was
    assert re.search(r"restored 12-item mission saved 20\d\d-\d\d-\d\dT\d\d:\d\d:\d\dZ for usv sysid 1 from "
                     r".*mission-usv-sys1.json", (tmp_path / "daemon-2.log").read_text()), stack.logs()


async def test_ground_station_requests_autopilot_version_home_and_message_intervals(make_stack):
    from uvpilot.mavlink.gcs_client import command_long

    stack = make_stack(ROOT / "missions/lake-survey.yaml", lockstep=False, speedup=1.0)
    ep = await _gcs(stack.gcs_url)
    try:
        req = mavlink2.MAV_CMD_REQUEST_MESSAGE
        assert await command_long(ep, 1, 1, req, (mavlink2.MAVLINK_MSG_ID_AUTOPILOT_VERSION,)) == \
            mavlink2.MAV_RESULT_ACCEPTED
        av = await _wait_msg(ep, "AUTOPILOT_VERSION", 2.0)
        assert av is not None
        assert av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_INT
        assert av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        assert av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE  # FENCE uploads are stored and flown
        assert not av.capabilities & mavlink2.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY  # not claimed: not built
        home = None
        for _ in range(25):  # asked again every 0.2 s until the daemon has learnt the origin from the SITL
            assert await command_long(ep, 1, 1, req, (mavlink2.MAVLINK_MSG_ID_HOME_POSITION,)) == \
                mavlink2.MAV_RESULT_ACCEPTED
            if (home := await _wait_msg(ep, "HOME_POSITION", 0.2)) is not None:
                break
        assert home is not None
        # home is the first position fix (as ArduPilot and PX4 take it), and in real time the boat drifts in the
        # mission's 0.25 m/s current from the SITL's start until then: within a metre of the mission's home
        # (the first fix comes within a couple of seconds)
        d_north = (home.latitude - 313000000) * 1e-7 * 111_320.0
        d_east = (home.longitude - 1214000000) * 1e-7 * 111_320.0 * math.cos(math.radians(31.3))
        assert math.hypot(d_north, d_east) < 1.0, (home.latitude, home.longitude)
        assert await command_long(ep, 1, 1, req, (9999,)) == mavlink2.MAV_RESULT_UNSUPPORTED

        async def attitudes(seconds: float) -> int:
            n, end = 0, time.monotonic() + seconds
            while time.monotonic() < end:
                m = await ep.recv(timeout_s=max(0.01, end - time.monotonic()))
                n += m is not None and m.get_type() == "ATTITUDE"
            return n

        default = await attitudes(2.0)  # 5 Hz by default: about 10
        interval = mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL
        assert await command_long(ep, 1, 1, interval, (mavlink2.MAVLINK_MSG_ID_ATTITUDE, 50_000)) == \
            mavlink2.MAV_RESULT_ACCEPTED
        fast = await attitudes(2.0)  # 20 Hz: about 40
        assert await command_long(ep, 1, 1, interval, (mavlink2.MAVLINK_MSG_ID_ATTITUDE, -1)) == \
            mavlink2.MAV_RESULT_ACCEPTED
        await attitudes(0.3)
        stopped = await attitudes(1.0)
    finally:
        ep.close()
    assert 6 <= default <= 14 and fast >= 2 * default and stopped == 0, (default, fast, stopped)
