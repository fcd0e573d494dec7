"""Scenarios of 4.4.4 on our numbers: mass estimate, limits, fault estimate, NaN fallback."""

import math
import warnings

import numpy as np
import pytest

from uvpilot.control.lpv_design import design as lpv_design
from uvpilot.control.synthesis import SynthesisError
from uvpilot.experiments.lpv_scenario import CONTROLLERS, design, design_for, report_rows, run
from uvpilot.loading.catalogue import load_lpv_params
from uvpilot.loading.scenarios import load_scenario

#: the scenarios of 4.4.4, from their files
FILES = {"mass": "4.4-scenario1", "rudder_fault": "4.4-scenario2", "cruise": "4.4-scenario1-cruise",
         "turn": "4.4-scenario2-turn", "turn_bounded": "4.4-scenario2-turn-bounded"}
SCENARIOS = {k: load_scenario(n).params for k, n in FILES.items()}

warnings.filterwarnings("ignore", message="Solution may be inaccurate")
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def des(tmp_path_factory):
    return design(cache_dir=tmp_path_factory.mktemp("lpv-cache"))


@pytest.fixture(scope="module")
def bounded_des(tmp_path_factory):
    return design_for(SCENARIOS["turn_bounded"], cache_dir=tmp_path_factory.mktemp("lpv-bounded-cache"))


@pytest.fixture(scope="module")
def runs(des, bounded_des):
    return {(n, c): run(SCENARIOS[n], c, bounded_des if n == "turn_bounded" else des)
            for n in SCENARIOS for c in CONTROLLERS}


def test_mass_estimate_within_5_percent_within_5_s(runs):
    r = runs["mass", "proposed"]
    assert np.all(np.abs(r.mass_hat_kg[r.t_s >= 5.0] - 63.8) <= 0.05 * 63.8)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_the_command_sent_is_the_demand_clipped_to_the_limits(runs, name, controller):
    """The actuators get the raw demand clipped to +-2 N and +-30 deg, step by step (the saturation itself).
    The sent command is within the limits by construction, so checking only that would test nothing; whether
    the *demand* stays within them is the thesis's claim, which the report rows and the strict xfails judge."""
    r = runs[name, controller]
    lim = np.array([2.0, math.radians(30.0)])
    flown = ~r.fallback
    np.testing.assert_array_equal(r.cmd[flown], np.clip(r.raw_cmd[flown], -lim, lim))


def test_the_clip_is_exercised_where_the_demand_leaves_the_limits(runs):
    """Every staging with the unbounded design asks more than 30 deg of rudder at its heading step, so the
    equality above covers the clipped case as well as the pass-through one."""
    for name in ("rudder_fault", "turn"):
        raw = runs[name, "fixed_kst1"].raw_cmd[:, 1]
        assert np.max(np.abs(raw)) > math.radians(30.0) and np.min(np.abs(raw)) < math.radians(30.0)


def test_rudder_fault_estimated_and_heading_held(runs):
    r = runs["rudder_fault", "proposed"]
    assert abs(r.eff_hat[r.t_s >= 7.0, 1] - 0.5).max() < 0.05
    assert abs(math.degrees(r.x[-1, 1]) - 45.0) < 1.0


def test_nan_measurement_holds_last_command(des):
    r = run(SCENARIOS["rudder_fault"], "proposed", des, nan_at_s=5.0)
    k = int(round(5.0 / 0.01))
    assert r.fallback[k] and r.fallback.sum() == 1
    np.testing.assert_array_equal(r.cmd[k], r.cmd[k - 1])


@pytest.mark.xfail(strict=True, reason="not reproduced: both controllers demand far beyond 30 deg at the 45 deg step")
def test_thesis_claim_rudder_within_limits_where_lqr_violates(runs):
    r = runs["rudder_fault", "proposed"]
    assert np.max(np.abs(r.raw_cmd[:, 1])) <= math.radians(30)


