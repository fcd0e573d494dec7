"""A guidance gain set over MAVLink mid-mission (lockstep), its ramp in the GNC log, and SIGKILL + restart.

The daemon and the SITL are processes (conftest's Stack), the ground station plain pymavlink,
the mission uploaded and started by ``uvpilot mission upload --start``.
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import ROOT, Stack, wait_vehicle_ready, write_global_mission
from test_params_mavlink import Gcs
from uvpilot.supervisor.param_ramp import PARAM_RAMP_S

pytestmark = [pytest.mark.slow, pytest.mark.timeout(180)]

REAL32 = mavlink2.MAV_PARAM_TYPE_REAL32
DT_S = 0.02  # loop.rate_hz 50
#: a 150 m leg north, then 100 m east, across a 0.3 m/s current flowing east
WAYPOINTS_NE = [(150.0, 0.0), (150.0, 100.0)]
#: proportional LOS (25) with a constant lookahead: under the cross current it settles off the path,
#: at eps_ss = Delta tan(beta) (beta = atan(0.3 / 1.5) = 0.197 rad: 0.8 m at Delta = 4 m)
GUIDANCE = "guidance: {law: los, lookahead: 4, switching: along_track}"


def _mission(tmp: Path) -> Path:
    path, _ = write_global_mission(tmp, WAYPOINTS_NE)
    text = path.read_text().replace("  seed: 3\n", "  seed: 3\n  current: {kind: constant, speed_mps: 0.3, direction_deg: 90}\n")
    path.write_text(text)
    return path


def _rows(stack) -> list[dict[str, float]]:  # type: ignore[no-untyped-def]
    path = next((stack.tmp / "daemon").glob("*-gnc.csv"))
    with path.open() as fh:
        return [{k: float(v) if v else float("nan") for k, v in r.items()} for r in csv.DictReader(fh)]


@pytest.fixture
def stack(tmp_path: Path):  # type: ignore[no-untyped-def]
    s = Stack(tmp_path, _mission(tmp_path), lockstep=True, state_dir=tmp_path / "state")
    text = s.config.read_text()
    head, _, rest = text.partition("guidance:")
    s.config.write_text(head + GUIDANCE + "\n" + rest.split("\n", 5)[-1])  # the config's guidance block replaced
    s.start()
    yield s
    s.stop()


def test_a_lookahead_set_mid_mission_ramps_in_and_survives_sigkill_and_restart(stack, tmp_path: Path) -> None:
    assert "law: los" in stack.config.read_text() and "alos" not in stack.config.read_text()
    state = tmp_path / "state"
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    subprocess.run([sys.executable, "-m", "uvpilot.cli", "mission", "upload", str(stack.mission), "--connect",
                    stack.gcs_url, "--start"], cwd=ROOT, check=True, timeout=60, capture_output=True)
    gcs = Gcs(stack.gcs_port)
    try:
        # mid-mission: on the first leg, settled off the path, 100 m before its end
        nav = gcs.recv(["NAV_CONTROLLER_OUTPUT"], 30.0, lambda m: m.wp_dist < 100)
        assert nav is not None, stack.logs()
        gcs.set("LA_DELTA_M", 8.0, REAL32)
        m = gcs.value_of("LA_DELTA_M")
        assert m is not None and m.param_value == 8.0, stack.logs()
        assert gcs.recv(["STATUSTEXT"], 90.0, lambda s: "mission complete" in s.text) is not None, stack.logs()
    finally:
        gcs.close()
    stored = json.loads((state / "params.json").read_text())
    assert stored["params"] == {"LA_DELTA_M": 8.0}

    stack.kill_daemon()  # SIGKILL: no clean shutdown
    rows = _rows(stack)
    la = np.array([r["lookahead_m"] for r in rows])
    psi = np.array([r["psi_d_rad"] for r in rows])
    eps = np.array([r["xtrack_m"] for r in rows])
    steps = int(round(PARAM_RAMP_S / DT_S))
    first = int(np.argmax(la > 4.0))  # the first step of the ramp
    assert first > 0 and la[first - 1] == 4.0 and np.all(la[first + steps - 1:][np.isfinite(la[first + steps - 1:])] == 8.0)
    assert np.diff(la[first - 1:first + steps]) == pytest.approx(np.full(steps, 0.04), abs=1e-9)
    # the boat was well off the path: set at once, (25) would have stepped by more than 0.05 rad
    jump = abs(np.arctan(eps[first - 1] / 4.0) - np.arctan(eps[first - 1] / 8.0))
    window = slice(first - 5, first + steps + 5)
    largest = float(np.max(np.abs(np.diff(psi[window]))))
    print(f"ramp from row {first}: eps {eps[first - 1]:.3f} m, an instant change would step {jump:.4f} rad; "
          f"largest heading step in the ramp {largest:.5f} rad")
    assert jump > 0.05
    # ramped: at most eps / (Delta^2 + eps^2) * 0.04 m = 0.002 rad a step, plus the boat's own motion
    assert largest < 0.005

    stack.start_daemon(log="daemon-after-kill.log")
    gcs = Gcs(stack.gcs_port)
    try:
        deadline = time.monotonic() + 20.0
        got = None
        while got is None and time.monotonic() < deadline:
            gcs.read("LA_DELTA_M")
            got = gcs.value_of("LA_DELTA_M", 1.0)
        assert got is not None and got.param_value == 8.0, stack.logs()
    finally:
        gcs.close()
    log = (tmp_path / "daemon-after-kill.log").read_text()
    assert f"restored 1 parameter from {state / 'params.json'}: LA_DELTA_M=8" in log, log
