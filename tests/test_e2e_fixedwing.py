"""A fixed-wing mission over MAVLink: ``uvpilot sitl --vehicle fixedwing --lockstep`` + ``uvpilot run
--config config/fixedwing-sitl.yaml`` + a ground station on loopback, bit for bit the in-process run."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items, waypoint_seqs
from uvpilot.mavlink.transport import open_endpoint
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission
from uvpilot.sitl.inprocess import run_mission

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]
ROOT = Path(__file__).resolve().parents[1]

MISSION = """\
vehicle: fixedwing
airframe: thesis-5.3
speed_mps: 139
altitude_m: 300
guidance:
  law: los
  lookahead: 3000
  switching: {kind: circle, acceptance_radius_m: 600}
control: {law: fw-lqr}
waypoints:
  - [0, 8000]
  - [-8000, 8000]
  - [-8000, 0]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 90}
  duration_s: 300
"""


def _popen(cwd: Path, log: str, *args: str) -> subprocess.Popen:  # type: ignore[type-arg]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=(cwd / log).open("w"),
                            stderr=subprocess.STDOUT, cwd=cwd, env=env)


def _columns(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="") as fh:
        rows = list(csv.reader(fh))
    head, body = rows[0], rows[1:]
    return {h: np.array([float(r[j]) if r[j] != "" else np.nan for r in body]) for j, h in enumerate(head)}


async def test_fixedwing_mission_through_sitl_and_daemon(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_STATE_HOME", str(tmp_path / "state"))
    mpath = tmp_path / "fw.yaml"
    mpath.write_text(MISSION)
    mission = load_mission(mpath)
    ap_port, gcs_port = free_udp_ports(2)
    daemon = _popen(tmp_path, "daemon.log", "run", "--config", str(ROOT / "config/fixedwing-sitl.yaml"),
                    "--autopilot", f"udpin:127.0.0.1:{ap_port}", "--gcs", f"udpin:127.0.0.1:{gcs_port}",
                    "--log-dir", str(tmp_path / "daemon"))
    sitl = _popen(tmp_path, "sitl.log", "sitl", "--vehicle", "fixedwing", "--airframe", "thesis-5.3",
                  "--mission-sim", str(mpath), "--connect", f"udpout:127.0.0.1:{ap_port}", "--lockstep",
                  "--log", str(tmp_path / "sitl"))
    procs = [sitl, daemon]
    try:
        ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=255,
                                 source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        try:
            hb = await announce_and_wait(ep, 1, timeout_s=60.0)
            assert hb is not None, "no HEARTBEAT from the daemon"
            assert hb.type == mavlink2.MAV_TYPE_FIXED_WING
            assert hb.custom_mode == 12  # ArduPlane's LOITER: uvpilot's HOLD before a mission
            items = mission_to_items(mission)
            wps = [it for it in items[1:] if it.command == mavlink2.MAV_CMD_NAV_WAYPOINT]  # item 0: the home
            assert len(wps) == 3 and all(it.z == -300.0 for it in wps)  # LOCAL_NED: 300 m up
            assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
            assert await start_mission(ep, 1)  # arm, then MAV_CMD_MISSION_START
            progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=240.0)
        finally:
            ep.close()
        logs = "\n".join(p.read_text()[-3000:] for p in sorted(tmp_path.glob("*.log")))
        assert progress.completed, logs
        assert progress.reached == list(waypoint_seqs(mission)), logs
    finally:
        codes = [stop_process(p) for p in procs]
    assert codes == [0, 0]
    # lockstep: the MAVLink run is the in-process run (same floats on the wire, same steps)
    over = _columns(tmp_path / "sitl" / "sitl-truth.csv")
    local = run_mission(mission).trace
    t_local = local.column("t_s")
    common, i_over, i_local = np.intersect1d(over["t_s"], t_local, return_indices=True)
    assert len(common) > 5000
    moved = over["east_m"][i_over] > 1000.0
    assert moved.any()
    for c in ("north_m", "east_m", "up_m", "phi_rad", "aileron_rad"):
        assert np.array_equal(over[c][i_over], local.column(c)[i_local]), c
