"""4.4.5 LPV control of the quadrotor: vertex models, bounding box (227), filter (228), observer, scenario.

Airframe of Table 4.1: m = 1.4 kg, K_m = 120 N, L = 0.25 m, C = 1 m, I = (0.03, 0.03, 0.04) kg m^2,
K_1..K_3 = 0.01 N s/m. Box: mass [1.4, 1.6] kg, effectiveness [0.7, 1.0].
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from uvpilot.control.quad_lpv import (MEASURED_STATES, NOMINAL_VERTEX, LowPassFilter, LuenbergerObserver,
                                      QuadLpvController, QuadLpvParams, lpv_problem, nominal_vertex_index,
                                      observer_gain, observer_model, vertex_model)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.quadrotor import hover_linearization
from uvpilot.loading.catalogue import load_airframe
from uvpilot.experiments import quad_lpv_scenario as scn_mod
from uvpilot.experiments.quad_lpv_scenario import CONTROLLERS, metrics, report_rows, run
from uvpilot.loading.scenarios import load_scenario

#: the 4.4.5 take-off, from its file
SCENARIO = load_scenario("4.4.5-takeoff").params

P = load_airframe("thesis-4.1")
PARAMS = QuadLpvParams()
CORNERS = [(1.4, 0.7), (1.6, 0.7), (1.4, 1.0), (1.6, 1.0)]


@pytest.fixture(scope="module")
def gain(quad_synthesis_dir):
    # a cold solve takes one to two minutes; the suite's shared cache (in pytest's cache directory) keeps it
    return SynthesisCache(quad_synthesis_dir).polytopic(lpv_problem(P))


@pytest.fixture(scope="module")
def runs(gain):
    return {c: run(c, gain) for c in CONTROLLERS}


# ------------------------------------------------------------------ vertex models


def test_vertex_order_is_mass_bit_0_effectiveness_bit_1():
    np.testing.assert_allclose(PARAMS.vertices(), CORNERS)
    assert nominal_vertex_index(PARAMS, NOMINAL_VERTEX) == 2
    with pytest.raises(ValueError):
        nominal_vertex_index(PARAMS, (1.5, 1.0))


@pytest.mark.parametrize("mass, eta, z_gain", [(1.4, 0.7, 60.0), (1.6, 0.7, 52.5), (1.4, 1.0, 600 / 7),
                                               (1.6, 1.0, 75.0)])
def test_vertex_model_entries_at_the_box_corners(mass, eta, z_gain):
    A, B, G = vertex_model(P, mass, eta)
    assert A.shape == (16, 16) and B.shape == (16, 4) and G.shape == (16, 7)
    # x_a = [int e (x, y, z, psi); x]: the state x sits at offset 4
    np.testing.assert_allclose(B[4 + 8], z_gain)  # z row: eta K_m / m for every motor
    assert z_gain == pytest.approx(eta * 120.0 / mass)
    t = eta * 120.0 * 0.25
    np.testing.assert_allclose(B[4 + 9], [0, 0, t / 0.03, -t / 0.03])  # roll: L (F_left - F_right) / I_x
    np.testing.assert_allclose(B[4 + 10], [-t / 0.03, t / 0.03, 0, 0])  # pitch: L (F_rear - F_front) / I_y
    np.testing.assert_allclose(B[4 + 11], eta * 120.0 * np.array([1, 1, -1, -1]) / 0.04)  # yaw: C / I_z
    assert A[4 + 6, 4 + 4] == pytest.approx(9.81) and A[4 + 7, 4 + 3] == pytest.approx(-9.81)
    assert A[4 + 8, 4 + 8] == pytest.approx(-0.01 / mass)  # the mass enters A through the drag K_3 / m
    assert A[4 + 9, 4 + 9] == pytest.approx(-0.012 / 0.03)
    np.testing.assert_array_equal(A[0:4, 4:16], -np.eye(12)[[0, 1, 2, 5]])  # (182): int (y_ref - C x)
    assert G[4 + 8, 2] == pytest.approx(1.0 / mass)


def test_vertex_model_is_the_pwm_linearisation_scaled_by_effectiveness():
    _, Bp = hover_linearization(P, "pwm", include_drag=True)
    _, B, _ = vertex_model(P, 1.4, 0.7)
    np.testing.assert_allclose(B[4:], 0.7 * Bp)


# ------------------------------------------------------------------ scheduling (227)


@pytest.mark.parametrize("delta, mu", [
    ((1.5, 0.8), [1 / 3, 1 / 3, 1 / 6, 1 / 6]),  # s = (0.5, 1/3)
    ((1.6, 0.8), [0.0, 2 / 3, 0.0, 1 / 3]),
    ((1.4, 1.0), [0.0, 0.0, 1.0, 0.0]),
    ((1.45, 0.925), [0.1875, 0.0625, 0.5625, 0.1875]),  # s = (0.25, 0.75)
])
def test_bounding_box_weights_sum_to_one_and_reproduce_delta(delta, mu):
    w = PARAMS.weights_mu(*delta)
    np.testing.assert_allclose(w, mu, atol=1e-12)
    assert w.sum() == pytest.approx(1.0) and w.min() >= 0
    np.testing.assert_allclose(w @ PARAMS.vertices(), delta)
    # (227)'s mu for the upper corner: (dA - dA_min)/(dA_max - dA_min) * (dB - dB_min)/(dB_max - dB_min)
    assert w[3] == pytest.approx((delta[0] - 1.4) / 0.2 * (delta[1] - 0.7) / 0.3)


def test_weights_outside_the_box_clip_onto_it():
    np.testing.assert_allclose(PARAMS.weights_mu(1.8, 0.5), PARAMS.weights_mu(1.6, 0.7))


def test_scheduled_input_matrix_interpolates_1_over_m():
    # B is affine in eta but not in m: the box interpolates 1/m linearly, off by
    # ((1/1.4 + 1/1.6)/2) * 1.5 - 1 = 0.446 % at mid-mass (the bounding-box approximation)
    mu = PARAMS.weights_mu(1.5, 0.8)
    B = sum(w * vertex_model(P, m, e)[1] for w, (m, e) in zip(mu, CORNERS))
    exact = 0.8 * 120.0 / 1.5
    assert B[12, 0] / exact - 1 == pytest.approx(((1 / 1.4 + 1 / 1.6) / 2) * 1.5 - 1, rel=1e-9)
    assert B[12, 0] / exact - 1 == pytest.approx(0.004464, abs=1e-6)


# ------------------------------------------------------------------ filter (228)


@pytest.mark.parametrize("dt", [0.01, 0.003])
def test_filter_step_response_is_1_minus_exp_minus_30t_at_the_samples(dt):
    f = LowPassFilter(30.0, 2)
    out = np.array([f.step(dt, [1.0, -2.0]) for _ in range(200)])
    k = np.arange(1, 201)
    np.testing.assert_allclose(out[:, 0], 1 - np.exp(-30 * k * dt), rtol=1e-12)
    np.testing.assert_allclose(out[:, 1], -2 * (1 - np.exp(-30 * k * dt)), rtol=1e-12)
    if dt == 0.01:
        assert out[0, 0] == pytest.approx(0.259182, abs=1e-6)  # 1 - e^-0.3
        assert out[9, 0] == pytest.approx(0.950213, abs=1e-6)  # 1 - e^-3


def test_filter_validates_and_resets():
    f = LowPassFilter(30.0, 1)
    f.step(0.01, 1.0)
    f.reset(0.5)
    np.testing.assert_allclose(f.step(0.01, 0.5), 0.5)  # steady at its input
    with pytest.raises(ValueError):
        LowPassFilter(0.0)
    with pytest.raises(ValueError):
        f.step(0.0, 1.0)


# ------------------------------------------------------------------ observer


def _observer(params: QuadLpvParams = PARAMS) -> LuenbergerObserver:
    A, _ = hover_linearization(P, "pwm", include_drag=True)
    Ao, Co = observer_model(A, params.filter_bandwidth_rad_s)
    return LuenbergerObserver(Ao, Co, observer_gain(A, params.filter_bandwidth_rad_s,
                                                    params.observer_bandwidth_rad_s, params.observer_damping))


def test_observer_error_eigenvalues_are_the_placed_poles():
    # per measured axis: s^2 + 2 zeta w s + w^2 with w = 10, zeta = 0.8 -> -8 +- 6j, and the filter pole -30
    eig = np.linalg.eigvals(_observer().error_matrix)
    want = np.array([-8 + 6j] * 6 + [-8 - 6j] * 6 + [-30.0] * 6)
    key = lambda z: (round(z.real, 3), round(z.imag, 3))  # noqa: E731
    np.testing.assert_allclose(sorted(eig, key=key), sorted(want, key=key), atol=1e-4)


def test_observer_is_the_exact_zoh_map_and_its_error_decays():
    obs = _observer()
    e0 = np.concatenate([[0.5, -0.3, 0.2, 0.1, -0.1, 0.2], [1.0, -1.0, 0.5, 0.5, -0.5, 1.0], np.zeros(6)])
    obs.reset(e0)
    # the vehicle hovers at the origin and the filtered measurement is 0: the estimate is the error
    dt = 0.01
    first = obs.step(dt, np.zeros(6), np.zeros((18, 4)), np.zeros(4))
    np.testing.assert_allclose(first, scipy.linalg.expm(obs.error_matrix * dt) @ e0, atol=1e-12)
    norms = [np.linalg.norm(first)]
    for _ in range(199):
        norms.append(np.linalg.norm(obs.step(dt, np.zeros(6), np.zeros((18, 4)), np.zeros(4))))
    # the slowest mode is e^-8t (times a polynomial from the repeated poles): after 2 s below 1e-4 of the start
    assert norms[-1] < 1e-4 * np.linalg.norm(e0)
    assert norms[50] < 0.1 * np.linalg.norm(e0)


def test_the_observer_transition_is_phi_and_gamma_of_its_error_matrix():
    # Phi = exp(F dt), Gamma = int_0^dt exp(F s) ds: the upper blocks of exp([[F, I], [0, 0]] dt)
    obs = _observer()
    dt = 0.02
    n = obs.error_matrix.shape[0]
    block = np.zeros((2 * n, 2 * n))
    block[:n, :n], block[:n, n:] = obs.error_matrix, np.eye(n)
    want = scipy.linalg.expm(block * dt)
    phi, gamma = obs.transition(dt)
    np.testing.assert_allclose(phi, want[:n, :n], atol=1e-12)
    np.testing.assert_allclose(gamma, want[:n, n:], atol=1e-12)
    phi[0, 0] = 99.0  # a copy: the observer's own maps are untouched
    assert obs.transition(dt)[0][0, 0] != 99.0
    A, _ = hover_linearization(P, "pwm", include_drag=True)
    np.testing.assert_array_equal(obs.gain, observer_gain(A, PARAMS.filter_bandwidth_rad_s,
                                                          PARAMS.observer_bandwidth_rad_s, PARAMS.observer_damping))


def test_live_arrays_are_the_state_itself_and_a_step_replaces_them():
    # what a compiled twin advances in place: writing the live array moves the estimate (and the output); the
    # reference's own step makes new arrays, so the twin takes them again each step
    obs = _observer()
    obs.reset(np.arange(18.0))
    live = obs.live_estimate()
    assert live.flags.c_contiguous and live.dtype == np.float64
    live[0] = -7.0
    assert obs.estimate[0] == -7.0
    obs.step(0.01, np.zeros(6), np.zeros((18, 4)), np.zeros(4))
    assert obs.live_estimate() is not live
    f = LowPassFilter(30.0, 6)
    f.reset(np.ones(6))
    out = f.live_output()
    assert out.flags.c_contiguous and out.dtype == np.float64
    out[2] = 5.0
    assert f.output[2] == 5.0
    f.step(0.01, np.zeros(6))
    assert f.live_output() is not out


def test_observer_tracks_a_constant_velocity_without_bias():
    # x = v t with exact filtered pose: a ramp through 30/(s+30) is what the model predicts, so no bias remains
    obs = _observer()
    obs.reset(np.zeros(18))
    f = LowPassFilter(30.0, 6)
    dt, v = 0.001, 0.5
    for k in range(5000):  # 5 s
        pose = np.array([v * k * dt, 0, 0, 0, 0, 0])
        est = obs.step(dt, f.step(dt, pose), np.zeros((18, 4)), np.zeros(4))
    assert est[6] == pytest.approx(v, abs=2e-3)  # the sampled filter differs from the continuous one by O(dt)


# ------------------------------------------------------------------ synthesis and closed loop


def test_vertex_loops_are_hurwitz_and_share_the_lyapunov_matrix(gain):
    prob = lpv_problem(P)
    assert gain.lyapunov == "common" and gain.K.shape == (4, 4, 16)
    Xi = np.linalg.inv(gain.X[0])
    for i in range(4):
        for j in range(4):
            Acl = 0.5 * (prob.A_vertices[i] + prob.B_vertices[i] @ gain.K[j]
                         + prob.A_vertices[j] + prob.B_vertices[j] @ gain.K[i])
            lyap = Acl.T @ Xi + Xi @ Acl  # (188): the pair's V' < 0 with the common V = x' X^-1 x
            assert np.linalg.eigvalsh(0.5 * (lyap + lyap.T)).max() < 0
        assert np.linalg.eigvals(prob.A_vertices[i] + prob.B_vertices[i] @ gain.K[i]).real.max() < -0.5


@pytest.mark.parametrize("delta", [(1.4, 0.7), (1.5, 0.8), (1.6, 0.8), (1.55, 0.95), (1.6, 1.0)])
def test_scheduled_gain_stabilises_the_exact_model(gain, delta):
    A, B, _ = vertex_model(P, *delta)  # exact 1/m, not the box interpolation
    K = np.tensordot(PARAMS.weights_mu(*delta), gain.K, axes=1)
    assert np.linalg.eigvals(A + B @ K).real.max() < -0.5


def test_k_lqr_is_the_nominal_vertex_gain_with_the_nominal_trim(gain):
    fixed = QuadLpvController(P, gain, PARAMS, fixed_vertex=NOMINAL_VERTEX)
    fixed.schedule(1.6, 0.8)  # ignored by the fixed gain
    np.testing.assert_array_equal(fixed.gain(), gain.K[2])
    assert fixed.trim_pwm() == pytest.approx(1.4 * 9.81 / 480)  # 0.0286125
    lpv = QuadLpvController(P, gain, PARAMS)
    lpv.schedule(1.6, 0.8)
    np.testing.assert_allclose(lpv.gain(), (2 / 3) * gain.K[1] + (1 / 3) * gain.K[3])
    assert lpv.trim_pwm() == pytest.approx(1.6 * 9.81 / (4 * 0.8 * 120))  # 0.040875


def test_holds_nominal_hover_exactly_without_noise(gain):
    from uvpilot.models.quadrotor import QuadrotorSim, hover_state
    sim = QuadrotorSim(P)
    sim.reset(hover_state(0, 0, 1.0))
    ctl = QuadLpvController(P, gain, PARAMS)
    ctl.reset(hover_state(0, 0, 1.0))
    for _ in range(300):
        pwm, diag = ctl.step(0.01, sim.measure(), np.array([0, 0, 1.0, 0]))
        sim.step(pwm, 0.01)
    np.testing.assert_allclose(pwm, 1.4 * 9.81 / 480, atol=1e-12)
    np.testing.assert_allclose(sim.state, hover_state(0, 0, 1.0), atol=1e-10)


# ------------------------------------------------------------------ the 4.4.5 scenario


def test_lpv_beats_k_lqr_in_height(runs):
    m = {c: metrics(r) for c, r in runs.items()}
    assert m["lpv"]["height_residual_m"] < 0.2 * m["k_lqr"]["height_residual_m"]
    assert m["lpv"]["rms_height_error_m"] < m["k_lqr"]["rms_height_error_m"]
    assert m["lpv"]["max_height_error_after_climb_m"] < m["k_lqr"]["max_height_error_after_climb_m"]
    # gains alone help too, the scheduled trim more
    assert m["lpv"]["rms_height_error_m"] < m["lpv_gain_only"]["rms_height_error_m"] < m["k_lqr"]["rms_height_error_m"]


def test_take_off_from_the_ground_never_below_it_and_lpv_lifts_off_first(runs):
    m = {c: metrics(r) for c, r in runs.items()}
    for c, r in runs.items():
        assert m[c]["min_height_m"] == 0.0  # starts landed at z = 0 and never goes below the ground
        assert r.state[0, 2] == 0.0
    # LPV: its trim is the loaded, drained hover 0.040875 from t = 0, and the PWM climbs to it from the
    # nominal trim 0.0286125 at the 0.05 / s rate limit, 0.245 s; the thrust follows the ramp 1 / omega_m =
    # 0.067 s behind (motor lag (7)), so it reaches the weight 1.6 g at 0.312 s and the vehicle lifts off
    ramp_s = (1.6 * 9.81 / (4 * 0.8 * 120) - 1.4 * 9.81 / 480) / 0.05
    assert m["lpv"]["liftoff_s"] == pytest.approx(ramp_s + 1 / 15.0, abs=0.015)
    # K_lqr's nominal trim gives 0.8 x 1.4 g < 1.6 g: it sits on the ground until its integral has wound the
    # PWM up (the thesis's poor take-off "absent a mass variation counteracting mechanism")
    assert m["k_lqr"]["liftoff_s"] > 10 * m["lpv"]["liftoff_s"]
    climb = runs["lpv"].t_s <= SCENARIO.climb_end_s
    err = {c: np.abs(runs[c].reference[climb, 2] - runs[c].state[climb, 2]).max() for c in ("lpv", "k_lqr")}
    assert err["lpv"] < err["k_lqr"]


def test_k_lqr_height_residual_is_its_observer_bias(runs):
    # K_lqr's observer believes the nominal vehicle: in steady hover the PWM is 1.6 g / (4 0.8 K_m) = 0.040875,
    # so its model sees b = 4 K_m (0.040875 - 0.0286125) / 1.4 = 4.204 m/s^2 of spare lift. The z-axis error
    # [[0, 1, -l_q], [0, -d, -l_v], [w_f, 0, -w_f - l_f]] e + [0, b, 0] = 0 gives e_f = b / w^2 and
    # e_z = (1 + l_f / w_f) e_f = b (1 + (2 zeta w - d) / w_f) / w^2; the integral holds the estimate at
    # 1 m, so the true height sits e_z low (the thesis's "residual ... no compensation").
    b = 4 * 120 * (1.6 * 9.81 / (4 * 0.8 * 120) - 1.4 * 9.81 / 480) / 1.4
    d = 0.01 / 1.4
    e_z = b * (1 + (16 - d) / 30) / 100
    assert e_z == pytest.approx(0.06446, abs=1e-4)
    assert metrics(runs["k_lqr"])["height_residual_m"] == pytest.approx(e_z, abs=3e-3)  # still settling at 30 s
    assert abs(metrics(runs["lpv"])["height_residual_m"]) < 5e-3


@pytest.mark.xfail(strict=True, reason="our lateral motion comes from sensor noise only (the payload is centred, "
                   "the model symmetric); the LPV gains scheduled at 80 % effectiveness are smaller than K_lqr, "
                   "so noise moves it slightly more (about 0.024 m against 0.020 m; thesis: 0.6 m for K_lqr)")
def test_lpv_has_a_smaller_lateral_deviation_than_k_lqr(runs):
    m = {c: metrics(r) for c, r in runs.items()}
    assert m["lpv"]["max_lateral_deviation_m"] < m["k_lqr"]["max_lateral_deviation_m"]


def test_lateral_deviation_stays_at_noise_level(runs):
    for r in runs.values():
        assert metrics(r)["max_lateral_deviation_m"] < 0.05


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_pwm_within_amplitude_and_rate_limits(runs, controller):
    r = runs[controller]
    assert r.pwm.min() >= 0.0 and r.pwm.max() <= 0.05
    assert np.abs(np.diff(r.pwm, axis=0)).max() <= 0.05 * SCENARIO.dt_s + 1e-15
    assert not r.saturated.any()


def test_lpv_raises_the_pwm_and_k_lqr_needs_its_integral(runs):
    # the LPV trim is the drained, loaded hover 0.040875 from the start; K_lqr reaches it only through its integral
    for c in ("lpv", "k_lqr"):
        np.testing.assert_allclose(runs[c].pwm[-500:].mean(), 1.6 * 9.81 / (4 * 0.8 * 120), atol=2e-4)


def test_report_rows(gain, runs, monkeypatch):
    monkeypatch.setattr(scn_mod, "run", lambda c, g, scn=SCENARIO: runs[c])  # the fixture's runs, not three more
    rows = report_rows([load_scenario("4.4.5-takeoff")], gain)
    assert {r["section"] for r in rows} == {"4.4.5"}
    assert {r["controller"] for r in rows} == set(CONTROLLERS)
    by = {(r["metric"], r["controller"]): r for r in rows}
    assert by[("max_lateral_deviation_m", "k_lqr")]["thesis"] == 0.6
    assert by[("height_residual_m", "k_lqr")]["thesis"] == 0.1
    assert by[("height_residual_m", "k_lqr")]["ours"] == round(metrics(runs["k_lqr"])["height_residual_m"], 4)


def test_scenario_reference_and_validation():
    np.testing.assert_allclose(SCENARIO.reference(2.5), [0, 0, 0.5, 0])
    np.testing.assert_allclose(SCENARIO.reference(12.0), [0, 0, 1.0, 0])
    assert SCENARIO.climb_end_s == pytest.approx(5.0)
    with pytest.raises(ValueError):
        scn_mod.run("pid", None)
    with pytest.raises(ValueError):
        QuadLpvParams(effectiveness_range=(0.7, 1.2))
    with pytest.raises(ValueError):
        QuadLpvParams(mass_range_kg=(1.6, 1.4))
    assert MEASURED_STATES == (0, 1, 2, 3, 4, 5)
    assert math.isclose(PARAMS.filter_bandwidth_rad_s, 30.0)
