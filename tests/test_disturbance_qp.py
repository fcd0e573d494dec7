"""Compensating QP (80)-(82): equilibrium input, boxes, safety margin, yaw-rate constraint."""

import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.disturbance_qp import DisturbanceQp, DisturbanceQpParams
from uvpilot.control.sf_model import augment_sf_model, build_sf_model
from uvpilot.errors import SynthesisError

D = math.radians


@pytest.fixture(scope="module")
def model():
    v = load_vessel("thesis-3.2")
    return v, augment_sf_model(build_sf_model(v, 0.1), 1.0, 1.0)


def _qp(am, constrained=True, yaw_limit=D(20)):
    S = np.zeros(6)
    S[3] = 1.0
    p = DisturbanceQpParams(rudder_limit_rad=D(35), rate_limit_rad_s=D(20), state_limit=yaw_limit,
                            constrained=constrained)
    return DisturbanceQp(am.A, am.B, am.G, (0, 1), S, 5, 1.0, 1.0, p)


def test_equilibrium_by_hand(model):
    v, am = model
    qp = _qp(am, constrained=False)
    a = 0.01  # m/s^2 of sway
    w = np.array([0.0, v.m22 * a])
    x = qp.equilibrium(w)
    v_eq = v.m22 * a / v.d22  # sway drift m22 a / d22 = 0.01988 m/s
    assert x[4] == pytest.approx(v_eq, rel=1e-9)
    assert x[2] == pytest.approx(-v_eq / 0.1, rel=1e-9)  # crab: u psi_e + v = 0
    # r' = 0: a21 v + b2 theta = 0
    a21 = (v.m11 - v.m22) * 0.1 / v.m33
    b2 = v.steering.moment_per_unit / v.m33
    assert x[5] == pytest.approx(-a21 * v_eq / b2, rel=1e-9)
    assert x[0] == 0.0 and x[1] == 0.0 and x[3] == pytest.approx(0.0, abs=1e-15)
    # the unconstrained minimiser of (80) is the rudder that holds it: u_ad = a/b theta_eq
    r = qp.solve(np.zeros(6), 0.0, w)
    assert r.u_ad == pytest.approx(x[5], rel=1e-6)


def test_the_coefficients_are_the_per_step_sums_numbers(model):
    """QpCoefficients against the model: x_eq per unit disturbance is the equilibrium of each channel, the
    quadratic coefficient is |B|^2 + rho (B = (0, .., 1) for the rudder command), each linear one 2 B^T (A x_eq +
    G) e_j; the arrays are copies."""
    _, am = model
    qp = _qp(am, constrained=False)
    c = qp.coefficients
    assert (c.actuator_a_per_s, c.actuator_b_per_s, c.rudder_index) == (1.0, 1.0, 5)
    for j in range(2):
        e = np.zeros(2)
        e[j] = 1.0
        np.testing.assert_array_equal(c.x_eq[:, j], qp.equilibrium(e))
        ng = am.A @ c.x_eq[:, j] + am.G[:, j]
        assert c.lin_w[j] == pytest.approx(2.0 * float(am.B.reshape(-1) @ ng), rel=1e-12, abs=1e-15)
    nb = am.B.reshape(-1)
    assert c.quad == pytest.approx(float(nb @ nb) + qp.params.regularization, rel=1e-12)
    c.x_eq[:] = 7.0
    assert not np.any(qp.coefficients.x_eq == 7.0)


def test_yaw_moment_disturbance_is_matched(model):
    v, am = model
    qp = _qp(am, constrained=False)
    w = np.array([0.05, 0.0])  # N m of yaw: cancelled by b2 theta m33 = -0.05
    u = qp.solve(np.zeros(6), 0.0, w).u_ad
    assert u == pytest.approx(-0.05 / v.steering.moment_per_unit, rel=1e-6)


def test_constrained_equals_unconstrained_when_inside_the_box(model):
    v, am = model
    w = np.array([0.0, v.m22 * 0.01])
    x = np.zeros(6)
    assert _qp(am).solve(x, 0.0, w).u_ad == pytest.approx(_qp(am, False).solve(x, 0.0, w).u_ad, rel=1e-5)


def test_amplitude_box_and_safety_margin(model):
    v, am = model
    w = np.array([-1.0, 0.0])  # asks for +127 deg of rudder
    qp = _qp(am)
    theta = D(28)  # the rudder already where the normal part sits
    x = np.zeros(6)
    x[5] = theta
    res = qp.solve(x, D(28), w)  # the normal input at its limit T - Delta T = 28 deg
    # (82): u + u_ad <= 35 deg, so the added input still has its 7 deg
    assert res.u_ad == pytest.approx(D(7), abs=1e-6)
    lo, hi = qp.box(D(-28), D(-28))
    assert lo <= -D(7) + 1e-12 and hi >= D(7)


def test_rate_window_limits_the_added_input(model):
    v, am = model
    w = np.array([-1.0, 0.0])
    qp = _qp(am)
    res = qp.solve(np.zeros(6), 0.0, w)  # theta = 0: |b u_c - a theta| <= 20 deg/s
    assert res.u_ad == pytest.approx(D(20), abs=1e-6)


def test_yaw_rate_constraint_binds(model):
    v, am = model
    w = np.array([-0.05, 0.0])
    x = np.zeros(6)
    x[3] = D(19.5)  # yaw rate near its limit, rudder hard over: r would rise over the next second
    x[5] = D(30.0)
    tight = _qp(am, yaw_limit=D(19.0)).solve(x, D(20.0), w)
    free = _qp(am, constrained=False).solve(x, D(20.0), w)
    assert tight.u_ad < free.u_ad - D(1.0)
    assert tight.status in ("free, yaw rate on bound", "free, yaw rate slack")
    # the predicted yaw rate with the added input sits on F (or beyond it by the reported slack)
    c0 = _qp(am, yaw_limit=D(19.0)).predicted_constrained_state(x, D(20.0), w)
    c1 = _qp(am, yaw_limit=D(19.0)).input_effect
    assert abs(c0 + c1 * tight.u_ad) == pytest.approx(D(19.0) + tight.slack, abs=1e-12)


def test_warm_start_and_repeatability(model):
    v, am = model
    qp = _qp(am)
    w = np.array([0.0, v.m22 * 0.01])
    first = [qp.solve(np.zeros(6), 0.0, w * s).u_ad for s in (1.0, 1.1, 1.2)]
    qp.reset()
    again = [qp.solve(np.zeros(6), 0.0, w * s).u_ad for s in (1.0, 1.1, 1.2)]
    assert np.allclose(first, again, atol=1e-7)
    # the minimiser is linear in the estimate inside the box
    assert first[1] == pytest.approx(1.1 * first[0], rel=1e-5)


def test_bad_inputs(model):
    v, am = model
    qp = _qp(am)
    with pytest.raises(ValueError, match="non-finite"):
        qp.solve(np.full(6, math.nan), 0.0, np.zeros(2))
    with pytest.raises(ValueError):
        DisturbanceQpParams(rudder_limit_rad=-1.0, rate_limit_rad_s=1.0, state_limit=1.0)
    S = np.zeros(6)
    with pytest.raises(SynthesisError, match="equilibrium"):
        # pinning the sway velocity too leaves no equilibrium for a sway force
        DisturbanceQp(am.A, am.B, am.G, (0, 1, 4), S, 5, 1.0, 1.0,
                      DisturbanceQpParams(1.0, 1.0, 1.0)).equilibrium(np.array([0.0, 1.0]))
