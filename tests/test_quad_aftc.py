"""4.2 adaptive FTTC of the quadrotor: Theorem 6 design, (143)-(144), (152), and the 4.2.3 scenarios.

Numbers: Table 4.1 airframe, hover PWM m g / (4 K_m) = 0.0286125, PWM in [0, 0.05] and
0.05 / s, so the PWM amplitude budget about hover is 0.05 - 0.0286125 = 0.0213875 and the
motor-rate limit K_m * 0.05 / s = 6 N/s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.control.quad_aftc import (
    N_STATES,
    QuadAdaptiveController,
    QuadAftcParams,
    QuadNormalController,
    aftc_problem,
    baseline_error_feedback,
    design_quad_aftc,
    estimation_poles,
    fault_matrix,
)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.control.quad_baseline import QuadBaselineParams, baseline_problem
from uvpilot.models.quadrotor import MOTOR_NAMES, MotorBank, QuadrotorSim, hover_linearization, mixer_matrix
from uvpilot.loading.catalogue import load_airframe
from uvpilot.experiments.quad_aftc_scenario import (
    CONTROLLERS,
    DT_S,
    QuadAftcScenario,
    max_thrust_n,
    run_scenario,
    scenario_airframe,
    scenario_metrics,
    survives,
)
from uvpilot.experiments.thesis_report import SECTIONS
from uvpilot.loading.scenarios import load_scenario

#: the cases of 4.2.3 (and ours), from their scenario files
FILES = {"all-60": "4.2-scenario1a", "rear-left-50": "4.2-scenario1b", "rear-30-gust": "4.2-scenario2-c-1m",
         "all-25": "4.2-scenario3", "rear-left-25": "4.2-scenario1b-feasible"}
SCENARIOS = {k: load_scenario(n).params for k, n in FILES.items()}
P = load_airframe("thesis-4.1")
HOVER_PWM = 1.4 * 9.81 / (4 * 120.0)
BUDGET = 0.05 - HOVER_PWM
#: 4.2.3 cases the vehicle can carry (ours and scenario 3's fault) and those it cannot (scenario 1)
FEASIBLE = ["all-25", "rear-left-25"]
INFEASIBLE = ["all-60", "rear-left-50"]


@pytest.fixture(scope="module")
def design(quad_synthesis_dir):
    # a cold solve takes about a minute on a loaded machine; the suite's shared cache (in pytest's
    # cache directory) keeps it between runs
    cache = SynthesisCache(quad_synthesis_dir)
    return design_quad_aftc(P, QuadAftcParams(), cache=cache)


@pytest.fixture(scope="module")
def runs(design):
    return {(s, c): run_scenario(SCENARIOS[s], c, design) for s in SCENARIOS for c in CONTROLLERS}


# --------------------------------------------------------------------------- design


def test_problem_is_theorem_6_on_the_20_state_model():
    prob = aftc_problem(P)
    assert prob.A.shape == (N_STATES, N_STATES) and prob.B.shape == (N_STATES, 4)
    # (8): dF' = -omega_m dF + K_m omega_m du
    np.testing.assert_allclose(prob.A[16:, 16:], -15.0 * np.eye(4))
    np.testing.assert_allclose(prob.B[16:, :], 1800.0 * np.eye(4))
    amp = [b for b in prob.bounds if b.kind == "command"]
    rate = [b for b in prob.bounds if b.kind == "rate"]
    assert len(amp) == 4 and len(rate) == 4
    assert amp[0].limit == pytest.approx(BUDGET) and BUDGET == pytest.approx(0.0213875)
    assert rate[0].limit == pytest.approx(6.0)
    # (130): |K_m omega_m u_i - omega_m F_i|
    assert rate[1].F[17] == pytest.approx(-15.0) and rate[1].H[1] == pytest.approx(1800.0)


def test_fault_matrix_is_minus_b_for_the_static_motor():
    _, BF = hover_linearization(P, "thrust")
    E = fault_matrix(P)
    np.testing.assert_allclose(E[4:16], -120.0 * BF)
    assert np.all(E[:4] == 0) and np.all(E[16:] == 0)
    # a 0.01 PWM loss on every motor is 1.2 N each, 4.8 N less lift: z'' = -4.8 / 1.4
    assert (E @ np.full(4, 0.01))[12] == pytest.approx(-4.8 / 1.4)


def test_design_is_hurwitz_meets_128_and_keeps_the_bounds_on_the_ellipsoid(design):
    g = design.gain
    assert g.max_real_eigenvalue < -0.1
    assert g.lmi_residual < 0
    for mg in g.margins:
        assert mg.worst_case <= mg.limit * (1 + 1e-4)
    amp = [mg for mg in g.margins if mg.kind == "command"]
    assert all(0 < mg.worst_case < BUDGET for mg in amp)  # PWM never leaves [0, 0.05] from inside E
    # a 1 m step on x, y or z and every other axis state at its expected size lie in E
    assert design.ellipsoid_holds().all()
    Acl = design.A + design.B @ design.Gamma
    lyap = design.error_feedback.P @ Acl + Acl.T @ design.error_feedback.P
    assert np.linalg.eigvalsh(0.5 * (lyap + lyap.T)).max() < 0  # (149)


def test_gamma_is_the_baseline_gain_through_the_inverse_mixer(design, quad_synthesis_dir):
    kb = SynthesisCache(quad_synthesis_dir).tracking(baseline_problem(P)).K
    G = design.Gamma
    assert G.shape == (4, N_STATES) and np.all(G[:, 16:] == 0)  # the baseline has no thrust states
    # thrust = K_m * PWM, and the mixer (5) turns the four thrusts back into the baseline's wrench
    np.testing.assert_allclose(mixer_matrix(P) @ (120.0 * G[:, :16]), kb, rtol=1e-12, atol=1e-12)
    # P solves the Lyapunov equation with Q_e = diag(baseline Q, I / 2^2)
    qb, _ = QuadBaselineParams().weights()
    Acl = design.A + design.B @ G
    resid = Acl.T @ design.error_feedback.P + design.error_feedback.P @ Acl
    np.testing.assert_allclose(resid[:16, :16], -qb, atol=1e-8)
    np.testing.assert_allclose(resid[16:, 16:], -np.eye(4) / 4.0, atol=1e-8)
    assert np.linalg.eigvalsh(design.error_feedback.P).min() > 0
    # the baseline's slowest mode (its integrators), as measured: -0.685 / s
    assert design.error_feedback.decay_rate_per_s == pytest.approx(0.685, abs=0.005)
    with pytest.raises(ValueError):
        baseline_error_feedback(P, design.A, design.B, np.zeros((4, 20)))


def test_delivered_thrust_shift_makes_the_target_the_nominal_loop(design):
    # A D + B + E = 0 with D f = [0; 0; K_m f]: PWM f made up for a thrust K_m f lost leaves the body alone,
    # so K acting on s_hat - D f_hat turns (141) into (151) whatever f_hat is
    D = np.zeros((N_STATES, 4))
    D[16:, :] = 120.0 * np.eye(4)
    np.testing.assert_allclose(design.A @ D + design.B + design.E, 0.0, atol=1e-9)
    assert np.abs(design.B).max() == pytest.approx(1800.0)  # not trivially zero


def test_adaptation_gain_is_the_smallest_on_the_grid_with_a_0_3_per_s_estimation_loop(design):
    # the rule of QuadAftcParams.adaptation_gain: 1e-4 reaches -0.3 / s, the grid point below it does not
    assert design.params.adaptation_gain == (1e-4,) * 4
    assert estimation_poles(design).real.max() <= -0.3
    slower = dataclasses.replace(design, params=dataclasses.replace(design.params, adaptation_gain=(3e-5,) * 4))
    assert estimation_poles(slower).real.max() > -0.3


def test_pwm_rate_on_the_ellipsoid_is_reported(design):
    # (130) bounds the thrust rate, not the PWM rate: the PWM rate of u = K s on E is a check, and
    # the rate clip enforces 0.05 / s; on our design the worst case is just above it
    worst = design.pwm_rate_worst_case
    assert worst.shape == (4,) and np.all(np.isfinite(worst))
    assert 0.03 < worst.min() and worst.max() < 0.07


def test_estimation_loop_is_stable(design):
    poles = estimation_poles(design)
    assert poles.shape == (24,) and poles.real.max() < 0


# --------------------------------------------------------------------------- controllers


def fly(ctl, seconds, ref=(0.0, 0.0, 1.0, 0.0), faults=None):
    sim = QuadrotorSim(P, motor_faults=faults)
    sim.reset()
    ctl.reset()
    n = int(round(seconds / DT_S))
    states, pwms, fh = np.empty((n, 12)), np.empty((n, 4)), np.empty((n, 4))
    for k in range(n):
        pwm, diag = ctl.step(DT_S, sim.measure(), np.asarray(ref))
        states[k] = sim.step(pwm, DT_S)
        pwms[k], fh[k] = pwm, diag["f_hat"]
    return states, pwms, fh


@pytest.mark.parametrize("cls", [QuadNormalController, QuadAdaptiveController])
def test_climbs_to_1_m_within_the_pwm_limits(design, cls):
    # the slowest closed-loop pole is at -0.25 / s (the integrals): 40 s is 10 time constants
    states, pwms, fh = fly(cls(design), 40.0)
    assert states[-1, 2] == pytest.approx(1.0, abs=1e-3)
    # measured: the 1 m climb peaks at 1.63 m (the PWM-rate clip of 0.05 / s slows the braking); bounded
    assert 1.0 < states[:, 2].max() < 1.7
    # a vertical climb stays vertical: x, y and yaw stay within 0.1 % of the 1 m step. The hover
    # model decouples them exactly; what couples them is the LMI gain's solver noise (measured
    # 3.7e-6 and 6.5e-6 rad on two machines), and a real coupling (a wrong mixer sign) moves them by 0.1-1
    np.testing.assert_allclose(states[:, [0, 1, 5]], 0.0, atol=1e-3)
    assert pwms.min() >= 0.0 and pwms.max() <= 0.05
    assert np.abs(np.diff(pwms, axis=0)).max() <= 0.05 * DT_S + 1e-15
    np.testing.assert_allclose(pwms[-1], HOVER_PWM, atol=2e-5)


def test_adaptive_equals_normal_without_a_fault(design):
    # (152): with e = 0 and f_hat = 0, u_ad = 0; only the nonlinear plant's small mismatch moves e
    s_n, p_n, _ = fly(QuadNormalController(design), 10.0)
    s_a, p_a, fh = fly(QuadAdaptiveController(design), 10.0)
    assert np.abs(fh).max() < 1e-3  # under 0.12 N of thrust
    assert np.abs(s_n[:, 2] - s_a[:, 2]).max() < 0.05  # measured 0.029 m during the climb


def test_projection_keeps_f_hat_in_its_bounds(design):
    ctl = QuadAdaptiveController(design)
    ctl.reset()
    x = np.zeros(12)
    ctl.step(DT_S, x, np.zeros(4))
    lo, hi = design.params.fault_lower_pwm, design.params.fault_upper_pwm
    seen = []
    for k in range(300):
        x = np.zeros(12)
        x[2] = -5.0 if k < 150 else 5.0  # huge errors drive (144) hard both ways
        _, diag = ctl.step(DT_S, x, np.zeros(4))
        seen.append(diag["f_hat"])
    seen = np.array(seen)
    assert seen.min() >= lo and seen.max() <= hi
    assert seen.max() == pytest.approx(hi) or seen.min() == pytest.approx(lo)  # it did reach a bound


def test_reset_and_arguments_are_checked(design):
    ctl = QuadNormalController(design)
    with pytest.raises(ValueError):
        ctl.step(DT_S, np.zeros(11), np.zeros(4))
    with pytest.raises(ValueError):
        ctl.step(0.0, np.zeros(12), np.zeros(4))
    with pytest.raises(ValueError):
        QuadAftcParams(adaptation_gain=(1.0, 1.0, 1.0))
    with pytest.raises(ValueError):
        QuadAftcParams(fault_lower_pwm=0.1, fault_upper_pwm=0.05)


# --------------------------------------------------------------------------- scenarios


def test_registered_in_the_thesis_report():
    from uvpilot.experiments.thesis_report import SECTION_SCENARIOS
    from uvpilot.loading.scenarios import load_scenario

    assert "4.2" in SECTIONS
    assert {load_scenario(n).runner for n in SECTION_SCENARIOS["4.2"]} == {"quad_aftc_scenario"}


def test_scenario_1_faults_leave_less_thrust_than_the_weight():
    # 60 % in all: 4 * 0.4 * 6 = 9.6 N; 50 % rear and left: pairs held to 3 N, 2 * 3 + 2 * 3 = 12 N
    assert max_thrust_n(P, SCENARIOS["all-60"].losses) == pytest.approx(9.6)
    assert max_thrust_n(P, SCENARIOS["rear-left-50"].losses) == pytest.approx(12.0)
    assert P.weight_n == pytest.approx(13.734)
    assert max_thrust_n(P, SCENARIOS["rear-30-gust"].losses) == pytest.approx(2 * 4.2 + 2 * 6.0)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_crash_is_detected_and_reported_not_raised(runs, scenario):
    for c in CONTROLLERS:
        run = runs[(scenario, c)]
        m = scenario_metrics(run)
        assert m["crashed"] == float(run.crashed)
        if run.crashed:
            # QuadrotorSim.crashed(): the last step met the ground, already falling faster than 0.5 m/s a step before
            assert run.state[-1, 2] == 0.0 and run.state[:, 2].min() == 0.0 and run.state[-2, 8] < -0.5
            assert math.isinf(m["settling_s"])
            assert run.crash_time_s == pytest.approx(run.t_s[-1])
            assert run.crash_time_s > SCENARIOS[scenario].fault_start_s  # only after the fault


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_pwm_within_amplitude_and_rate_limits(runs, scenario):
    for c in CONTROLLERS:
        run = runs[(scenario, c)]
        assert run.pwm.min() >= 0.0 and run.pwm.max() <= 0.05
        assert np.abs(np.diff(run.pwm, axis=0)).max() <= 0.05 * DT_S + 1e-15


@pytest.mark.slow
@pytest.mark.parametrize("scenario", INFEASIBLE)
def test_scenario_1_crashes_both_controllers_on_our_numbers(runs, scenario):
    # the thrust left is below the weight (see above): a fall from 1 m within about 1 s
    for c in CONTROLLERS:
        run = runs[(scenario, c)]
        assert run.crashed and run.crash_time_s < 30.0 + 1.5


@pytest.mark.slow
def test_scenario_2_normal_controller_crashes_and_it_is_reported(runs):
    run = runs[("rear-30-gust", "normal")]
    assert run.crashed
    # on our numbers it crashes from the rear-motor loss alone, before the 40 s gust
    assert 20.0 < run.crash_time_s < 40.0


def test_feasible_cases_leave_more_thrust_than_the_weight():
    # 25 % in all: 4 * 0.75 * 6 = 18 N; 25 % rear and left: pairs held to 4.5 N, 2 * 4.5 + 2 * 4.5 = 18 N
    for key in FEASIBLE:
        assert max_thrust_n(P, SCENARIOS[key].losses) == pytest.approx(18.0)
    assert 18.0 > P.weight_n


@pytest.mark.slow
@pytest.mark.parametrize("scenario", FEASIBLE)
def test_adaptive_survives_a_loss_the_normal_controller_does_not(runs, scenario):
    a = scenario_metrics(runs[(scenario, "adaptive")])
    n = scenario_metrics(runs[(scenario, "normal")])
    # measured: the normal law crashes about 1 s after the onset (its PWM never reaches the faulty
    # hover PWM 0.0381 in time, item 87); the adaptive law comes down to 0.22 m (all) / 0.51 m
    # (rear and left) and returns within 5 % of the set-point in 15.5 s / 14.2 s
    assert n["crashed"] and 30.0 < n["crash_time_s"] < 32.0
    assert not a["crashed"]
    assert a["min_altitude_m"] > 0.1 and a["overshoot_pct"] < 90.0
    assert a["settling_s"] < 20.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", FEASIBLE)
def test_fault_estimate_converges_to_the_injected_loss(runs, scenario):
    run = runs[(scenario, "adaptive")]
    late = run.t_s >= 30.0 + 10.0
    assert late.any()
    lost = run.fault_pwm[late]
    faulty = np.array([m in SCENARIOS[scenario].losses for m in MOTOR_NAMES])
    assert np.all(lost[:, faulty] > 0.008)  # 0.25 of a command near 0.036 to 0.043
    # within 10 % of the largest injected loss from 10 s after the onset (measured 0.0004 / 0.0002 PWM)
    assert np.abs(run.f_hat[late] - lost).max() < 0.1 * lost.max()
    if not faulty.all():  # and healthy motors are not blamed for more than that either
        assert np.abs(run.f_hat[late][:, ~faulty]).max() < 0.1 * lost.max()


@pytest.mark.slow
def test_target_model_stays_on_the_nominal_trajectory_under_the_fault(design):
    # the bug item 88 records: without the delivered-thrust shift the target model wandered by metres
    sim = QuadrotorSim(P, motor_faults=SCENARIOS["all-25"].motor_faults())
    sim.reset()
    ctl = QuadAdaptiveController(design)
    ctl.reset()
    ref = np.array([0.0, 0.0, 1.0, 0.0])
    assert ctl.target_model_state is None
    z_target = []
    for _ in range(int(round(45.0 / DT_S))):
        pwm, _ = ctl.step(DT_S, sim.measure(), ref)
        sim.step(pwm, DT_S)
        if sim.t_s >= 29.0:
            z_target.append(ctl.target_model_state[6])
    # the climb has settled by 29 s; after the onset the target moves only by the D f_hat' term, which
    # the soft K turns into a dip of measured 0.68 m while f_hat rises (without the shift: 15 m, a crash)
    assert np.abs(np.array(z_target) - 1.0).max() < 0.8


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason=(
    "on our numbers scenario 1's faults leave less thrust than the weight: no law can hold it (item 84)"))
@pytest.mark.parametrize("scenario", INFEASIBLE)
def test_adaptive_beats_normal_in_the_thesis_cases(runs, scenario):
    a = scenario_metrics(runs[(scenario, "adaptive")])
    n = scenario_metrics(runs[(scenario, "normal")])
    assert not a["crashed"]
    assert a["overshoot_pct"] < n["overshoot_pct"] or n["crashed"]


@pytest.fixture(scope="module")
def measured_yaw(quad_synthesis_dir):
    """Scenario 2 with the measured yaw coefficient C = k_M / k_F = 0.0245 m, and its own design.

    Solved last by tests/warm_quad_cache.py when these tests are in the session (a minute of a core,
    cold): the modules that use ``quad_synthesis_dir`` run after all the others (tests/conftest.py),
    so in the whole suite the warming child has the rest of the run to solve it in."""
    sc = load_scenario("4.2-scenario2").params
    quad = scenario_airframe(sc, P)
    assert quad.thrust_to_moment_m == 0.0245 and P.thrust_to_moment_m == 1.0
    return sc, design_quad_aftc(quad, QuadAftcParams(), cache=SynthesisCache(quad_synthesis_dir))


#: noise seeds the scenario-2 claims are checked over. The claim is about a law, not a seed: the normal law
#: crashes, the adaptive one holds. Over n seeds, a law that holds on at most half of all seeds (no better
#: than a coin) still holds on all n with probability <= 2^-n, and one that holds on at least half crashes
#: on all n with probability <= 2^-n; with n = 6 that is 1.6 %, so neither count below passes by luck.
#: The report flies 20 (its survival rows, seeds 0-19).
CLAIM_SEEDS = range(6)


def _survivors(sc, design, controller):  # type: ignore[no-untyped-def]
    """The metrics of ``controller`` over CLAIM_SEEDS and how many of them survive."""
    mets = [scenario_metrics(run_scenario(sc, controller, design, seed=s)) for s in CLAIM_SEEDS]
    return mets, sum(survives(m) for m in mets)


@pytest.mark.slow
def test_scenario_2_with_the_measured_yaw_coefficient_as_the_thesis_says_over_the_seeds(measured_yaw):
    # 4.2.3.3: the normal law crashes, the adaptive law holds (60 % overshoot). With C = 0.0245 m the single
    # motor's loss yaws the vehicle 1 / 0.0245 = 41 times more slowly than with C read as 1 m. The report's
    # 20 seeds: 20 of 20 adaptive runs hold (39-58 %), 0 of 20 normal ones. The normal law crashes 1.2 s after
    # the fault, before the gust the thesis blames (docs/thesis-deviations.md 118).
    sc, design = measured_yaw
    normal, n_alive = _survivors(sc, design, "normal")
    adaptive, a_alive = _survivors(sc, design, "adaptive")
    assert (n_alive, a_alive) == (0, len(CLAIM_SEEDS))
    # free fall from 1 m takes 0.45 s: no crash sooner after the 20 s fault; all before the 40 s gust
    assert all(20.45 < m["crash_time_s"] < 40.0 for m in normal)
    assert all(m["overshoot_pct"] < 70.0 and m["settling_s"] < 15.0 for m in adaptive)
    assert all(m["pwm_max"] <= 0.05 and m["pwm_rate_max_per_s"] <= 0.05 + 1e-12 for m in adaptive)


def test_a_case_with_its_own_yaw_coefficient_needs_its_own_design(design):
    sc = load_scenario("4.2-scenario2").params
    with pytest.raises(ValueError, match="design is for C = 1.0 m"):
        run_scenario(sc, "normal", design)


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="with Table 4.1's C = 1 read as 1 m the adaptive law holds scenario 2 on "
                   "3 of the report's 20 noise seeds: the yaw of the lost thrust, 1 rad in 0.3 s, takes it down")
def test_scenario_2_with_c_read_as_1_m_as_the_thesis_says_over_the_seeds(design):
    # the same claim and the same seed count as with the measured C; what fails is the adaptive count (at most
    # 3 of 20 hold, so 6 of 6 cannot), not a seed chosen for crashing
    sc = SCENARIOS["rear-30-gust"]
    _, n_alive = _survivors(sc, design, "normal")
    _, a_alive = _survivors(sc, design, "adaptive")
    assert (n_alive, a_alive) == (0, len(CLAIM_SEEDS))


def test_survival_is_no_crash_and_a_finite_settling_time():
    assert survives({"crashed": 0.0, "settling_s": 9.8})
    assert not survives({"crashed": 1.0, "settling_s": math.inf})
    assert not survives({"crashed": 0.0, "settling_s": math.inf})  # still outside 5 % at the end


def test_a_loss_on_the_deviation_from_trim_by_hand():
    # 60 % loss, trim reading: F = F_hover + 0.4 (F_healthy - F_hover); F_hover = 1.4 * 9.81 / 4 = 3.4335 N
    sc = QuadAftcScenario("trim", {"front": 0.6}, 1.0, fault_on_trim_deviation=True)
    with pytest.raises(ValueError, match="hover thrust"):
        sc.motor_faults()
    bank = MotorBank(P, sc.motor_faults(P.hover_thrust_n))
    bank.reset(0.04)  # steady at K_m 0.04 = 4.8 N on every motor
    f = bank.step(np.full(4, 0.04), 1.0, DT_S)  # the fault is active at the end of the step
    np.testing.assert_allclose(f, [3.4335 + 0.4 * (4.8 - 3.4335), 4.8, 4.8, 4.8], rtol=1e-12)
    # the most level thrust: each motor at full PWM gives 3.4335 + 0.4 (6 - 3.4335) = 4.4601 N
    all60 = {m: 0.6 for m in MOTOR_NAMES}
    assert max_thrust_n(P, all60, on_trim_deviation=True) == pytest.approx(4 * 4.4601, abs=1e-9)
    assert max_thrust_n(P, all60) == pytest.approx(4 * 0.4 * 6.0)  # on the delivered thrust: 9.6 N


@pytest.mark.slow
def test_noise_does_not_change_the_25_percent_case(runs, design):
    # the rate clip acts on most steps with this noise; because its deficit is not fed to the target
    # model, the noisy runs give the noise-free numbers (measured 78.43 / 78.51 % against 78.33 %)
    clean = scenario_metrics(runs[("all-25", "adaptive")])
    for seed in (0, 1):
        sc = QuadAftcScenario("all-25 with noise", SCENARIOS["all-25"].losses, 30.0, noise_variance=1e-4)
        run = run_scenario(sc, "adaptive", design, seed=seed)
        m = scenario_metrics(run)
        assert not run.crashed and m["overshoot_pct"] == pytest.approx(clean["overshoot_pct"], abs=1.0)
        assert run.rate_saturated.mean() > 0.5  # the clip is busy: the test is about noise, not luck


@pytest.mark.slow
def test_scenario_2_as_the_thesis_says_once_the_pwm_may_move_twice_as_fast(design):
    # the diagnosis of item 90: the 0.05 / s PWM rate is what puts scenario 2 on the edge. With 0.1 / s (the
    # same design; plant and clip both faster) the normal law still crashes and the adaptive law holds
    # through the fault, the gust and the noise (measured 49 % overshoot, settling 9.8 s; thesis 60 %)
    fast = dataclasses.replace(design, quad=dataclasses.replace(P, pwm_rate_limit_per_s=0.1))
    n = scenario_metrics(run_scenario(SCENARIOS["rear-30-gust"], "normal", fast))
    a = scenario_metrics(run_scenario(SCENARIOS["rear-30-gust"], "adaptive", fast))
    assert n["crashed"] and 20.0 < n["crash_time_s"] < 40.0
    assert not a["crashed"] and a["overshoot_pct"] < 70.0 and a["settling_s"] < 15.0
    assert a["pwm_rate_max_per_s"] <= 0.1 + 1e-12


@pytest.mark.slow
def test_fault_estimate_moves_towards_the_injected_loss_in_scenario_1(runs):
    # before scenario 1a's crash f_hat has the loss's sign and is equal on the four motors
    run = runs[("all-60", "adaptive")]
    f_end, true_end = run.f_hat[-1], run.fault_pwm[-1]
    assert np.all(true_end > 0.02)  # 0.6 of a command near 0.036 and more
    assert np.all(f_end > 0.0) and np.all(f_end < true_end)
    np.testing.assert_allclose(f_end, f_end[0], rtol=1e-3)


def test_custom_scenario_without_fault_holds_the_set_point(design):
    sc = QuadAftcScenario("none", {}, 30.0, duration_s=35.0)
    run = run_scenario(sc, "adaptive", design)
    m = scenario_metrics(run)
    # after 30 s the climb has settled: measured 0.11 % from 30 s on
    assert not run.crashed and m["overshoot_pct"] < 1.0 and m["settling_s"] == 0.0
    assert np.abs(run.fault_pwm).max() == 0.0
    with pytest.raises(TypeError):
        run_scenario("all-60", "normal", design)  # a case, not a name: the files are read by loading
    with pytest.raises(ValueError):
        run_scenario(sc, "lqr", design)
    assert set(MOTOR_NAMES) >= set(SCENARIOS["rear-left-50"].losses)


@pytest.mark.slow
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_scenario_1a_on_the_deviation_from_trim_barely_shows_at_a_settled_hover(design, controller):
    # the reading of docs/thesis-deviations.md 116: F = F_hover + 0.4 (F - F_hover) equals F at the hover
    # thrust, so a loss that starts when the climb has settled only lowers the loop gain: no altitude loss
    # to speak of (measured 0.25 % normal, 0.19 % adaptive), far from the thesis's 80 % and 20 %
    m = scenario_metrics(run_scenario(load_scenario("4.2-scenario1a-trim").params, controller, design))
    assert not m["crashed"] and m["overshoot_pct"] < 1.0 and m["settling_s"] == 0.0
