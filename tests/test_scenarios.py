"""Thesis 3.1.4 scenarios and the lake survey, flown in-process on our own numbers.

How "steady" is measured in scenario 1: with the thesis's gains (K_o = 100,
kappa = 2.1) the sideslip estimate converges with the slow root of (29)-(30),
kappa (U Delta / Omega)^2 / (K_o + U / Omega) = 2.1 * 1.5^2 / 100.25 = 0.047/s,
a time constant of about 21 s, while each leg of the thesis route lasts 35-47 s.
No leg of that route reaches a steady state, so the steady claim is checked on the
same route geometry, current and gains with every waypoint 4x farther from the
start (legs of 2-3 minutes, i.e. > 5 time constants), over the last 40 % of each
leg. On the thesis route itself we check what does hold there.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from uvpilot.guidance.params import LookaheadParams
from uvpilot.mission import Mission
from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import SimRun, run_mission

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]


def _steady_mask(run: SimRun, last_fraction: float = 0.4) -> np.ndarray:
    """The last ``last_fraction`` of every leg after the first (the approach from the start)."""
    ti = run.trace.column("target_index")
    mask = np.zeros(len(ti), dtype=bool)
    for k in np.unique(ti[np.isfinite(ti)]):
        if k == 0:
            continue
        idx = np.flatnonzero(ti == k)
        mask[idx[int(len(idx) * (1 - last_fraction)):]] = True
    return mask


def _scaled(m: Mission, factor: float) -> Mission:
    wps = tuple(dataclasses.replace(w, a=w.a * factor, b=w.b * factor) for w in m.waypoints)
    assert m.sim is not None
    return dataclasses.replace(m, waypoints=wps, sim=dataclasses.replace(m.sim, duration_s=m.sim.duration_s * factor))


@pytest.fixture(scope="module")
def scenario1() -> Mission:
    return load_mission(ROOT / "missions/thesis/alos-scenario1.yaml")


@pytest.fixture(scope="module")
def long_legs(scenario1: Mission) -> dict[str, SimRun]:
    m = _scaled(scenario1, 4.0)
    straight = dataclasses.replace(m.guidance, path="straight")
    return {law: run_mission(m, guidance=dataclasses.replace(straight, law=law)) for law in ("los", "alos")}


def test_scenario1_steady_cross_track_of_alos_is_at_most_a_fifth_of_los(long_legs):
    rms = {}
    for law, run in long_legs.items():
        assert run.summary.completed
        x = run.trace.column("xtrack_m")[_steady_mask(run)]
        rms[law] = float(np.sqrt(np.mean(x * x)))
    # LOS keeps the offset Delta tan(beta) on each leg (about 0.5 m here); ALOS removes it
    assert rms["los"] > 0.3
    assert rms["alos"] <= rms["los"] / 5.0


def test_scenario1_sideslip_estimate_settles_near_the_true_crab_angle(long_legs):
    run = long_legs["alos"]
    mask = _steady_mask(run)
    beta_hat = run.trace.column("beta_hat_rad")[mask]
    crab = run.trace.column("crab_rad")[mask]
    # the legs' crab angles are 0 to -11 deg under the 0.3 m/s current; the estimate is tan(beta) on (21)
    assert np.max(np.abs(crab)) > math.radians(8)
    assert np.median(np.abs(beta_hat - np.tan(crab))) < math.radians(1.0)


def test_scenario1_on_the_thesis_route_alos_beats_los_and_completes(scenario1):
    runs = {law: run_mission(scenario1, law=law) for law in ("los", "alos")}
    for r in runs.values():
        assert r.summary.completed and r.summary.waypoints_reached == 4
    assert runs["alos"].summary.xtrack_rms_m < runs["los"].summary.xtrack_rms_m
    assert runs["alos"].summary.xtrack_max_m < runs["los"].summary.xtrack_max_m
    assert runs["alos"].summary.rudder_saturated_s == 0.0


def test_scenario2_time_varying_lookahead_beats_constant_4m():
    m = load_mission(ROOT / "missions/thesis/alos-scenario2.yaml")
    assert m.guidance.lookahead.time_varying
    tv = run_mission(m)
    const = run_mission(m, guidance=dataclasses.replace(m.guidance, lookahead=LookaheadParams(delta_m=4.0)))
    assert tv.summary.completed and const.summary.completed
    assert tv.summary.xtrack_rms_m < const.summary.xtrack_rms_m
    assert tv.summary.xtrack_max_m < const.summary.xtrack_max_m
    # (35) really varied between its bounds during the run
    la = tv.trace.column("lookahead_m")
    la = la[np.isfinite(la)]
    assert la.min() < 3.0 and la.max() > 5.9


def test_lake_survey_completes_in_process_despite_the_rudder_fault():
    m = load_mission(ROOT / "missions/lake-survey.yaml")
    run = run_mission(m)
    assert run.summary.completed and run.summary.waypoints_reached == 10
    idx = [i for i, _ in run.reached_at_s]
    assert idx == list(range(10))
