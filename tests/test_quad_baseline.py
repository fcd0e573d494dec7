"""Theorem 5 baseline tracker on the quadrotor of Table 4.1 (hover PWM m g / (4 K_m) = 0.0286125)."""

from __future__ import annotations

import numpy as np
import pytest

from uvpilot.control.quad_baseline import QuadBaseline, QuadBaselineParams, baseline_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import MOTOR_NAMES, QuadrotorSim, hover_state
from uvpilot.loading.catalogue import load_airframe

P = load_airframe("thesis-4.1")
HOVER_PWM = 1.4 * 9.81 / (4 * 120.0)
DT = 0.01


@pytest.fixture(scope="module")
def gain(quad_synthesis_dir):
    # a cold solve takes seconds; the suite's shared cache (in pytest's cache directory) keeps it
    # between runs
    cache = SynthesisCache(quad_synthesis_dir)
    return cache.tracking(baseline_problem(P))


def test_design_baseline_is_the_theorem_5_problem(gain):
    prob = baseline_problem(P)
    assert prob.A.shape == (16, 16) and prob.B.shape == (16, 4) and prob.G.shape == (16, 7)
    assert prob.gamma is None and prob.bounds == ()  # Theorem 5: no amplitude or rate LMIs
    np.testing.assert_array_equal(prob.A[0:4, 4:16], -np.eye(12)[[0, 1, 2, 5]])  # (94): -C


def fly(gain, ref, seconds, start=None, faults=None):
    """Closed loop on the nonlinear model with the thesis's PWM limits; returns outputs, PWM, flags."""
    sim = QuadrotorSim(P, motor_faults=faults)
    sim.reset(start)
    ctl = QuadBaseline(P, gain)
    ctl.reset(start)
    n = int(round(seconds / DT))
    states = np.empty((n, 12))
    pwms = np.empty((n, 4))
    sat = rate_sat = False
    for k in range(n):
        pwm, diag = ctl.step(DT, sim.measure(), np.asarray(ref, dtype=float))
        sat |= bool(diag["saturated"].any())
        rate_sat |= bool(diag["rate_saturated"].any())
        states[k] = sim.step(pwm, DT)
        pwms[k] = pwm
    return states, pwms, sat, rate_sat


def test_closed_loop_is_hurwitz_and_meets_the_riccati_inequality(gain):
    prob = baseline_problem(P)
    Acl = prob.A + prob.B @ gain.K  # (96)
    eig = np.linalg.eigvals(Acl)
    assert eig.real.max() < -0.1
    # (100): Acl^T P + P Acl + K^T R K + Q + gamma^-2 P G G^T P <= 0; the design is the H-infinity ARE's
    # solution, where (100) holds with equality: zero to rounding (1e-9 of its terms' size)
    Pm = gain.P
    ric = Acl.T @ Pm + Pm @ Acl + gain.K.T @ prob.R @ gain.K + prob.Q + Pm @ prob.G @ prob.G.T @ Pm / gain.gamma ** 2
    scale = np.linalg.norm(Acl.T @ Pm, 2) + np.linalg.norm(prob.Q, 2)
    assert np.linalg.eigvalsh(0.5 * (ric + ric.T)).max() <= 1e-9 * scale
    assert gain.gamma is not None and gain.gamma > 0


def test_gain_decouples_into_the_four_channels_of_6(gain):
    # x_a = [int e_x, int e_y, int e_z, int e_psi, x, y, z, phi, theta, psi, vx, vy, vz, p, q, r]
    used = {0: {2, 6, 12},                 # u_z: altitude
            1: {0, 4, 8, 10, 14},          # u_theta: x and theta
            2: {1, 5, 7, 11, 13},          # u_phi: y and phi
            3: {3, 9, 15}}                 # u_psi: yaw
    K = gain.K
    for row, cols in used.items():
        others = [j for j in range(16) if j not in cols]
        assert np.abs(K[row, others]).max() < 1e-5 * np.abs(K[row]).max()
        assert np.abs(K[row, sorted(cols)]).min() > 1e-3 * np.abs(K[row]).max()
    # integral action pushes the right way: more lift for a positive altitude error, less for height
    assert K[0, 2] > 0 and K[0, 6] < 0 and K[0, 12] < 0
    # x'' = g theta and u_theta = I_y theta'': a positive x error asks for positive pitch torque
    assert K[1, 0] > 0 and K[2, 1] < 0  # y'' = -g phi flips the lateral sign


