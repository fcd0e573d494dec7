"""The 4.3.3 scenarios as shipped missions, flown by the pipeline with control law adaptive-ftc.

The comparison here is with uvpilot's default heading cascade, which has no integral
action by default (integral_time_s = inf), so a constant yaw-moment fault leaves it with a
standing heading error; the thesis's own normal law (157) has integral action, and that
comparison is made by uvpilot/experiments/aftc_scenario.py (thesis-report --section 4.3).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import run_mission

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("n, window", [(1, (20.0, 100.0)), (2, (20.0, 180.0))])
def test_adaptive_ftc_holds_heading_and_track_under_the_yaw_moment_fault(n, window, tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # private gain cache
    m = load_mission(ROOT / f"missions/thesis/aftc-scenario{n}.yaml")
    assert m.control.law == "adaptive-ftc" and m.sim is not None and m.sim.disturbances
    out = {}
    for law in ("los-heading", "adaptive-ftc"):
        run = run_mission(dataclasses.replace(m, control=dataclasses.replace(m.control, law=law)))
        tr = run.trace
        t = tr.column("t_s")
        w = (t >= window[0]) & (t < window[1])
        err = np.angle(np.exp(1j * (tr.column("psi_rad") - tr.column("psi_d_rad"))))[w]
        out[law] = (run.summary, float(np.sqrt(np.nanmean(err**2))), float(np.nanmax(np.abs(tr.column("steering_cmd")))))
    for summary, _, steer in out.values():
        assert summary.completed and steer <= 1.0
    assert out["adaptive-ftc"][1] < out["los-heading"][1] / 5  # heading RMS in the fault window
    assert out["adaptive-ftc"][0].xtrack_rms_m < out["los-heading"][0].xtrack_rms_m