@pytest.mark.xfail(strict=True, reason="not reproduced: yaw rates agree within 0.1 deg/s (both saturate)")
def test_thesis_claim_smaller_yaw_rate(runs):
    p, f = runs["rudder_fault", "proposed"], runs["rudder_fault", "fixed_kst1"]
    assert np.max(np.abs(p.x[:, 2])) < np.max(np.abs(f.x[:, 2])) - math.radians(0.1)


def test_turn_scenario_fault_strikes_mid_turn(runs):
    """docs/thesis-deviations.md item 126: the heading step at 1.78 s puts the 4 s fault at the fault-free
    K_st1 turn's midpoint (22.5 deg of 45); before the fault the faulty run is the fault-free one."""
    r = runs["turn", "fixed_kst1"]
    k = int(round(4.0 / 0.01))
    assert r.t_s[k] == pytest.approx(4.0)
    assert 22.5 <= math.degrees(r.x[k, 1]) < 22.5 + 0.2  # sampled before step k, within one step's turn
    assert math.degrees(r.x[k - 1, 1]) < 22.5


def test_turn_rule_gives_the_files_heading_step(des):
    """Item 123's rule on the fault-free K_st1 loop: 4 s less the time from the step to 22.5 deg."""
    from dataclasses import replace

    scn = SCENARIOS["turn"]
    free = replace(scn, heading_step_s=0.0, rudder_loss=0.0, rudder_loss_start_s=math.inf)
    r = run(free, "fixed_kst1", des)
    t_mid = float(r.t_s[np.argmax(np.degrees(r.x[:, 1]) >= 22.5)])
    assert t_mid == pytest.approx(2.22) and scn.heading_step_s == pytest.approx(4.0 - t_mid, abs=1e-9)


def test_cruise_rule_gives_the_files_speed_step(des):
    """Item 123's rule: the largest multiple of 0.01 m/s whose step the fault-free K_st1 loop at 23.8 kg flies
    with its raw thrust within 2 N; the file's 0.53 m/s must be it (0.03 within, 0.04 beyond)."""
    from dataclasses import replace

    scn = SCENARIOS["cruise"]

    def peak_thrust(dv: float) -> float:
        free = replace(scn, true_mass_kg=23.8, speed_step_s=0.0, speed_ref_after_mps=0.5 + dv, duration_s=10.0)
        return float(np.max(np.abs(run(free, "fixed_kst1", des).raw_cmd[:, 0])))

    assert scn.speed_ref_after_mps == pytest.approx(0.53)
    assert peak_thrust(0.03) <= 2.0 < peak_thrust(0.04)


def test_cruise_mass_change_is_seen_only_after_the_speed_step(runs):
    """At a steady speed (178) does not depend on the mass (item 49): the estimate stays at the design's
    23.8 kg from the change at 5 s to the speed step at 10 s, then reaches 63.8 kg within 5 %."""
    r = runs["cruise", "proposed"]
    quiet = (r.t_s >= 5.0) & (r.t_s < 10.0)
    assert np.all(np.abs(r.mass_hat_kg[quiet] - 23.8) < 0.05 * 23.8)
    assert np.all(np.abs(r.mass_hat_kg[r.t_s >= 15.0] - 63.8) <= 0.05 * 63.8)


@pytest.mark.xfail(strict=True, reason="not reproduced (item 126): after the speed step in cruise with 63.8 kg the "
                                       "scheduled gain's RMS surge error is not smaller than K_st1's")
def test_thesis_claim_cruise_speed_error_smaller(runs):
    w = runs["cruise", "proposed"].t_s >= 10.0
    p, f = (float(np.sqrt(np.mean((runs["cruise", c].x[w, 0] - 0.53) ** 2))) for c in CONTROLLERS)
    assert p < 0.9 * f


@pytest.mark.xfail(strict=True, reason="not reproduced (item 126): with the fault mid-turn both controllers' RMS "
                                       "heading errors after the fault agree within 1 %")
def test_thesis_claim_mid_turn_heading_error_smaller(runs):
    w = runs["turn", "proposed"].t_s >= 4.0
    p, f = (float(np.sqrt(np.mean((runs["turn", c].x[w, 1] - math.radians(45.0)) ** 2))) for c in CONTROLLERS)
    assert p < 0.9 * f


