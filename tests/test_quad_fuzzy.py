"""Learning-based FTTC of 4.1 on the Table 4.1 quadrotor: gain rule, regulation (113),
reference-model target, and the 4.1.3 scenarios against the Theorem 5 baseline."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from uvpilot.control.fuzzy_gain import FuzzyGainParams, FuzzyGainScheduler
from uvpilot.control.quad_baseline import baseline_problem
from uvpilot.control.quad_fuzzy import (
    QuadFuzzy, QuadFuzzyParams, bumpless_integral, critical_gain_factor, gain_factor_limits, plant_zoh,
    sampled_loop,
)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import QuadrotorSim, actuator_augmented_model, hover_state, mixer_matrix
from uvpilot.loading.catalogue import load_airframe
from uvpilot.experiments import quad_fuzzy_scenario as qs
from uvpilot.experiments.thesis_report import SECTIONS
from uvpilot.loading.scenarios import load_scenario

#: the scenarios of 4.1.3, from their files
FILES = {"all_motors": "4.1-scenario1", "two_motors": "4.1-scenario2", "all_motors_noise": "4.1-scenario3"}
SCENARIOS = {k: load_scenario(n).params for k, n in FILES.items()}

P = load_airframe("thesis-4.1")
DT = 0.01


@pytest.fixture(scope="module")
def gain(quad_synthesis_dir):
    # the suite's shared cache, in pytest's cache directory
    return SynthesisCache(quad_synthesis_dir).tracking(baseline_problem(P))


def _radius(A):
    return float(np.abs(np.linalg.eigvals(A)).max())


def test_sampled_loop_matches_the_continuous_loop_with_motor_lag(gain):
    # the continuous closed loop of (6) + lag (8) + (95): its slowest pole p gives exp(p dt)
    # in the sampled loop; forward Euler on the integral moves it by O(dt^2) only
    Ab, Bb, _, _ = actuator_augmented_model(P)
    Acl = Ab.copy()
    Acl[:, :16] += Bb @ np.linalg.inv(mixer_matrix(P)) @ gain.K / P.motor_gain_n
    slow = np.linalg.eigvals(Acl).real.max()
    assert -0.8 < slow < -0.5  # -0.685 rad/s: the integral mode
    assert _radius(sampled_loop(P, gain.K, DT)[0]) == pytest.approx(math.exp(slow * DT), abs=1e-4)
    Phi, Gam = plant_zoh(P, DT)
    # the motor lag over one step: exp(-15 * 0.01) on the thrust states, K_m (1 - exp(-0.15)) from PWM
    np.testing.assert_allclose(np.diag(Phi)[12:], math.exp(-15 * DT), rtol=1e-12)
    np.testing.assert_allclose(np.diag(Gam[12:]), 120.0 * (1 - math.exp(-15 * DT)), rtol=1e-12)


def test_gain_rule_and_stability_at_the_extreme_gains(gain):
    K = gain.K
    crit = [critical_gain_factor(P, K, DT, c) for c in range(3)]
    for c, k in enumerate(crit):  # the bisection brackets the loss of stability
        f = np.ones(3)
        f[c] = k * (1 - 1e-3)
        assert _radius(sampled_loop(P, K, DT, f)[0]) < 1.0
        f[c] = k * (1 + 1e-3)
        assert _radius(sampled_loop(P, K, DT, f)[0]) > 1.0
    assert crit[1] == pytest.approx(crit[2], rel=1e-3)  # x-theta and y-phi are mirror images
    assert crit[0] > 5 * crit[1]  # the lift loop has no attitude lag inside it
    kmax = gain_factor_limits(P, K, DT)
    assert kmax == pytest.approx(tuple(k / 2 for k in crit))  # 6 dB kept at K_max, each channel on its own
    assert kmax[0] == pytest.approx(27.0, rel=1e-3)  # 54 / 2: the lift loop
    assert kmax[1] == pytest.approx(kmax[2]) and 3.0 < kmax[1] < 6.0  # 8.75 / 2
    # K_min and K_max in every combination (the channels are decoupled, so the corners bound
    # every frozen gain in the box): sampled loop inside the unit circle, and with a 25 %
    # loss in all motors (loop gain times 0.75) too
    for corner in itertools.product(*((1.0, k) for k in kmax)):
        assert _radius(sampled_loop(P, K, DT, corner)[0]) < 1.0
        assert _radius(sampled_loop(P, K, DT, 0.75 * np.array(corner))[0]) < 1.0
    assert QuadFuzzy(P, gain).gain_max_factor == pytest.approx(kmax)
    # a margin of 4 (12 dB) halves every bound again
    assert gain_factor_limits(P, K, DT, gain_margin=4.0) == pytest.approx(tuple(k / 4 for k in crit))


def test_bumpless_integral_scales_each_rows_output_at_the_state_by_hand():
    # K_e = diag(2, 1, 4, 1), K_s picks z with -3 on row 0 and x with 0.5 on row 1 (x = [x, y, z, ...])
    K = np.zeros((4, 16))
    K[:, :4] = np.diag([2.0, 1.0, 4.0, 1.0])
    K[0, 4 + 2] = -3.0
    K[1, 4 + 0] = 0.5
    integral = np.array([1.0, 2.0, 0.5, -1.0])
    x = np.zeros(12)
    x[0], x[2] = 2.0, 1.5
    # row outputs v = K_e int + K_s x: 2 - 4.5 = -2.5, 2 + 1 = 3, 2, -1; ratio halves row 0, doubles row 1
    new = bumpless_integral(K, integral, x, [0.5, 2.0, 1.0, 1.0])
    # row 0: 2 int_0' - 4.5 = -1.25 -> int_0' = 1.625; row 1: int_1' + 1 = 6 -> int_1' = 5; rows 2, 3 unchanged
    np.testing.assert_allclose(new, [1.625, 5.0, 0.5, -1.0], rtol=0, atol=1e-15)
    v_old = K @ np.concatenate([integral, x])
    v_new = K @ np.concatenate([new, x])
    np.testing.assert_allclose(v_new, [0.5, 2.0, 1.0, 1.0] * v_old, atol=1e-15)


def test_hover_is_bumpless_and_the_gain_stays_at_the_baseline(gain):
    start = hover_state(0.5, -0.3, 2.0)
    ctl = QuadFuzzy(P, gain)
    ctl.reset(start)
    for _ in range(20):
        pwm, diag = ctl.step(DT, start, np.array([0.5, -0.3, 2.0, 0.0]))
        np.testing.assert_allclose(pwm, P.hover_pwm, atol=1e-12)  # 0.0286125
        np.testing.assert_allclose(diag["gain_factor"], 1.0, atol=1e-12)  # T = centroid of Z = 0
    assert diag["ekf_updated"].all()  # step 20 is an update step (every 5)
    np.testing.assert_allclose(diag["ekf_target"], 0.0, atol=1e-12)
    np.testing.assert_allclose(diag["model_error"], 0.0, atol=1e-12)


def test_wrench_is_the_law_95_with_the_regulated_gain_113(gain):
    ctl = QuadFuzzy(P, gain)
    ctl.reset()
    x = hover_state(0.0, 0.0, 0.0)
    x[6:9] = [0.2, -0.1, -0.3]
    ref = np.array([0.3, 0.2, 0.25, 0.0])
    _, diag = ctl.step(DT, x, ref)
    kmax = ctl.gain_max_factor
    sched = FuzzyGainScheduler(FuzzyGainParams(error_max_m=0.5, d_error_max_mps=1.0, gain_min=1.0,
                                               gain_max=tuple(kmax)))
    e = ref - x[[0, 1, 2, 5]]
    kappa, fz = sched.step([e[2], e[0], e[1]], [-x[8], -x[6], -x[7]])
    np.testing.assert_allclose(diag["gain_factor"], kappa, rtol=1e-14)
    np.testing.assert_allclose(kappa, 1.0 + fz["regulation"] * (kmax - 1.0), rtol=1e-14)  # (113)
    assert kappa.min() > 1.0  # these errors fire rules beyond Z in every channel
    # the gain stepped from K (reset) to K_bar at this step: bumpless, so the wrench is still K's
    trim = np.array([P.weight_n, 0, 0, 0])
    np.testing.assert_allclose(diag["wrench"], trim + gain.K @ np.concatenate([np.zeros(4), x]), atol=1e-12)
    # the same state and reference again: same kappa, and the wrench moves by K_bar times the
    # change of x_a, here only the integral's e dt (the velocity form of (95))
    _, diag2 = ctl.step(DT, x, ref)
    np.testing.assert_allclose(diag2["gain_factor"], kappa, rtol=1e-14)
    Kbar = np.diag([*kappa, 1.0]) @ gain.K
    np.testing.assert_allclose(diag2["wrench"], diag["wrench"] + Kbar[:, :4] @ (e * DT), rtol=1e-12, atol=1e-12)


def test_a_gain_step_leaves_the_wrench_continuous(gain):
    """At every step where kappa changes, the new gain gives the wrench the old gain gives at
    this step's state with the integral carried over (u continuous), on a faulty flight."""
    ctl = QuadFuzzy(P, gain)
    start = hover_state(0, 0, 1.0)
    sim = QuadrotorSim(P, motor_faults={m: [FaultSpec("thrust", "loe", start_s=0.5, value=0.25)]
                                        for m in ("front", "rear", "left", "right")})
    sim.reset(start)
    ctl.reset(start)
    ref = np.array([0.0, 0.0, 1.0, 0.0])
    trim = np.array([P.weight_n, 0, 0, 0])
    kappa_old, integral_old, changed = np.ones(3), ctl.integral, 0
    for _ in range(200):
        x = sim.measure()
        pwm, d = ctl.step(DT, x, ref)
        kappa = d["gain_factor"]
        old_law = trim + np.diag([*kappa_old, 1.0]) @ gain.K @ np.concatenate([integral_old, x])
        np.testing.assert_allclose(d["wrench"], old_law, rtol=1e-9, atol=1e-9)
        changed += int(not np.array_equal(kappa, kappa_old))
        kappa_old, integral_old = kappa, d["integral"]
        sim.step(pwm, DT)
    assert changed > 50  # the fault makes kappa move on most steps after 0.5 s


