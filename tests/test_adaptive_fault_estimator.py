"""PD-type adaptive fault estimation (166): one-step numbers, projection, convergence, bad input."""

import math

import numpy as np
import pytest

from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimator, AdaptiveFaultEstimatorParams

P = np.array([[2.0, 0.5], [0.5, 1.0]])
E = np.array([[0.0], [1.0]])  # P E = [0.5, 1.0]


def make(k_p=2.0, k_d=0.5, lo=-1.0, hi=1.0):
    return AdaptiveFaultEstimator(AdaptiveFaultEstimatorParams(k_p=k_p, k_d=k_d, lower=lo, upper=hi), P, E)


def test_one_step_is_166_integrated():
    est = make()
    f1, _ = est.step(0.1, np.array([0.2, 0.1]))  # first step: no derivative term
    # k_P e^T P E dt = 2 * (0.2*0.5 + 0.1*1.0) * 0.1 = 0.04
    assert f1[0] == pytest.approx(0.04)
    f2, _ = est.step(0.1, np.array([0.4, 0.1]))
    # + 2 * (0.4*0.5 + 0.1) * 0.1 = 0.06, + k_P k_D de^T P E = 2 * 0.5 * (0.2*0.5) = 0.1
    assert f2[0] == pytest.approx(0.04 + 0.06 + 0.1)


def test_a_compiled_twins_view_is_p_e_the_gains_and_the_live_estimate():
    # what uvpilot's compiled quad-aftc reads: P E (column 0 = [0.5, 1.0]), the channel gains and bounds as
    # given, f_hat itself (written in place, seen by estimate) and e(k-1) handed over as the array itself
    est = make(k_p=2.0, k_d=0.5, lo=-0.4, hi=0.7)
    np.testing.assert_array_equal(est.error_weights, [[0.5], [1.0]])
    assert [a.tolist() for a in est.channel_params()] == [[2.0], [0.5], [-0.4], [0.7]]
    live = est.live_estimate()
    live[0] = 0.25
    assert est.estimate[0] == 0.25
    e_prev = np.array([0.1, -0.2])
    est.continue_from(e_prev)
    assert est.last_error.tolist() == [0.1, -0.2]
    # the next step's derivative term uses it: de = [0.1, 0.2], so
    # k_P (e P E dt + k_D de P E) = 2 (0.2 * 0.5 * 0.1 + 0.5 (0.1 * 0.5 + 0.2 * 1.0)) = 2 (0.01 + 0.125) = 0.27
    f, _ = est.step(0.1, np.array([0.2, 0.0]))
    assert f[0] == pytest.approx(0.25 + 0.27)
    assert est.live_estimate() is not live  # a step replaces f_hat: a twin takes it again


def test_projection_stops_at_bound_and_releases_inward():
    est = make(k_p=100.0, k_d=0.0, lo=-0.3, hi=0.3)
    f, d = est.step(0.1, np.array([1.0, 1.0]))  # raw increment 15 -> clipped
    assert f[0] == 0.3 and d["projection_active"] == 1.0
    f, d = est.step(0.1, np.array([-0.01, -0.01]))  # inward: -100 * 0.015 * 0.1 = -0.15
    assert f[0] == pytest.approx(0.15) and d["projection_active"] == 0.0


def test_converges_on_scalar_error_system():
    # e' = -a e + f~ with P = 1, E = 1: continuous estimate f_hat' = k_P (e + k_D e')
    a, f_true, dt = 2.0, 0.2, 0.001
    est = AdaptiveFaultEstimator(AdaptiveFaultEstimatorParams(k_p=20.0, k_d=0.2, lower=-1, upper=1),
                                 np.eye(1), np.eye(1))
    e, f_hat = 0.0, 0.0
    for _ in range(int(5.0 / dt)):
        f_hat = float(est.step(dt, np.array([e]))[0][0])
        e += dt * (-a * e + (f_true - f_hat))
    # linear loop s^2 + (a + k_P k_D... ) is stable and fast: poles of [[-a, -1],[k_P(1-a k_D), -k_P k_D]]
    m = np.array([[-a, 1.0], [-20.0 * (1 - a * 0.2), -20.0 * 0.2]])
    assert np.linalg.eigvals(m).real.max() < -1.0
    assert f_hat == pytest.approx(f_true, abs=1e-3)


def test_a_restarted_estimator_steps_on_as_the_one_it_continues():
    # a re-based re-design carries f_hat and e(k-1) over: the next step keeps the derivative term
    est = make()
    est.step(0.1, np.array([0.2, 0.1]))
    other = make()
    assert other.last_error is None
    other.restart(est.estimate, est.last_error)
    np.testing.assert_array_equal(other.last_error, [0.2, 0.1])
    f_a, _ = est.step(0.1, np.array([0.4, 0.1]))
    f_b, _ = other.step(0.1, np.array([0.4, 0.1]))
    assert f_b[0] == f_a[0] == pytest.approx(0.04 + 0.06 + 0.1)  # the two steps of test_one_step_is_166_integrated


def test_restart_projects_the_estimate_and_refuses_a_bad_error():
    est = make(lo=-0.2, hi=0.2)
    est.restart([0.7], [0.0, 0.0])
    assert est.estimate[0] == 0.2 and est.project([-3.0])[0] == -0.2
    with pytest.raises(ValueError, match="2 finite numbers"):
        est.restart([0.1], [math.nan, 0.0])


def test_reset_clips_initial_estimate():
    est = make(lo=-0.2, hi=0.2)
    est.reset(5.0)
    assert est.estimate[0] == 0.2


@pytest.mark.parametrize("bad", [np.array([math.nan, 0.0]), np.array([0.0, math.inf])])
def test_non_finite_error_raises(bad):
    with pytest.raises(ValueError, match="finite"):
        make().step(0.1, bad)


@pytest.mark.parametrize("kw,match", [(dict(k_p=0.0), "k_p"), (dict(k_d=-1.0), "k_d"),
                                      (dict(lo=1.0, hi=1.0), "lower < upper")])
def test_bad_params_rejected(kw, match):
    with pytest.raises(ValueError, match=match):
        make(**kw)


def test_p_must_be_positive_definite():
    with pytest.raises(ValueError, match="positive definite"):
        AdaptiveFaultEstimator(AdaptiveFaultEstimatorParams(1.0, 0.0, -1.0, 1.0), -np.eye(2), E)
