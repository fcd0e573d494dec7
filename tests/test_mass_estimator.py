"""Mass estimation (217)-(220): convergence on the model (178), projection and bad input."""

import math

import numpy as np
import pytest

from uvpilot.fdd.mass_estimator import MassEstimator
from uvpilot.models.lpv_usv import LpvUsvModel, LpvUsvParams


def _fly(true_mass, t_end=6.0, dt=0.01, est_mass=None):
    p = LpvUsvParams()
    model, est = LpvUsvModel(p), MassEstimator(p)
    x, out = np.array([0.3, 0.0, 0.0]), []
    for k in range(int(t_end / dt)):
        t = k * dt
        u = np.array([1.0 + 0.8 * math.sin(0.7 * t), math.radians(20) * math.sin(1.3 * t)])
        m, d = est.step(dt, x, u)
        out.append(m)
        x = model.step(x, u, dt, true_mass)
    return np.array(out), est


def test_mass_within_5_percent_within_5_s():
    m, _ = _fly(63.8)
    assert m[0] == pytest.approx(23.8)
    assert np.all(np.abs(m[int(5.0 / 0.01):] - 63.8) <= 0.05 * 63.8)


def test_nominal_mass_stays_put():
    m, _ = _fly(23.8, t_end=3.0)
    assert np.max(np.abs(m - 23.8)) < 0.05 * 23.8


def test_projection_keeps_estimate_in_bounds():
    # 120 kg is outside [23.8, 80]: (220) stops the estimate at the upper bound
    m, _ = _fly(120.0, t_end=6.0)
    assert m.max() <= 80.0 and m[-1] == pytest.approx(80.0)


def test_nan_measurement_is_a_safe_fallback():
    est = MassEstimator(LpvUsvParams())
    m, d = est.step(0.01, [math.nan, 0, 0], [1.0, 0.0])
    assert d["fallback"] and m == 23.8