def test_target_is_zero_without_fault_and_grows_after_one(gain):
    """Hover at 1 m: no error, target 0, kappa 1; a 25 % loss in all motors at 2 s makes the
    measured error exceed the (fault-free) model's, and the target, T and kappa rise."""
    scn = qs.QuadFuzzyScenario("f", "f", tuple((m, 0.25) for m in ("front", "rear", "left", "right")),
                               fault_start_s=2.0, duration_s=4.0, start_m=(0.0, 0.0, 1.0),
                               reference=(0.0, 0.0, 1.0, 0.0))
    ctl = QuadFuzzy(P, gain)
    sim = QuadrotorSim(P, motor_faults=scn.faults())
    sim.reset(hover_state(0, 0, 1.0))
    ctl.reset(hover_state(0, 0, 1.0))
    targets, kappas = [], []
    for _ in range(400):
        pwm, d = ctl.step(DT, sim.measure(), np.array([0.0, 0.0, 1.0, 0.0]))
        sim.step(pwm, DT)
        if d["ekf_updated"].any():
            targets.append(d["ekf_target"][0])
        kappas.append(d["gain_factor"][0])
    targets, kappas = np.array(targets), np.array(kappas)
    assert np.all(targets[:40] == 0.0) and np.all(kappas[:200] == 1.0)  # 0-2 s: no fault, no excess
    assert targets[40:].max() > 0.25 and kappas[200:].max() > 1.8  # measured 0.364 and 2.39
    assert kappas.max() <= ctl.gain_max_factor[0]


