"""Ground contact of the quadrotor model: no penetration, Coulomb friction, the landed state.

The numbers are Newton's: on a drag-free airframe (K_1..K_6 = 0, so the only forces are the
thrust, the weight, an external force and the ground) every motion below has a constant
acceleration, which RK4 and the contact's trapezoidal position step integrate exactly.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_airframe
from uvpilot.models.ground_contact import GroundContact, GroundContactParams
from uvpilot.models.integrators import rk4_step
from uvpilot.models.quadrotor import (
    ForceDisturbance, QuadrotorSim, derivatives, hover_state, wrench_from_thrust,
)

P = dataclasses.replace(load_airframe("thesis-4.1"), drag_translational_ns_m=(0.0, 0.0, 0.0),
                        drag_rotational_nms_rad=(0.0, 0.0, 0.0))
G = P.gravity_mps2
M = P.mass_kg
MU_S, MU_K = P.ground.static_friction, P.ground.kinetic_friction
DT = 0.01


def _sim(state=None, pwm=0.0, **kw) -> QuadrotorSim:
    sim = QuadrotorSim(P, **kw)
    sim.reset(hover_state() if state is None else state, pwm=pwm)
    return sim


def _fly(sim: QuadrotorSim, pwm, seconds: float) -> np.ndarray:
    """The states after each of the steps of ``seconds``."""
    return np.array([sim.step(np.broadcast_to(pwm, (4,)), DT) for _ in range(int(round(seconds / DT)))])


def test_at_rest_on_the_ground_with_zero_thrust_it_stays_and_the_ground_carries_the_weight():
    sim = _sim(pwm=0.0)
    states = _fly(sim, 0.0, 2.0)
    np.testing.assert_array_equal(states, 0.0)
    assert sim.landed() and not sim.crashed()
    assert sim.ground.normal_force_n == pytest.approx(M * G, rel=1e-12)  # N = m g = 13.734 N


def test_dropped_from_1_m_it_hits_at_sqrt_2_over_g_and_stays():
    sim = _sim(hover_state(0.0, 0.0, 1.0), pwm=0.0)
    states = _fly(sim, 0.0, 1.0)
    t = DT * np.arange(1, len(states) + 1)
    z = states[:, 2]
    assert z.min() == 0.0  # never below the ground
    t_hit = t[np.argmax(z == 0.0)]
    # z = 1 - g t^2 / 2 reaches 0 at sqrt(2 / g) = 0.4515 s, inside the step that ends at 0.46 s
    assert t_hit - DT < math.sqrt(2.0 / G) <= t_hit
    assert t_hit == pytest.approx(0.46)
    after = t >= t_hit
    np.testing.assert_array_equal(states[after][:, 2], 0.0)
    np.testing.assert_array_equal(states[after][:, 6:12], 0.0)
    # the impact speed is g t_hit = 4.51 m/s at the end of the step: far above the 0.5 m/s crash speed
    assert sim.ground.impact_speed_mps == pytest.approx(G * 0.46, rel=1e-12)
    assert sim.crashed() and sim.landed()


def test_a_touchdown_slower_than_the_crash_speed_lands():
    # released 1 cm up: it meets the ground at about sqrt(2 g 0.01) = 0.44 m/s (0.49 m/s at the end of the step)
    sim = _sim(hover_state(0.0, 0.0, 0.01), pwm=0.0)
    _fly(sim, 0.0, 0.2)
    assert sim.state[2] == 0.0 and sim.landed() and not sim.crashed()
    assert 0.44 < sim.ground.impact_speed_mps < 0.5


def test_thrust_equal_to_the_weight_on_the_ground_keeps_it_there():
    sim = _sim(pwm=P.hover_pwm)  # each motor m g / 4: the thrust is the weight
    states = _fly(sim, P.hover_pwm, 2.0)
    np.testing.assert_array_equal(states, 0.0)
    assert sim.landed()
    assert sim.ground.normal_force_n == pytest.approx(0.0, abs=1e-9 * M * G)


def test_thrust_above_the_weight_lifts_it_at_t_minus_mg_over_m_from_the_first_step():
    pwm = 1.2 * P.hover_pwm  # T = 1.2 m g, motors steady at it from the start
    sim = _sim(pwm=pwm)
    a = (4 * P.motor_gain_n * pwm - M * G) / M  # (T - m g) / m = 0.2 g = 1.962 m/s^2
    s1 = sim.step(np.full(4, pwm), DT)
    assert s1[8] == pytest.approx(a * DT, rel=1e-9)
    assert s1[2] == pytest.approx(0.5 * a * DT ** 2, rel=1e-9)
    assert not sim.ground.in_contact
    states = _fly(sim, pwm, 0.99)
    assert states[-1][2] == pytest.approx(0.5 * a * 1.0 ** 2, rel=1e-9)


@pytest.mark.parametrize("fraction", [0.5, 0.99])
def test_a_horizontal_force_below_mu_s_m_g_does_not_move_it(fraction):
    f = fraction * MU_S * M * G  # below the static limit 0.7 x 13.734 = 9.61 N
    sim = _sim(pwm=0.0, disturbances=[ForceDisturbance(0.0, 10.0, (f, 0.0, 0.0))])
    states = _fly(sim, 0.0, 1.0)
    np.testing.assert_array_equal(states, 0.0)
    assert sim.landed()


def test_a_horizontal_force_above_mu_s_m_g_accelerates_it_at_f_minus_mu_k_m_g_over_m():
    f = 1.2 * MU_S * M * G  # 11.54 N, along north-west (both axes)
    fx, fy = f * math.cos(math.pi / 4), f * math.sin(math.pi / 4)
    sim = _sim(pwm=0.0, disturbances=[ForceDisturbance(0.0, 10.0, (fx, fy, 0.0))])
    a = (f - MU_K * M * G) / M  # kinetic friction from the first step: (11.54 - 6.87) / 1.4 = 3.33 m/s^2
    states = _fly(sim, 0.0, 1.0)
    speed = np.hypot(states[:, 6], states[:, 7])
    t = DT * np.arange(1, len(states) + 1)
    np.testing.assert_allclose(speed, a * t, rtol=1e-9)
    np.testing.assert_allclose(np.hypot(states[:, 0], states[:, 1]), 0.5 * a * t ** 2, rtol=1e-9)
    np.testing.assert_array_equal(states[:, 2], 0.0)
    assert sim.ground.in_contact and not sim.landed()


def test_a_slide_stops_after_v_over_mu_k_g_and_is_landed():
    v0 = 1.0
    s0 = hover_state()
    s0[6] = v0
    sim = _sim(s0, pwm=0.0)
    states = _fly(sim, 0.0, 0.5)
    t_stop = v0 / (MU_K * G)  # 0.204 s, over v0^2 / (2 mu_k g) = 0.102 m
    t = DT * np.arange(1, len(states) + 1)
    stopped = states[:, 6] == 0.0
    assert t[np.argmax(stopped)] == pytest.approx(t_stop, abs=DT)
    assert np.all(stopped[t >= t_stop + DT]) and np.all(states[:, 6] >= 0.0)  # stops, never reverses
    assert states[-1][0] == pytest.approx(v0 ** 2 / (2 * MU_K * G), abs=v0 * DT)
    assert sim.landed()


def test_landed_the_gear_holds_it_level_against_torques():
    # thrust below the weight with a strong roll torque (left motors at 0.02, right at 0): no roll on the ground
    pwm = np.array([0.005, 0.005, 0.02, 0.0])
    sim = _sim(pwm=pwm)
    states = _fly(sim, pwm, 1.0)
    np.testing.assert_array_equal(states[:, 3:6], 0.0)
    np.testing.assert_array_equal(states[:, 9:12], 0.0)
    assert sim.landed()


def test_in_the_air_the_step_is_the_free_rk4_step_bit_for_bit():
    s0 = hover_state(0.0, 0.0, 2.0)
    s0[3], s0[6], s0[8] = 0.05, 0.3, -0.2
    sim = _sim(s0, pwm=P.hover_pwm)
    wrench = wrench_from_thrust(P, sim.motors.thrust_n)
    expected = rk4_step(lambda x: derivatives(P, x, wrench), s0, DT)
    np.testing.assert_array_equal(sim.step(np.full(4, P.hover_pwm), DT), expected)


def test_refuses_a_start_below_the_ground_and_bad_parameters():
    with pytest.raises(ValueError, match="at or above the ground"):
        _sim(hover_state(0.0, 0.0, -0.01))
    with pytest.raises(ValueError, match="kinetic_friction"):
        GroundContactParams(static_friction=0.4, kinetic_friction=0.5)
    with pytest.raises(ValueError, match="crash_speed_mps"):
        GroundContactParams(crash_speed_mps=0.0)
    with pytest.raises(ValueError, match="at or above the ground"):
        GroundContact(GroundContactParams(), G).reset(np.array([0, 0, math.nan] + [0.0] * 9))
