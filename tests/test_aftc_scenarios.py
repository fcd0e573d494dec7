"""Thesis 4.3.3 on our numbers: the ALOS mission of 3.1 with a rudder (yaw-moment) fault."""

import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.nomoto import NomotoModel
from uvpilot.experiments.aftc_scenario import design_gains, fault_deviation, run_scenario, scenario_metrics
from uvpilot.loading.scenarios import load_scenario

#: the faults of 4.3.3.1, from their files
SCENARIOS = {"step": load_scenario("4.3-scenario1").params, "sine": load_scenario("4.3-scenario2").params}

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    v = load_vessel("thesis-3.1")
    g = design_gains(NomotoModel.from_vessel(v), v.max_yaw_moment_nm)
    # the step scenario's window ends at 100 + 20 s; the rest fly the whole mission (~157 s)
    return {(s, c): run_scenario(SCENARIOS.get(s), c, name=s, gains=g, duration_s=125.0 if s == "step" else None)
            for s in ("none", "step", "sine") for c in ("normal", "adaptive")}


def test_fault_signals():
    assert SCENARIOS["step"](19.99) == 0.0 and SCENARIOS["step"](20.0) == 0.2 and SCENARIOS["step"](100.0) == 0.0
    assert SCENARIOS["sine"](22.5) == pytest.approx(0.1 + 0.2 * math.sin(math.pi * 22.5 / 5))  # 0.3 N m peak


@pytest.mark.parametrize("key", [(s, c) for s in ("none", "step", "sine") for c in ("normal", "adaptive")])
def test_mission_completes_and_commands_stay_within_limits(runs, key):
    run = runs[key]
    assert run.completed or run.scenario == "step"
    assert np.max(np.abs(run.tau_cmd_nm)) <= 0.42 + 1e-9  # 0.07 m * 6 N


def test_step_fault_estimated_within_10_percent_within_10_s(runs):
    m = scenario_metrics(runs[("step", "adaptive")])
    assert m["f_hat_settle_s"] <= 10.0  # within 0.02 N m, held for 5 s
    run = runs[("step", "adaptive")]
    w = (run.t_s >= 30.0) & (run.t_s < 100.0)
    assert np.median(np.abs(run.f_hat_nm[w] - 0.2)) <= 0.02


def test_time_varying_fault_tracked_most_of_the_time(runs):
    m = scenario_metrics(runs[("sine", "adaptive")])
    assert m["f_hat_within_10pct_fraction"] > 0.8
    assert m["f_hat_rms_error_nm"] < 0.05  # a sixth of the 0.3 N m peak


@pytest.mark.parametrize("scenario", ["step", "sine"])
def test_adaptive_gives_smaller_heading_error_than_normal(runs, scenario):
    a = scenario_metrics(runs[(scenario, "adaptive")])["heading_error_rms_deg"]
    n = scenario_metrics(runs[(scenario, "normal")])["heading_error_rms_deg"]
    assert a < n


def test_adaptive_gives_smaller_cross_track_deviation_under_sine_fault(runs):
    a = fault_deviation(runs[("sine", "adaptive")], runs[("none", "adaptive")])["xtrack_deviation_max_m"]
    n = fault_deviation(runs[("sine", "normal")], runs[("none", "normal")])["xtrack_deviation_max_m"]
    assert a < n
    a_rms = scenario_metrics(runs[("sine", "adaptive")])["xtrack_rms_m"]
    n_rms = scenario_metrics(runs[("sine", "normal")])["xtrack_rms_m"]
    assert a_rms <= n_rms


def test_fault_free_runs_agree(runs):
    # Remark 13: without a fault the adaptive law keeps the normal law's performance
    a = scenario_metrics(runs[("none", "adaptive")], SCENARIOS["step"])
    n = scenario_metrics(runs[("none", "normal")], SCENARIOS["step"])
    assert a["xtrack_max_m"] == pytest.approx(n["xtrack_max_m"], abs=0.05)