def test_reference_model_is_the_fault_free_baseline_loop(gain):
    """The model error the target is built on equals the error of the baseline flying the
    nonlinear model (4) without faults, up to the linearisation (1 m steps, 3 s)."""
    scn = qs.QuadFuzzyScenario("t", "t", (), duration_s=3.0)
    base = qs.run(scn, "baseline", gain)
    ctl = QuadFuzzy(P, gain)
    start = hover_state(*scn.start_m)
    ctl.reset(start)
    ref = np.asarray(scn.reference)
    x = start.copy()
    err_m = []
    for _ in range(300):  # the model does not depend on the state fed in: hold hover
        _, d = ctl.step(DT, x, ref)
        err_m.append(d["model_error"])
    err_m = np.array(err_m)  # model error before each step; the run records the state after it
    err_base = (ref[[2, 0, 1]] - base.state[:, [2, 0, 1]])
    np.testing.assert_allclose(err_m[0], 1.0, atol=1e-12)
    gap = np.abs(err_m[1:] - err_base[:-1]).max()
    assert gap < 0.01, gap  # measured 0.0028 m
    assert np.abs(err_base).max() == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("kwargs", [{"error_max_m": 0.0}, {"gain_margin": 1.0}, {"ekf_period_steps": 0},
                                    {"gain_max_factor": (0.5, 1.0, 1.0)}, {"control_period_s": math.nan}])
def test_bad_params_are_rejected(kwargs):
    with pytest.raises(ValueError):
        QuadFuzzyParams(**kwargs)


def test_thesis_report_registers_section_4_1():
    from uvpilot.experiments.thesis_report import SECTION_SCENARIOS
    from uvpilot.loading.scenarios import load_scenario

    assert "4.1" in SECTIONS
    assert {load_scenario(n).runner for n in SECTION_SCENARIOS["4.1"]} == {"quad_fuzzy_scenario"}


# --------------------------------------------------------------------------- whole scenarios


