"""Heading and speed controllers and allocation, against hand computation and the Nomoto model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.allocation import allocate, commanded_positions
from uvpilot.control.angles import wrap_pi
from uvpilot.control.heading import HeadingController, heading_gains
from uvpilot.control.params import HeadingControlParams, SpeedControlParams
from uvpilot.control.speed import SpeedController
from uvpilot.models.signals import ActuatorCommand

M33, D33 = 0.403, 0.0564  # Table 3.1


def test_cascade_gains_by_hand():
    g = heading_gains(HeadingControlParams(omega_n_rad_s=1.0, zeta=0.9, integral_time_s=20.0), M33, D33)
    assert g.omega_r_rad_s == pytest.approx(1.8 - 0.0564 / 0.403)  # 2 zeta wn - d33/m33 = 1.660
    assert g.k_psi_per_s == pytest.approx(1.0 / 1.8)  # wn^2 / (2 zeta wn)
    assert g.ki == pytest.approx(0.403 / 20.0)


def test_inner_gain_never_negative_when_hull_damping_exceeds_the_design():
    g = heading_gains(HeadingControlParams(omega_n_rad_s=0.01, zeta=0.5), M33, D33)
    assert g.omega_r_rad_s == 0.0
    assert g.k_psi_per_s == pytest.approx(0.01**2 / (0.0564 / 0.403))


def test_yaw_rate_stays_within_its_limit_on_a_half_turn_and_the_heading_does_not_loop():
    r_max = math.radians(20.0)
    ctrl = HeadingController(HeadingControlParams(max_yaw_rate_rad_s=r_max), M33, D33, max_moment_nm=0.42)
    ctrl.reset(psi_d_rad=math.pi - 0.01)
    psi, r, dt = 0.0, 0.0, 0.01
    r_peak, psi_peak = 0.0, 0.0
    for _ in range(int(40 / dt)):
        tau, _ = ctrl.step(dt, wrap_pi(psi), r, math.pi - 0.01)
        r += dt * (tau - D33 * r) / M33
        psi += dt * r
        r_peak, psi_peak = max(r_peak, abs(r)), max(psi_peak, psi)
    # the reference is limited to r_max; the inner loop overshoots it by a few per cent at most
    assert r_peak <= 1.05 * r_max
    assert psi == pytest.approx(math.pi - 0.01, abs=1e-3)  # settled on the commanded heading
    assert psi_peak < math.pi + 0.2  # no loop: it never turned more than ~11 deg past


@pytest.mark.parametrize("psi_deg, psi_d_deg, expected_deg", [(179.0, -179.0, 2.0), (-170.0, 170.0, -20.0),
                                                             (10.0, 350.0, -20.0), (0.0, 90.0, 90.0)])
def test_heading_error_takes_the_short_way_round(psi_deg, psi_d_deg, expected_deg):
    ctrl = HeadingController(HeadingControlParams(), M33, D33, max_moment_nm=100.0)
    ctrl.reset(psi_d_rad=math.radians(psi_d_deg))
    _, diag = ctrl.step(0.02, math.radians(psi_deg), 0.0, math.radians(psi_d_deg))
    assert math.degrees(diag["heading_error_rad"]) == pytest.approx(expected_deg)


def test_a_jump_in_the_command_does_not_kick_the_feedforward():
    ctrl = HeadingController(HeadingControlParams(max_yaw_rate_rad_s=0.35), M33, D33, max_moment_nm=100.0)
    ctrl.reset(psi_d_rad=0.0)
    _, diag = ctrl.step(0.02, 0.0, 0.0, 1.0)  # psi_d jumps 1 rad in one sample (a waypoint switch)
    alpha = 1 - math.exp(-0.02 / 0.5)
    assert diag["yaw_rate_cmd_rad_s"] == pytest.approx(alpha * 0.35)  # not alpha * 50 rad/s


def _nomoto_step_response(ctrl: HeadingController, psi_d: float, t_end: float, dt: float = 0.01):
    psi, r = 0.0, 0.0
    out = []
    for k in range(int(t_end / dt)):
        tau, _ = ctrl.step(dt, psi, r, psi_d)
        r += dt * (tau - D33 * r) / M33  # m33 r' + d33 r = tau
        psi += dt * r
        out.append(psi)
    return np.array(out)


def test_closed_loop_on_nomoto_model_matches_the_placed_second_order_response():
    wn, zeta = 0.8, 0.7
    ctrl = HeadingController(HeadingControlParams(omega_n_rad_s=wn, zeta=zeta, yaw_rate_filter_s=0.5),
                             M33, D33, max_moment_nm=100.0)
    ctrl.reset(psi_d_rad=0.0)  # a set-point step, not a commanded turn: no derivative kick
    psi = _nomoto_step_response(ctrl, 0.2, 20.0)
    overshoot = psi.max() / 0.2 - 1.0
    expected = math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))  # 4.6 % for zeta = 0.7
    # the filtered psi_d derivative of the step adds a small transient; 1.5 points of tolerance
    assert overshoot == pytest.approx(expected, abs=0.015)
    assert psi[-1] == pytest.approx(0.2, abs=1e-3)


def test_output_is_limited_and_flagged():
    ctrl = HeadingController(HeadingControlParams(), M33, D33, max_moment_nm=0.1)
    tau, diag = ctrl.step(0.02, 0.0, 0.0, 1.0)
    assert tau == pytest.approx(0.1)
    assert diag["heading_saturated"] == 1.0


def test_integral_does_not_wind_up_while_saturated():
    p = HeadingControlParams(omega_n_rad_s=1.0, zeta=0.9, integral_time_s=5.0)
    ctrl = HeadingController(p, M33, D33, max_moment_nm=0.05)
    ctrl.reset(psi_d_rad=1.0)
    for _ in range(500):  # 10 s held at +1 rad error, output pinned at the limit
        ctrl.step(0.02, 0.0, 0.0, 1.0)
    assert ctrl._integral == 0.0
    # an unsaturated error does integrate: e dt per step
    ctrl2 = HeadingController(p, M33, D33, max_moment_nm=100.0)
    ctrl2.reset(psi_d_rad=0.01)
    for _ in range(50):
        ctrl2.step(0.02, 0.0, 0.0, 0.01)
    assert ctrl2._integral == pytest.approx(50 * 0.02 * 0.01)


def test_yaw_rate_feedforward_is_the_filtered_derivative_of_the_command():
    T = 0.5
    ctrl = HeadingController(HeadingControlParams(yaw_rate_filter_s=T), M33, D33, max_moment_nm=100.0)
    ctrl.reset(psi_d_rad=0.0)
    rate, dt = 0.1, 0.01
    for k in range(1, int(T / dt) + 1):  # a ramp of 0.1 rad/s for one time constant
        _, diag = ctrl.step(dt, rate * k * dt, 0.0, rate * k * dt)
    assert diag["yaw_rate_cmd_rad_s"] == pytest.approx(rate * (1 - math.exp(-1.0)), rel=1e-6)


def test_speed_controller_reaches_the_set_speed_on_the_surge_model():
    m11, d11 = 1.956, 2.436
    # Ti = 3 s: the slow closed-loop root of m11 s^2 + (d11 + kp) s + ki is -0.16/s; 60 s is ~10 time constants
    ctrl = SpeedController(SpeedControlParams(bandwidth_rad_s=1.0, integral_time_s=3.0), m11, d11, -3.0, 8.0)
    u, dt = 0.0, 0.01
    for _ in range(int(60 / dt)):
        tau, _ = ctrl.step(dt, u, 1.5)
        u += dt * (tau - d11 * u) / m11
    assert u == pytest.approx(1.5, abs=1e-3)
    # feed-forward alone holds the speed: at u = u_d with no integral the demand is d11 u_d = 3.654 N
    fresh = SpeedController(SpeedControlParams(), m11, d11, -3.0, 8.0)
    tau, _ = fresh.step(dt, 1.5, 1.5)
    assert tau == pytest.approx(2.436 * 1.5)


def test_speed_controller_respects_asymmetric_thrust_limits():
    ctrl = SpeedController(SpeedControlParams(), 1.956, 2.436, -3.0, 8.0)
    assert ctrl.step(0.02, 0.0, 10.0)[0] == 8.0
    assert ctrl.step(0.02, 0.0, -10.0)[0] == -3.0


def test_allocation_round_trip_and_normalisation():
    v = load_vessel("thesis-3.1")  # steering: +-6 N x 0.07 m; propulsion [-3, 8] N
    cmd = allocate(v, tau_u_n=4.0, tau_r_nm=0.21)
    assert cmd.throttle == pytest.approx(0.5)
    assert cmd.steering == pytest.approx(0.5)  # 0.21 / 0.07 = 3 N of 6 N
    steer, thrust = commanded_positions(v, cmd)
    assert steer == pytest.approx(3.0) and thrust == pytest.approx(4.0)
    astern = allocate(v, tau_u_n=-1.5, tau_r_nm=0.0)
    assert astern.throttle == pytest.approx(-0.5)  # normalised by the astern limit, 3 N
    assert allocate(v, 100.0, -100.0) == ActuatorCommand(-1.0, 1.0)
    assert ActuatorCommand(math.nan, 2.0).clamped() == ActuatorCommand(0.0, 1.0)
