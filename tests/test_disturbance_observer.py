"""Adaptive observer (63), (67) with projection and the time-varying correction (75), (79)."""

import math

import numpy as np
import pytest

from uvpilot.errors import SynthesisError
from uvpilot.fdd.disturbance_observer import DisturbanceObserver, DisturbanceObserverParams, project_rate

# a scalar plant x' = -x + u + w: every number below follows by hand
A, B, G = [[-1.0]], [[1.0]], [[1.0]]


def _params(tv=True, gain=1.0, lo=-5.0, hi=5.0, lam=2.0):
    return DisturbanceObserverParams(observer_rate_per_s=lam, adaptation_gain=(gain,), lower=(lo,), upper=(hi,),
                                     time_varying=tv)


def _run(obs, w_of_t, t_end, dt=0.01):
    x, u, t = 0.0, 0.0, 0.0
    obs.step(dt, [x], u)
    out = []
    while t < t_end - 1e-12:
        # exact plant step with u and w held
        w = w_of_t(t)
        x = math.exp(-dt) * x + (1 - math.exp(-dt)) * (u + w)
        t += dt
        out.append((t, obs.step(dt, [x], u)[0], w_of_t(t)))
    return np.array(out)


def test_gains_and_lyapunov_solution():
    obs = DisturbanceObserver(A, B, G, _params(lam=2.0))
    # L = -A - lambda I = 1 - 2 = -1, so A_L = -2; (66) with Q = 1: P = 1/4
    assert obs.L[0, 0] == pytest.approx(-1.0)
    assert obs.P[0, 0] == pytest.approx(0.25)
    # L0 starts at -G^+ A_L = 2
    assert obs.L0[0, 0] == pytest.approx(2.0)


def test_the_matrices_and_transition_are_the_observers_as_copies():
    """What a compiled twin reads (ObserverMatrices, transition) on the scalar plant, by hand: A_L = -2, P = 1/4,
    H = G^T P = 1/4, Phi = e^{-2 dt}, Gamma = (1 - e^{-2 dt}) / 2; changing a copy leaves the observer as it was."""
    obs = DisturbanceObserver(A, B, G, _params(lam=2.0, gain=3.0, lo=-4.0, hi=6.0))
    m = obs.matrices
    assert (m.B[0, 0], m.G[0, 0], m.L[0, 0], m.A_L[0, 0]) == (1.0, 1.0, -1.0, -2.0)
    assert m.H[0, 0] == pytest.approx(0.25) and m.gamma[0, 0] == 3.0 and m.L0_init[0, 0] == pytest.approx(2.0)
    assert (m.lower.tolist(), m.upper.tolist()) == ([-4.0], [6.0])
    phi, gam = obs.transition(0.1)
    assert phi[0, 0] == pytest.approx(math.exp(-0.2), rel=1e-12)
    assert gam[0, 0] == pytest.approx((1.0 - math.exp(-0.2)) / 2.0, rel=1e-12)
    m.A_L[0, 0] = phi[0, 0] = 99.0
    assert obs.matrices.A_L[0, 0] == -2.0 and obs.transition(0.1)[0][0, 0] == pytest.approx(math.exp(-0.2))


def test_constant_disturbance_is_estimated():
    # e' = -2 e + (wh - w), wh' = -k P e = -e (k = 4, P = 1/4): poles of s^2 + 2 s + 1, a double -1
    obs = DisturbanceObserver(A, B, G, _params(tv=False, gain=4.0))
    res = _run(obs, lambda t: 0.7, 40.0)
    assert res[-1, 1] == pytest.approx(0.7, abs=1e-3)


def test_time_varying_correction_tracks_a_sine_better():
    w = lambda t: 0.5 * math.sin(0.5 * t)  # noqa: E731
    # gain 1 keeps (75) inside its existence bound k p g^2 < lambda^2 / 4 (k = 4 is the double root)
    ti = _run(DisturbanceObserver(A, B, G, _params(tv=False, gain=1.0)), w, 40.0)
    tv = _run(DisturbanceObserver(A, B, G, _params(tv=True, gain=1.0)), w, 40.0)
    late = ti[:, 0] > 20.0
    err_ti = np.max(np.abs(ti[late, 1] - ti[late, 2]))
    err_tv = np.max(np.abs(tv[late, 1] - tv[late, 2]))
    # the pure integral lags the sine by about its phase; the corrected estimate follows it
    assert err_tv < 0.5 * err_ti  # measured 0.13 against 0.52


def test_riccati_equilibrium_of_75():
    # scalar (75): l' = -(l a_L + l^2 g + k g p) = 2 l - l^2 - 1/4 (k=1, p=1/4): stable root 1 + sqrt(3)/2
    obs = DisturbanceObserver(A, B, G, _params(tv=True, gain=1.0))
    _run(obs, lambda t: 0.0, 20.0)
    assert obs.L0[0, 0] == pytest.approx(1.0 + math.sqrt(3.0) / 2.0, rel=1e-6)


def test_projection_keeps_the_estimate_in_its_box():
    obs = DisturbanceObserver(A, B, G, _params(tv=True, gain=3.0, lo=-0.3, hi=0.3))
    res = _run(obs, lambda t: 2.0, 10.0)
    assert np.all(res[:, 1] <= 0.3 + 1e-12) and np.all(res[:, 1] >= -0.3 - 1e-12)
    assert res[-1, 1] == pytest.approx(0.3)
    assert obs.diagnostics()["at_bound"] is True


@pytest.mark.parametrize("est,rate,expected", [(1.0, 0.5, 0.0), (1.0, -0.5, -0.5), (-1.0, -0.5, 0.0),
                                                (-1.0, 0.5, 0.5), (0.0, 0.5, 0.5)])
def test_projection_operator(est, rate, expected):
    out = project_rate(np.array([rate]), np.array([est]), np.array([-1.0]), np.array([1.0]))
    assert out[0] == expected


def test_equilibrium_gives_zero_error():
    # x = u = 0.5 is an equilibrium of x' = -x + u: the observer sees no error and no disturbance
    obs = DisturbanceObserver(A, B, G, _params(tv=True))
    for _ in range(50):
        w = obs.step(0.1, [0.5], 0.5)
    assert obs.diagnostics()["error_norm"] == pytest.approx(0.0, abs=1e-12)
    assert w[0] == pytest.approx(0.0, abs=1e-12)


def test_nan_measurement_raises_and_leaves_state():
    obs = DisturbanceObserver(A, B, G, _params())
    obs.step(0.1, [0.0], 0.0)
    before = obs.estimate.copy()
    with pytest.raises(ValueError, match="non-finite"):
        obs.step(0.1, [math.nan], 0.0)
    assert np.array_equal(obs.estimate, before)


def test_bad_inputs():
    with pytest.raises(ValueError):
        DisturbanceObserverParams(observer_rate_per_s=0.0, adaptation_gain=(1.0,), lower=(-1.0,), upper=(1.0,))
    with pytest.raises(ValueError):
        DisturbanceObserverParams(observer_rate_per_s=1.0, adaptation_gain=(1.0,), lower=(1.0,), upper=(-1.0,))
    with pytest.raises(SynthesisError):
        DisturbanceObserver([[math.nan]], B, G, _params())
    with pytest.raises(SynthesisError, match="dependent"):
        DisturbanceObserver(A, B, [[1.0, 2.0]], DisturbanceObserverParams(1.0, (1.0, 1.0), (-1.0, -1.0), (1.0, 1.0)))