@pytest.fixture(scope="module")
def runs(gain):
    return {(s, c): qs.run(SCENARIOS[s], c, gain) for s in SCENARIOS for c in qs.CONTROLLERS}


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_proposed_overshoots_less_than_the_baseline_after_the_fault(runs, scenario):
    # 4.1.3: the proposed law loses less altitude (thesis 0.15 vs 0.9 m, < 0.1 vs > 0.6 m); the
    # direction holds on ours, the sizes do not (docs/thesis-deviations.md 105-106)
    base = qs.scenario_metrics(runs[scenario, "baseline"])
    prop = qs.scenario_metrics(runs[scenario, "proposed"])
    assert not base["crashed"] and not prop["crashed"]
    assert prop["deviation_z_m"] < base["deviation_z_m"]
    if scenario != "two_motors":  # a symmetric loss leaves x and y alone (noise aside)
        assert max(prop["deviation_x_m"], prop["deviation_y_m"]) < 0.05


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="4.1.3.3: x and y deviations smaller with the proposed law; ours are "
                   "equal to within 2 mm (0.280 vs 0.278 m, docs/thesis-deviations.md 110)")
def test_proposed_drifts_less_in_x_and_y_with_two_motors_lost(runs):
    base = qs.scenario_metrics(runs["two_motors", "baseline"])
    prop = qs.scenario_metrics(runs["two_motors", "proposed"])
    assert prop["deviation_x_m"] < base["deviation_x_m"] and prop["deviation_y_m"] < base["deviation_y_m"]


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
@pytest.mark.xfail(strict=True, reason="4.1.3: the proposed law returns to the altitude faster; ours settles "
                   "to 5 cm later than the baseline in every scenario, and not at all by 30 s with noise "
                   "(docs/thesis-deviations.md 110)")
def test_proposed_settles_faster_than_the_baseline(runs, scenario):
    base = qs.scenario_metrics(runs[scenario, "baseline"])
    prop = qs.scenario_metrics(runs[scenario, "proposed"])
    assert prop["settling_z_s"] < base["settling_z_s"]


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_the_baseline_settles_after_the_fault(runs, scenario):
    # the Theorem 5 loop returns to within 5 cm in 4-6 s after every 4.1.3 fault (the integral mode, -0.685 /s)
    m = qs.scenario_metrics(runs[scenario, "baseline"])
    assert math.isfinite(m["settling_z_s"]) and m["settling_z_s"] < 10.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_pwm_limits_gain_bounds_and_admissible_membership(runs, scenario):
    for c in qs.CONTROLLERS:
        r = runs[scenario, c]
        assert r.pwm.min() >= P.pwm_min and r.pwm.max() <= P.pwm_max
        assert np.abs(np.diff(r.pwm, axis=0)).max() <= P.pwm_rate_limit_per_s * DT + 1e-15
    r = runs[scenario, "proposed"]
    kmax = r.info["gain_max_factor"]
    assert r.gain_factor.min() >= 1.0 and np.all(r.gain_factor <= kmax + 1e-12)
    assert r.gain_factor[:, 0].max() > 1.5  # the regulation does act
    # 3000 steps, EKF every 5th: 600 updates, each one admissible
    assert r.membership.shape == (600, 3, 42)
    assert all(qs.membership_admissible(th) for th in r.membership)
    assert np.abs(r.membership[-1] - r.membership[0]).max() > 0.1  # and the EKF did reshape them


@pytest.mark.slow
def test_report_rows(gain):
    rows = qs.report_rows([load_scenario(n) for n in FILES.values()], gain)
    assert {r["section"] for r in rows} == {"4.1"}
    z1 = {r["controller"]: r for r in rows if r["scenario"].startswith("scenario 1")
          and r["metric"].startswith("max |z")}
    assert z1["baseline"]["thesis"] == 0.9 and z1["proposed"]["thesis"] == 0.15
    assert z1["proposed"]["ours"] < z1["baseline"]["ours"]
    assert len(rows) == 3 * (2 * 6 + 1)


def test_the_report_notes_a_claim_the_proposed_law_does_not_show():
    f = load_scenario("4.1-scenario1")  # thesis: 0.15 m for the proposed law, faster settling
    base = {"deviation_x_m": 0.0, "deviation_y_m": 0.0, "deviation_z_m": 0.63, "settling_z_s": 5.0}
    assert qs._notes({"baseline": base, "proposed": dict(base, deviation_z_m=0.16, settling_z_s=4.0)}, f) == {}
    notes = qs._notes({"baseline": base, "proposed": dict(base, deviation_z_m=0.41, settling_z_s=math.nan)}, f)
    assert set(notes) == {"z", "settling"}  # 0.41 is outside 0.15 +- 30 %; NaN: it never settles
    two = load_scenario("4.1-scenario2")  # thesis: x and y smaller with the proposed law
    b2 = dict(base, deviation_x_m=0.278, deviation_y_m=0.278)
    assert set(qs._notes({"baseline": b2, "proposed": dict(b2, deviation_x_m=0.280, deviation_y_m=0.270, settling_z_s=4.0)},
                              two)) == {"x"}
