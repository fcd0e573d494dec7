"""RK4 integrator and the 3-DOF USV model (1), (3) with current in relative velocity."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.models.integrators import rk4_step
from uvpilot.models.usv import UsvModel, body_to_ned, ned_to_body
from uvpilot.models.vessel import (
    ActuatorParams,
    PropulsionParams,
    SteeringParams,
    VesselParams,
)


def _vessel(name: str) -> VesselParams:
    """The inertia and damping of thesis Tables 3.1 and 3.2 (actuators irrelevant here)."""
    act = ActuatorParams(limit=1.0, rate_limit=1.0, a_per_s=1.0, b_per_s=1.0, unit="N")
    steering = SteeringParams(kind="rudder", moment_per_unit=1.0, actuator=act)
    propulsion = PropulsionParams(actuator=act)
    if name == "thesis-3.1":
        coeffs = dict(m11=1.956, m22=2.405, m33=0.403, d11=2.436, d22=12.992, d33=0.0564)
    else:
        coeffs = dict(m11=25.8, m22=33.8, m33=2.76, d11=12.0, d22=17.0, d33=0.5)
    return VesselParams(name=name, steering=steering, propulsion=propulsion, **coeffs)


VESSELS = ["thesis-3.1", "thesis-3.2"]


def _simulate(model, state, tau, current, dt_s, n_steps):
    x = np.array(state, dtype=float)
    for _ in range(n_steps):
        x = model.step(x, tau, current, dt_s)
    return x


# ---------------------------------------------------------------- integrator


@pytest.mark.parametrize("h", [0.5, 0.1, 0.01])
def test_rk4_one_step_is_fourth_order_taylor_polynomial_on_linear_decay(h):
    # RK4 on x' = -x reproduces exp(-h) up to and including the h^4 term
    expected = 1.0 - h + h**2 / 2.0 - h**3 / 6.0 + h**4 / 24.0
    got = rk4_step(lambda x: -x, np.array([1.0]), h)
    assert got[0] == pytest.approx(expected, rel=1e-15, abs=1e-15)


def test_rk4_global_error_falls_sixteenfold_when_step_halves():
    def global_error(n_steps: int) -> float:
        x = np.array([1.0])
        for _ in range(n_steps):
            x = rk4_step(lambda y: -y, x, 1.0 / n_steps)
        return abs(x[0] - math.exp(-1.0))

    e10, e20, e40 = global_error(10), global_error(20), global_error(40)
    assert 15.0 < e10 / e20 < 17.0
    assert 15.5 < e20 / e40 < 16.5


@pytest.mark.parametrize(
    "coeffs",
    [
        (2.0,),                      # y' = 2: solution degree 1
        (1.0, -3.0),                 # degree 2
        (0.5, 0.0, 4.0),             # degree 3
        (-1.0, 2.0, -0.5, 3.0),      # y' cubic: solution degree 4
    ],
)
def test_rk4_is_exact_for_polynomial_solutions_up_to_degree_four(coeffs):
    # augmented state [t, y], t' = 1, y' = p(t): RK4 reduces to Simpson's rule
    p = np.polynomial.Polynomial(coeffs)
    antiderivative = p.integ()

    def f(x):
        return np.array([1.0, p(x[0])])

    t0, h, n = 0.3, 0.25, 8
    x = np.array([t0, 0.0])
    for _ in range(n):
        x = rk4_step(f, x, h)
    exact = antiderivative(t0 + n * h) - antiderivative(t0)
    assert x[0] == pytest.approx(t0 + n * h, abs=1e-15)
    assert x[1] == pytest.approx(exact, rel=1e-13, abs=1e-13)


def test_rk4_error_on_a_quintic_solution_is_simpsons_h5_over_120():
    # y' = t^4 from 0: RK4 gives h/6 (4 (h/2)^4 + h^4) = 5 h^5/24, exact h^5/5
    h = 0.5
    x = rk4_step(lambda z: np.array([1.0, z[0] ** 4]), np.array([0.0, 0.0]), h)
    assert x[1] - h**5 / 5.0 == pytest.approx(h**5 / 120.0, rel=1e-12)


def test_rk4_rejects_bad_step_and_shape():
    with pytest.raises(ValueError, match="dt_s"):
        rk4_step(lambda x: -x, np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="dt_s"):
        rk4_step(lambda x: -x, np.zeros(2), math.nan)
    with pytest.raises(ValueError, match="shape"):
        rk4_step(lambda x: np.zeros(3), np.zeros(2), 0.1)


# ---------------------------------------------------------------- kinematics (1)


@pytest.mark.parametrize(
    ("psi_deg", "u", "v", "north", "east"),
    [
        (0.0, 1.0, 0.5, 1.0, 0.5),        # body x is north, body y is east
        (90.0, 1.0, 0.5, -0.5, 1.0),      # heading east: starboard points south
        (180.0, 2.0, 0.0, -2.0, 0.0),
        (-90.0, 1.0, 0.0, 0.0, -1.0),     # heading west
    ],
)
def test_kinematics_rotate_body_velocity_into_ned(psi_deg, u, v, north, east):
    model = UsvModel(_vessel("thesis-3.1"))
    psi = math.radians(psi_deg)
    d = model.derivatives([3.0, -4.0, psi, u, v, 0.25], [0.0, 0.0, 0.0], None)
    assert d[0] == pytest.approx(north, abs=1e-15)
    assert d[1] == pytest.approx(east, abs=1e-15)
    assert d[2] == 0.25
    assert body_to_ned(psi, u, v) == pytest.approx((north, east), abs=1e-15)
    assert ned_to_body(psi, north, east) == pytest.approx((u, v), abs=1e-15)


# ---------------------------------------------------------------- kinetics (3)


def test_kinetics_match_hand_values_in_still_water():
    # Table 3.1; u=1, v=0.1, r=0.2, tau=[1, 0, 0.1]:
    # u' = (2.405*0.1*0.2 - 2.436*1 + 1)/1.956 = -1.3879/1.956
    # v' = (-1.956*1*0.2 - 12.992*0.1)/2.405 = -1.6904/2.405
    # r' = ((1.956-2.405)*1*0.1 - 0.0564*0.2 + 0.1)/0.403 = 0.04382/0.403
    model = UsvModel(_vessel("thesis-3.1"))
    d = model.derivatives([0.0, 0.0, 0.3, 1.0, 0.1, 0.2], [1.0, 0.0, 0.1], [0.0, 0.0])
    assert d[3:] == pytest.approx([-1.3879 / 1.956, -1.6904 / 2.405, 0.04382 / 0.403], rel=1e-12)


def test_kinetics_match_hand_values_in_a_current():
    # heading north, current 0.3 m/s towards east: u_c = 0, v_c = 0.3 (13)
    # ground u=1, v=0 -> u_r = 1, v_r = -0.3; r = 0.2, tau_u = 2
    # u' = (2.405*(-0.3)*0.2 - 2.436 + 2)/1.956 + r v_c = -0.5803/1.956 + 0.06
    # v' = (-1.956*0.2 + 12.992*0.3)/2.405 - r u_c = 3.5064/2.405
    # r' = ((1.956-2.405)*1*(-0.3) - 0.0564*0.2)/0.403 = 0.12342/0.403
    model = UsvModel(_vessel("thesis-3.1"))
    d = model.derivatives([0.0, 0.0, 0.0, 1.0, 0.0, 0.2], [2.0, 0.0, 0.0], [0.0, 0.3])
    assert d[3:] == pytest.approx([-0.5803 / 1.956 + 0.06, 3.5064 / 2.405, 0.12342 / 0.403], rel=1e-12)


@pytest.mark.parametrize("vessel", VESSELS)
def test_steady_surge_is_thrust_over_d11_with_time_constant_m11_over_d11(vessel):
    p = _vessel(vessel)
    model = UsvModel(p)
    speed = 1.5
    tau = [p.d11 * speed, 0.0, 0.0]
    t_const = p.m11 / p.d11
    n = 400
    x = _simulate(model, np.zeros(6), tau, None, t_const / n, n)
    # u(t) = U (1 - exp(-t d11/m11)): 63.2 % after one time constant
    assert x[3] == pytest.approx(speed * (1.0 - math.exp(-1.0)), rel=1e-9)
    x = _simulate(model, x, tau, None, t_const / n, 29 * n)  # 30 time constants
    assert x[3] == pytest.approx(speed, rel=1e-9)
    assert x[4] == 0.0 and x[5] == 0.0 and x[1] == 0.0


@pytest.mark.parametrize("vessel", VESSELS)
def test_zero_thrust_vessel_drifts_with_the_current(vessel):
    # thesis 3.1.4: 0.3 m/s towards 30 deg; the hull starts at rest heading north
    model = UsvModel(_vessel(vessel))
    speed, gamma = 0.3, math.radians(30.0)
    current = np.array([speed * math.cos(gamma), speed * math.sin(gamma)])
    x = _simulate(model, np.zeros(6), [0.0, 0.0, 0.0], current, 0.02, 12_000)  # 240 s
    vn, ve = body_to_ned(x[2], x[3], x[4])
    assert (vn, ve) == pytest.approx((0.2598076211353316, 0.15), abs=1e-6)
    u_c, v_c = ned_to_body(x[2], *current)
    assert abs(x[3] - u_c) < 1e-6 and abs(x[4] - v_c) < 1e-6 and abs(x[5]) < 1e-6


@pytest.mark.parametrize(
    ("psi_deg", "gamma_deg", "beta_deg"),
    [
        (0.0, 90.0, 11.309932474020215),     # beam current: atan(0.3/1.5)
        (0.0, -90.0, -11.309932474020215),   # from starboard: crab the other way
        (45.0, 135.0, 11.309932474020215),   # same geometry, rotated hull
        (0.0, 30.0, 4.871920999791822),      # atan2(0.15, 1.5 + 0.3 cos 30)
    ],
)
def test_sideslip_under_current_equals_hand_crab_angle(psi_deg, gamma_deg, beta_deg):
    # yaw held (r forced 0): steady u_r = tau_u/d11 = 1.5, v_r = 0; ground nu = nu_r + nu_c
    p = _vessel("thesis-3.1")
    model = UsvModel(p)
    gamma = math.radians(gamma_deg)
    current = np.array([0.3 * math.cos(gamma), 0.3 * math.sin(gamma)])
    tau = np.array([p.d11 * 1.5, 0.0, 0.0])

    def yaw_held(x):
        d = model.derivatives(x, tau, current)
        d[5] = 0.0
        return d

    x = np.array([0.0, 0.0, math.radians(psi_deg), 0.0, 0.0, 0.0])
    for _ in range(2000):  # 20 s, 25 surge time constants
        x = rk4_step(yaw_held, x, 0.01)
    assert math.degrees(math.atan2(x[4], x[3])) == pytest.approx(beta_deg, abs=1e-7)


def test_yaw_rate_settles_at_tau_over_d33_with_time_constant_m33_over_d33():
    p = _vessel("thesis-3.1")
    model = UsvModel(p)
    tau_r = 0.02
    r_ss = tau_r / p.d33  # 0.35461 rad/s
    t_const = p.m33 / p.d33  # 7.1454 s
    n = 1000
    x = _simulate(model, np.zeros(6), [0.0, 0.0, tau_r], None, t_const / n, n)
    assert x[5] == pytest.approx(r_ss * (1.0 - math.exp(-1.0)), rel=1e-10)
    # psi = r_ss (t - T (1 - exp(-t/T))) at t = T: r_ss T exp(-1)
    assert x[2] == pytest.approx(r_ss * t_const * math.exp(-1.0), rel=1e-10)
    x = _simulate(model, x, [0.0, 0.0, tau_r], None, t_const / 100, 1500)  # 15 more T
    assert x[5] == pytest.approx(r_ss, rel=1e-6)
    assert x[3] == 0.0 and x[4] == 0.0  # no surge or sway appears from pure yaw


def test_spinning_hull_carried_by_current_keeps_ground_velocity_equal_to_current():
    # nu_r = [0, 0, r0] and tau_r = d33 r0 make nu_r constant; only nu_c' moves nu
    p = _vessel("thesis-3.1")
    model = UsvModel(p)
    r0, speed, gamma = 0.5, 0.3, math.radians(30.0)
    current = np.array([speed * math.cos(gamma), speed * math.sin(gamma)])
    u_c, v_c = ned_to_body(0.0, *current)
    x = np.array([0.0, 0.0, 0.0, u_c, v_c, r0])
    t_end, n = 20.0, 4000
    x = _simulate(model, x, [0.0, 0.0, p.d33 * r0], current, t_end / n, n)
    assert x[2] == pytest.approx(r0 * t_end, rel=1e-12)
    assert body_to_ned(x[2], x[3], x[4]) == pytest.approx(tuple(current), abs=1e-9)
    assert x[:2] == pytest.approx(current * t_end, abs=1e-8)


@pytest.mark.parametrize("vessel", VESSELS)
def test_kinetic_energy_never_increases_and_drops_by_the_damping_work(vessel):
    # tau = 0, still water: dE/dt = -(d11 u^2 + d22 v^2 + d33 r^2) since C is skew
    p = _vessel(vessel)
    model = UsvModel(p)
    dt, n = 0.01, 3000
    x = np.array([0.0, 0.0, 0.0, 1.0, 0.5, 0.8])
    energy = np.empty(n + 1)
    power = np.empty(n + 1)
    for k in range(n + 1):
        u, v, r = x[3:]
        energy[k] = 0.5 * (p.m11 * u * u + p.m22 * v * v + p.m33 * r * r)
        power[k] = p.d11 * u * u + p.d22 * v * v + p.d33 * r * r
        if k < n:
            x = model.step(x, [0.0, 0.0, 0.0], None, dt)
    assert np.all(np.diff(energy) <= 0.0)
    assert model.kinetic_energy(x) == pytest.approx(energy[-1], rel=1e-15)
    # Simpson's rule over the even number of steps
    dissipated = dt / 3.0 * (power[0] + 4.0 * power[1:-1:2].sum() + 2.0 * power[2:-1:2].sum() + power[-1])
    assert energy[0] - energy[-1] == pytest.approx(dissipated, rel=1e-6)


def test_matrices_and_shape_errors():
    p = _vessel("thesis-3.2")
    model = UsvModel(p)
    assert np.array_equal(model.mass_matrix, np.diag([25.8, 33.8, 2.76]))
    assert np.array_equal(model.damping_matrix, np.diag([12.0, 17.0, 0.5]))
    with pytest.raises(ValueError, match="state"):
        model.derivatives(np.zeros(5), np.zeros(3), None)
    with pytest.raises(ValueError, match="tau"):
        model.derivatives(np.zeros(6), np.zeros(2), None)
    with pytest.raises(ValueError, match="current_ne"):
        model.derivatives(np.zeros(6), np.zeros(3), np.zeros(3))