def test_holds_hover_at_the_hover_pwm(gain):
    states, pwms, sat, rate_sat = fly(gain, [0.0, 0.0, 2.0, 0.0], 5.0, start=hover_state(0, 0, 2.0))
    np.testing.assert_allclose(pwms, HOVER_PWM, atol=1e-12)  # 0.0286125
    np.testing.assert_allclose(states[-1], hover_state(0, 0, 2.0), atol=1e-10)
    assert not sat and not rate_sat


def test_live_state_is_the_integrals_and_pwm_themselves_and_a_step_replaces_them(gain):
    ctl = QuadBaseline(P, gain)
    ctl.reset(hover_state(0, 0, 0.0))
    integral, pwm = ctl.live_state()
    integral[2] = 0.5
    assert ctl.integral[2] == 0.5
    ctl.step(0.01, hover_state(0, 0, 0.0), [0.0, 0.0, 0.0, 0.0])
    assert ctl.live_state()[0] is not integral and ctl.live_state()[1] is not pwm


def test_tracks_a_1_m_altitude_step_without_steady_state_error(gain):
    states, pwms, sat, rate_sat = fly(gain, [0.0, 0.0, 1.0, 0.0], 20.0)
    assert states[-1, 2] == pytest.approx(1.0, abs=1e-3)
    assert abs(states[-1, 8]) < 1e-3
    np.testing.assert_allclose(states[:, [0, 1, 5]], 0.0, atol=1e-9)  # symmetric: no tilt, no yaw
    assert pwms.min() >= 0.0 and pwms.max() <= 0.05
    assert np.abs(np.diff(pwms, axis=0)).max() <= 0.05 * DT + 1e-15
    assert not sat and not rate_sat
    np.testing.assert_allclose(pwms[-1], HOVER_PWM, atol=1e-5)


def test_integral_action_recovers_height_after_a_25_percent_loss(gain):
    # 4.1 scenario 1's fault at 5 s: steady PWM = hover / 0.75 = 0.03815 < 0.05
    faults = {m: [FaultSpec("thrust", "loe", start_s=5.0, value=0.25)] for m in MOTOR_NAMES}
    states, pwms, sat, _ = fly(gain, [0.0, 0.0, 1.0, 0.0], 30.0, start=hover_state(0, 0, 1.0), faults=faults)
    assert states[:, 2].min() < 0.9  # the fault costs height first
    assert states[-1, 2] == pytest.approx(1.0, abs=1e-3)
    np.testing.assert_allclose(pwms[-1], HOVER_PWM / 0.75, atol=1e-5)
    assert HOVER_PWM / 0.75 == pytest.approx(0.03815, abs=1e-8)
    assert pwms.max() <= 0.05 and not sat


@pytest.mark.parametrize("axis, index, size", [("x", 0, 1.0), ("y", 1, 1.0), ("psi", 5, 0.5)])
def test_tracks_horizontal_and_yaw_steps(gain, axis, index, size):
    # a tilt sign in the design model (6) that disagreed with the plant (4) would make these diverge
    ref = np.array([0.0, 0.0, 1.0, 0.0])
    ref[{"x": 0, "y": 1, "psi": 3}[axis]] = size
    states, pwms, sat, rate_sat = fly(gain, ref, 20.0, start=hover_state(0, 0, 1.0))
    assert states[-1, index] == pytest.approx(size, abs=1e-3)
    np.testing.assert_allclose(states[-1, [0, 1, 2, 5]], ref, atol=1e-3)  # the other outputs stay put
    assert np.abs(states[:, 2] - 1.0).max() < 0.05
    assert pwms.min() >= 0.0 and pwms.max() <= 0.05
    assert not sat


def test_large_step_saturates_and_the_output_keeps_its_limits(gain):
    # the integral alone drives the lift: du_z/dt = K_e,z * 30 m = 85 N/s, i.e. 0.18 PWM/s per motor > 0.05
    _, pwms, sat, rate_sat = fly(gain, [0.0, 0.0, 30.0, 0.0], 5.0)
    assert sat and rate_sat
    assert pwms.max() <= 0.05 and pwms.min() >= 0.0
    assert np.abs(np.diff(pwms, axis=0)).max() <= 0.05 * DT + 1e-15
    assert pwms.max() == pytest.approx(0.05)


def test_params_validate_and_weights_follow_brysons_rule():
    Q, R = QuadBaselineParams().weights()
    assert Q[6, 6] == pytest.approx(1 / 0.5 ** 2) and R[0, 0] == pytest.approx(1 / 2.0 ** 2)
    assert Q.shape == (16, 16) and R.shape == (4, 4)
    with pytest.raises(ValueError):
        QuadBaselineParams(lift_scale_n=0.0)
    with pytest.raises(ValueError):
        QuadBaselineParams(integral_scale=(1.0, 1.0, 1.0))
