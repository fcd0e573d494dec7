"""LPV fault diagnosis observer (197)-(200) with the finite-time law (205)-(206)."""

import math

import numpy as np
import pytest

from uvpilot.control.lpv_ftc import BoundingBox
from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams, observer_vertex_gains
from uvpilot.models.lpv_usv import LpvUsvModel


@pytest.fixture(scope="module")
def parts():
    model = LpvUsvModel()
    box = BoundingBox(*model.scheduling_box())
    vA = np.array([model.matrices(v)[0] for v in box.vertices()])
    return model, box, vA


def test_observer_gains_satisfy_200(parts):
    _, _, vA = parts
    K, T = observer_vertex_gains(vA, 2.0)
    for A, Ko in zip(vA, K):
        Ak = A - Ko
        assert np.max(np.linalg.eigvalsh(Ak.T @ T + T @ Ak + 4.0 * T)) <= 1e-6


def test_rudder_loss_estimated(parts):
    model, box, vA = parts
    obs = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, box.weights)
    x, dt, l = np.array([0.5, 0.0, 0.0]), 0.01, []
    for k in range(800):
        t = k * dt
        u = np.array([0.4 + 0.2 * math.sin(0.5 * t), math.radians(15) * math.sin(1.1 * t)])
        eff = (1.0, 0.5 if t >= 2.0 else 1.0)
        est, _ = obs.step(dt, x, u, model.scheduling(23.8))
        l.append(est)
        x = model.step(x, u, dt, 23.8, eff)
    l = np.array(l)
    assert np.all(np.abs(l[150:200, 1] - 1.0) < 0.05)      # healthy before 2 s
    assert np.all(np.abs(l[600:, 1] - 0.5) < 0.05)         # within 10 % of 0.5 from 6 s on
    assert np.all(np.abs(l[200:, 0] - 1.0) < 0.05)         # thrust stays healthy
    assert np.all((l >= 0.05) & (l <= 1.0))                # projection


def test_nan_is_safe_fallback(parts):
    model, box, vA = parts
    obs = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, box.weights)
    est, d = obs.step(0.01, [math.nan, 0, 0], [1, 0], model.scheduling(23.8))
    assert d["fallback"] and np.array_equal(est, [1.0, 1.0])
