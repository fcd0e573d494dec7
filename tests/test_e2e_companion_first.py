"""The companion speaks first: ``uvpilot run`` on a ``udpout:`` link to a SITL that listens.

A listening autopilot learns where the companion is only from a packet the companion
sends. Before the companion sent its own HEARTBEAT on the autopilot link, this daemon
waited silently for the SITL, and the SITL for it: the vehicle stayed in MAV_STATE_BOOT.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.transport import open_endpoint
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process
from uvpilot.service.ground_station import announce_and_wait

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]

ROOT = Path(__file__).resolve().parents[1]
#: the upper bound for the SITL to be heard (a HEARTBEAT a second each way; a loaded machine)
HEARD_WITHIN_S = 20.0


def _popen(tmp: Path, args: list[str], log: str) -> subprocess.Popen:  # type: ignore[type-arg]
    fh = (tmp / log).open("w")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    return subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=fh, stderr=subprocess.STDOUT,
                            cwd=ROOT, env=env)


async def test_a_daemon_on_udpout_wakes_a_listening_sitl(tmp_path: Path) -> None:
    ap_port, gcs_port = free_udp_ports(2)
    config = tmp_path / "service.yaml"
    config.write_text(f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpout:127.0.0.1:{ap_port}"}}
gcs: {{url: "udpin:127.0.0.1:{gcs_port}"}}
speed_mps: 1.5
""")
    sitl = _popen(tmp_path, ["sitl", "--vehicle", "usv", "--mission-sim", str(ROOT / "missions/lake-survey.yaml"),
                             "--connect", f"udpin:127.0.0.1:{ap_port}", "--speedup", "1"], "sitl.log")
    daemon = _popen(tmp_path, ["run", "--config", str(config)], "daemon.log")
    gcs = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=255, source_component=190, name="gcs")
    try:
        status = None
        deadline = time.monotonic() + HEARD_WITHIN_S
        # BOOT until the SITL is heard (and CRITICAL for the <= 0.1 s until the monitor's next tick)
        while status != mavlink2.MAV_STATE_STANDBY and time.monotonic() < deadline:
            hb = await announce_and_wait(gcs, 1, max(0.1, deadline - time.monotonic()))
            status = hb.system_status if hb is not None else status
        assert status == mavlink2.MAV_STATE_STANDBY  # the SITL was heard: booted, disarmed
    finally:
        gcs.close()
        codes = stop_process(daemon), stop_process(sitl)
    assert codes == (0, 0), "\n".join(p.read_text()[-2000:] for p in tmp_path.glob("*.log"))
