"""Model (40)-(41), augmentation (48)-(49) and the LQ gain design of the 3.2 controller."""

import math

import numpy as np
import pytest
import scipy.linalg

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.sf_model import augment_sf_model, build_sf_model, design_sf_gain
from uvpilot.errors import SynthesisError
from uvpilot.models.usv import UsvModel


@pytest.fixture(scope="module")
def vessel():
    return load_vessel("thesis-3.2")


def test_entries_of_40_from_table_3_2(vessel):
    m = build_sf_model(vessel, 0.1)
    A, B = m.A, m.B
    # Table 3.2 at u = 0.1 m/s: a11 = -17/33.8, a12 = -25.8*0.1/33.8, a21 = (25.8-33.8)*0.1/2.76, a22 = -0.5/2.76
    assert A[3, 3] == pytest.approx(-0.502959, rel=1e-5)
    assert A[3, 2] == pytest.approx(-0.0763314, rel=1e-5)
    assert A[2, 3] == pytest.approx(-0.2898551, rel=1e-5)
    assert A[2, 2] == pytest.approx(-0.1811594, rel=1e-5)
    assert A[0, 1] == pytest.approx(0.1) and A[0, 3] == 1.0 and A[1, 2] == 1.0
    # b2 = 0.0028385 per degree of Table 3.2 = 0.16263 per radian
    assert B[2, 0] == pytest.approx(0.0028385 * 180 / math.pi, rel=1e-4)
    assert m.G[2, 0] == pytest.approx(1 / 2.76) and m.G[3, 1] == pytest.approx(1 / 33.8)


def test_linear_model_matches_nonlinear_usv_near_the_path(vessel):
    # small perturbation about straight motion north at 0.1 m/s: (3) linearised = (40)
    m = build_sf_model(vessel, 0.1)
    usv = UsvModel(vessel)
    eps = 1e-6
    x_lin = np.array([0.0, 2 * eps, -eps, 3 * eps])  # e, psi_e, r, v
    state = np.array([0.0, x_lin[0], x_lin[1], 0.1, x_lin[3], x_lin[2]])
    tau_u = vessel.d11 * 0.1
    d = usv.derivatives(state, [tau_u, 0.0, 0.0])
    nonlinear = np.array([d[1], d[2], d[5], d[4]])  # e' = east', psi_e', r', v'
    assert np.allclose(nonlinear, m.A @ x_lin, rtol=1e-4, atol=1e-12)


def test_augmented_state_ordering_and_actuator_row(vessel):
    am = augment_sf_model(build_sf_model(vessel, 0.1), 1.0, 1.0)
    assert am.A.shape == (6, 6) and am.B.shape == (6, 1) and am.G.shape == (6, 2)
    assert am.A[0, 1] == -1.0  # (48): z' = e_ref - e
    assert am.A[5, 5] == -1.0 and am.B[5, 0] == 1.0  # (43): theta' = -a theta + b u_o
    assert am.A[3, 5] == pytest.approx(am.base.B[2, 0])  # the rudder drives r'
    assert am.E_ref[0, 0] == 1.0 and np.count_nonzero(am.E_ref) == 1
    # (91)'s S picks index 3: the yaw rate
    assert am.yaw_rate_index == 3 and am.rudder_index == 5


@pytest.mark.parametrize("speed", [0.0, -0.1, math.nan, math.inf])
def test_bad_speed_raises(vessel, speed):
    with pytest.raises(SynthesisError, match="surge_mps"):
        build_sf_model(vessel, speed)


def test_bad_actuator_raises(vessel):
    with pytest.raises(SynthesisError, match="actuator"):
        augment_sf_model(build_sf_model(vessel, 0.1), 0.0, 1.0)


def test_unconstrained_gain_is_the_riccati_lqr(vessel):
    am = augment_sf_model(build_sf_model(vessel, 0.1), 1.0, 1.0)
    Q = np.diag([1.0, 100.0, 30.0, 8.0, 100.0, 4.0])
    g = design_sf_gain(am, Q, 2.0, np.zeros((1, 6)), None)
    P = scipy.linalg.solve_continuous_are(am.A, am.B, Q, np.array([[2.0]]))
    assert np.allclose(g.K, -(am.B.T @ P) / 2.0, rtol=1e-9)
    assert g.eigenvalues.real.max() < 0
    # the Riccati residual of (59) with gamma -> inf vanishes
    Acl = am.A + am.B @ g.K
    resid = Acl.T @ g.P + g.P @ Acl + Q + g.K.T @ (2.0 * g.K)
    assert np.abs(resid).max() < 1e-8 * np.abs(g.P).max()


def test_constrained_gain_on_a_small_ellipsoid_meets_the_bounds(vessel):
    # near the path (5 mm, 0.25 deg) the ellipsoid bound (55)-(57) is achievable
    am = augment_sf_model(build_sf_model(vessel, 0.1), 1.0, 1.0)
    Q = np.diag([1.0, 100.0, 30.0, 8.0, 100.0, 4.0])
    limits = (math.radians(28), math.radians(20), math.radians(20))
    ds = np.array([[0, 0.005, math.radians(0.25), 0, 0, 0]])
    g = design_sf_gain(am, Q, 4.0, ds, limits)
    assert all(w <= lim * (1 + 1e-9) for w, lim in zip(g.worst_case, limits))
    # the worst case is what sqrt(c * row P^-1 row^T) says
    row = np.eye(6)[3]
    assert g.worst_case[2] == pytest.approx(math.sqrt(g.level * row @ np.linalg.inv(g.P) @ row))


def test_infeasible_limits_raise_a_clear_error(vessel):
    # a 1 m, 90 deg start inside the ellipsoid cannot keep 0.01 deg of rudder
    am = augment_sf_model(build_sf_model(vessel, 0.1), 1.0, 1.0)
    Q = np.diag([1.0, 100.0, 30.0, 8.0, 100.0, 4.0])
    ds = np.array([[0, -1.0, math.pi / 2, 0, 0, 0]])
    with pytest.raises(SynthesisError, match="rudder"):
        design_sf_gain(am, Q, 4.0, ds, (math.radians(0.01), math.radians(20), math.radians(20)), grid_points=9)
