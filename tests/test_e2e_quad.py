"""A quadrotor mission over MAVLink: ``uvpilot sitl --vehicle quadrotor --lockstep`` + ``uvpilot run
--config config/quad-sitl.yaml`` + a ground station on loopback (slow: it flies a whole mission)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items, waypoint_seqs
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.loading.missions import load_mission
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]
ROOT = Path(__file__).resolve().parents[1]

MISSION = """\
vehicle: quadrotor
airframe: thesis-4.1
speed_mps: 0.8
takeoff: {altitude_m: 1}
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3}
control: {law: quad-baseline}
waypoints:
  - [3, 0, 1]
  - {north_m: 3, east_m: 3, up_m: 1, loiter_s: 1}
land: true
sim:
  start: {north_m: 0, east_m: 0, up_m: 0}
  duration_s: 60
"""


@pytest.fixture()
def workdir(tmp_path, quad_synthesis_dir, monkeypatch):
    # the daemon caches its LMI design in $XDG_CACHE_HOME/uvpilot/synthesis (the children inherit
    # the variable): the suite's shared designs; everything else (state, logs) stays in this test's directory
    monkeypatch.setenv("XDG_CACHE_HOME", str(quad_synthesis_dir.parents[1]))
    return tmp_path


def _popen(cwd: Path, log: str, *args: str) -> subprocess.Popen:  # type: ignore[type-arg]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=(cwd / log).open("w"),
                            stderr=subprocess.STDOUT, cwd=cwd, env=env)


async def test_quadrotor_mission_through_sitl_and_daemon(workdir, quad_synthesis_dir):
    mpath = workdir / "quad.yaml"
    mpath.write_text(MISSION)
    mission = load_mission(mpath)
    ap_port, gcs_port = free_udp_ports(2)
    daemon = _popen(workdir, "daemon.log", "run", "--config", str(ROOT / "config/quad-sitl.yaml"),
                    "--autopilot", f"udpin:127.0.0.1:{ap_port}", "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                    "--log-dir", str(workdir / "daemon"))
    sitl = _popen(workdir, "sitl.log", "sitl", "--vehicle", "quadrotor", "--airframe", "thesis-4.1",
                  "--mission-sim", str(mpath), "--connect", f"udpout:127.0.0.1:{ap_port}", "--lockstep",
                  "--log", str(workdir / "sitl"))
    procs = [sitl, daemon]
    try:
        ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=255,
                                 source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        try:
            hb = await announce_and_wait(ep, 1, timeout_s=60.0)
            assert hb is not None, "no HEARTBEAT from the daemon"
            assert hb.type == mavlink2.MAV_TYPE_QUADROTOR
            items = mission_to_items(mission)
            # item 0 the home (the default gcs.mode_encoding, ardupilot), 1 the speed, 2 the take-off
            assert items[2].command == mavlink2.MAV_CMD_NAV_TAKEOFF and items[2].z == -1.0
            assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
            assert await start_mission(ep, 1)  # arm, then MAV_CMD_MISSION_START
            progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=150.0)
        finally:
            ep.close()
        logs = "\n".join(p.read_text()[-3000:] for p in sorted(workdir.glob("*.log")))
        assert progress.completed, logs
        # MISSION_ITEM_REACHED for the take-off, both waypoints and the landing, in order
        assert progress.reached == list(waypoint_seqs(mission)) == [2, 3, 4, 5], logs
        assert items[5].command == mavlink2.MAV_CMD_NAV_LAND
        assert any("mission complete" in t for t in progress.statustext)
    finally:
        codes = [stop_process(p) for p in procs]
    assert codes == [0, 0]
    # lockstep: the MAVLink run is the in-process run (same floats on the wire, same steps)
    over = Trace.read_csv(workdir / "sitl" / "sitl-truth.csv")
    local = run_mission(mission, cache_dir=quad_synthesis_dir).trace
    t_over, t_local = over.column("t_s"), local.column("t_s")
    common, i_over, i_local = np.intersect1d(t_over, t_local, return_indices=True)
    assert len(common) > 1000
    for c in ("north_m", "east_m", "up_m"):
        assert np.array_equal(over.column(c)[i_over], local.column(c)[i_local]), c
    assert over.column("up_m").max() == pytest.approx(1.0, abs=0.1)  # it flew at the mission's 1 m
    assert over.column("up_m")[-1] == 0.0  # and landed (the pad holds it at 0)