def test_bounded_design_is_the_first_feasible_weight_scale():
    """Item 124's rule: Q and R scaled by 10^-k/2 with the input bounds held from a 45 deg heading step; the
    bounded LMIs are infeasible at 10^-3 and feasible at 10^-3.5 (the boundary lies near 10^-3.19), the file's."""
    step = (np.array([0.0, 0.0, 0.0, math.radians(45.0), 0.0]),)
    assert SCENARIOS["turn_bounded"].design_weight_scale == pytest.approx(10 ** -3.5)
    with pytest.raises(SynthesisError):
        lpv_design(load_lpv_params(), None, weight_scale=1e-3, bounded_states=step)
    with pytest.raises(SynthesisError):
        lpv_design(load_lpv_params(), None, weight_scale=1.0, bounded_states=step)


def test_bounded_design_keeps_every_rudder_demand_within_its_limit(runs, bounded_des):
    """The LMI bound of item 127 certifies |u| within the limits along every trajectory from inside its ellipsoid,
    at every vertex (the half-effective rudder is one): no raw demand beyond 30 deg or 2 N in the whole run,
    where the unbounded design asks 416 deg at the same step."""
    for c in CONTROLLERS:
        raw = runs["turn_bounded", c].raw_cmd
        assert np.max(np.abs(raw[:, 1])) <= math.radians(30.0) and np.max(np.abs(raw[:, 0])) <= 2.0
    assert np.max(np.abs(runs["turn", "fixed_kst1"].raw_cmd[:, 1])) > math.radians(300.0)
    # the low gain: 0.59-0.62 rad of rudder per rad of heading error at every vertex, against 6.4-9.3 unbounded
    assert np.all((np.abs(bounded_des.gains.K[:, 1, 3]) > 0.5) & (np.abs(bounded_des.gains.K[:, 1, 3]) < 0.7))


@pytest.mark.xfail(strict=True, reason="not reproduced (item 127): with the input-bounded design neither controller "
                                       "saturates, but the scheduled one's RMS heading error after the fault is larger")
def test_thesis_claim_bounded_mid_turn_heading_error_smaller(runs):
    w = runs["turn_bounded", "proposed"].t_s >= 4.0
    p, f = (float(np.sqrt(np.mean((runs["turn_bounded", c].x[w, 1] - math.radians(45.0)) ** 2)))
            for c in CONTROLLERS)
    assert p < 0.9 * f


def test_report_rows_shape(des):
    rows = report_rows([load_scenario(FILES[n]) for n in ("mass", "rudder_fault")], des)
    assert all(set(r) == {"section", "scenario", "metric", "controller", "thesis", "ours", "claim"} for r in rows)
    mass_row = rows[0]
    assert mass_row["thesis"] == 3.5 and mass_row["ours"] <= 5.0 and mass_row["claim"] is None
    # the files' claims: reach the rows whose thesis is words (the words stay in the thesis cell)
    assert rows[1]["thesis"] == "proposed remarkably smaller" and str(rows[1]["claim"]) == "lower than fixed_kst1"
    assert [str(r["claim"]) for r in rows[3:5]] == ["below 30", "above 30"]
    # the files' thesis: keys pick the rows, in the order the runner printed them before the files
    mass, rudder = "mass 23.8 -> 63.8 kg (design model (178))", "50 % rudder loss at 4 s (design model (178))"
    assert [(r["scenario"], r["metric"], r["controller"]) for r in rows] == [
        (mass, "time to mass estimate within 5 % (s)", "proposed"),
        (mass, "RMS surge-speed error (m/s)", "proposed"), (mass, "RMS surge-speed error (m/s)", "fixed_kst1"),
        (rudder, "max |rudder command| (deg)", "proposed"), (rudder, "max |rudder command| (deg)", "fixed_kst1"),
        (rudder, "max |yaw rate| (deg/s)", "proposed"), (rudder, "max |yaw rate| (deg/s)", "fixed_kst1"),
        (rudder, "RMS heading error (deg)", "proposed"), (rudder, "RMS heading error (deg)", "fixed_kst1"),
        (rudder, "rudder effectiveness estimate at end", "proposed")]
