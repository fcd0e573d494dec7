"""The README's by-hand start-up of the boat in real time, with the shipped `usv-realtime` config.

Real processes on loopback, as a user types them: the SITL in real time (its default speed-up 1),
`uvpilot run --config usv-realtime` (only its ports moved to free ones, with `--autopilot`/`--gcs`),
`uvpilot mission upload lake-survey --start`; a second ground station watches the boat move off.
Its state and logs go under XDG_STATE_HOME, here the test's directory.
"""

from __future__ import annotations

import asyncio
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.geo import ned_from_geodetic
from uvpilot.mavlink.transport import open_endpoint
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import announce_and_wait

pytestmark = [pytest.mark.asyncio]

ROOT = Path(__file__).resolve().parents[1]


async def test_the_shipped_real_time_boat_config_flies_the_survey_from_the_readme_commands(tmp_path):
    ap_port, gcs_port = free_udp_ports(2)
    env = dict(os.environ, PYTHONUNBUFFERED="1", XDG_STATE_HOME=str(tmp_path / "state"),
               XDG_CACHE_HOME=str(tmp_path / "cache"))
    procs: list[subprocess.Popen] = []  # type: ignore[type-arg]

    def start(log: str, *args: str) -> None:
        procs.append(subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], cwd=ROOT, env=env,
                                      stdout=(tmp_path / log).open("w"), stderr=subprocess.STDOUT))

    def logs() -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}" for p in sorted(tmp_path.glob("*.log")))

    gcs = None
    try:
        start("daemon.log", "run", "--config", "usv-realtime", "--autopilot", f"udpin:127.0.0.1:{ap_port}",
              "--gcs", f"udpin:127.0.0.1:{gcs_port}")
        start("sitl.log", "sitl", "--vehicle", "usv", "--mission-sim", "lake-survey",
              "--connect", f"udpout:127.0.0.1:{ap_port}")
        gcs = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=254,
                                  source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        assert await announce_and_wait(gcs, 1, timeout_s=30.0) is not None, logs()
        upload = await asyncio.create_subprocess_exec(
            sys.executable, "-m", "uvpilot.cli", "mission", "upload", "lake-survey", "--connect",
            f"udpout:127.0.0.1:{gcs_port}", "--start", "--timeout", "20", cwd=ROOT, env=env,
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT)
        out, _ = await asyncio.wait_for(upload.communicate(), timeout=60)
        assert upload.returncode == 0 and "mission started" in out.decode(), out.decode() + logs()
        # the boat moves off in real time: 2 m from where the mission started (at 1.5 m/s, a few seconds)
        first = None
        moved_m = 0.0
        deadline = time.monotonic() + 30.0
        while moved_m < 2.0 and time.monotonic() < deadline:
            msg = await gcs.recv(0.5)
            if msg is None or msg.get_type() != "GLOBAL_POSITION_INT" or msg.get_srcSystem() != 1:
                continue
            lat, lon = msg.lat * 1e-7, msg.lon * 1e-7
            if first is None:
                first = (lat, lon)
            n, e = ned_from_geodetic(lat, lon, *first)
            moved_m = math.hypot(float(n), float(e))
        assert moved_m >= 2.0, logs()
    finally:
        if gcs is not None:
            gcs.close()
        codes = [stop_process(p) for p in reversed(procs)]
    assert codes == [0, 0], logs()
    # the config's relative state and log directories are taken under XDG_STATE_HOME, never the working directory
    assert (tmp_path / "state/uvpilot/usv-realtime/state").is_dir() and (tmp_path / "state/uvpilot/usv-realtime/logs").is_dir()
