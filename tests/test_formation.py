"""Formation outer loop: (229)-(231') geometry, the PI law (240') and the impedance avoidance (242)-(245).

Numbers are hand-computed or follow from the equations' own physics (a finite difference of
(230') along exact unicycle arcs, the closed-form step response of 1/Phi, the critically
damped error response the PI law is designed to give).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.formation.impedance import (
    CollisionAvoidance, ImpedanceFilter, ImpedanceParams, Obstacle, closest_by_side, repulsive_force,
)
from uvpilot.formation.leader_follower import FormationPiLaw, FormationPiParams
from uvpilot.formation.leader_frame import (
    UnicycleState, control_point_offset, input_matrix, input_matrix_inverse, offset_rates, unicycle_rates,
)
from uvpilot.formation.semi_rigid import SemiRigidFormation


def _arc(s: UnicycleState, t_s: float) -> UnicycleState:
    """The exact solution of (229) for constant speed and turn rate."""
    v, w, psi = s.speed_mps, s.turn_rate_rad_s, s.heading_rad
    if w == 0.0:
        return UnicycleState(s.north_m + v * t_s * math.cos(psi), s.east_m + v * t_s * math.sin(psi), psi, v, w)
    return UnicycleState(s.north_m + v / w * (math.sin(psi + w * t_s) - math.sin(psi)),
                         s.east_m - v / w * (math.cos(psi + w * t_s) - math.cos(psi)), psi + w * t_s, v, w)


def _with(s: UnicycleState, v: float, w: float) -> UnicycleState:
    return UnicycleState(s.north_m, s.east_m, s.heading_rad, v, w)


# ---------------------------------------------------------------- geometry


def test_the_thesis_start_of_f1_is_its_desired_offset() -> None:
    """F1 at (-100, -100) behind a leader at the origin heading north: 100 m behind, 100 m to its left."""
    leader = UnicycleState(0.0, 0.0, 0.0)
    f1 = UnicycleState(-100.0, -100.0, 0.0)
    assert control_point_offset(f1, leader, 0.0) == pytest.approx((-100.0, -100.0), abs=1e-12)
    # the control point, D = 10 m ahead on the same heading, is 10 m further forward
    assert control_point_offset(f1, leader, 10.0) == pytest.approx((-90.0, -100.0), abs=1e-12)


def test_offsets_are_in_the_leaders_frame_with_lateral_positive_to_the_right() -> None:
    east_leader = UnicycleState(0.0, 0.0, math.pi / 2)        # heading east
    behind = UnicycleState(0.0, -100.0, math.pi / 2)           # 100 m west of it
    assert control_point_offset(behind, east_leader, 0.0) == pytest.approx((-100.0, 0.0), abs=1e-12)
    south_of_it = UnicycleState(-30.0, 0.0, math.pi / 2)      # on the leader's right when it heads east
    assert control_point_offset(south_of_it, east_leader, 0.0) == pytest.approx((0.0, 30.0), abs=1e-12)
    # a follower turned 90 deg right of the leader: its control point sits D to the right
    turned = UnicycleState(0.0, 0.0, math.pi)
    assert control_point_offset(turned, east_leader, 10.0) == pytest.approx((0.0, 10.0), abs=1e-12)


def test_unicycle_rates_are_229() -> None:
    assert unicycle_rates(UnicycleState(0.0, 0.0, math.radians(30), 10.0, 0.1)) == pytest.approx(
        (10.0 * math.cos(math.radians(30)), 5.0, 0.1), abs=1e-12)


@pytest.mark.parametrize("e_deg, w_leader, w_follower", [(0.0, 0.0, 0.0), (30.0, 0.02, -0.05),
                                                         (-120.0, -0.01, 0.3), (179.0, 0.05, 0.0)])
def test_offset_rates_231_equal_the_derivative_of_230_along_the_arcs(e_deg: float, w_leader: float,
                                                                      w_follower: float) -> None:
    leader = UnicycleState(12.0, -7.0, math.radians(40.0), 10.0, w_leader)
    follower = UnicycleState(-80.0, -95.0, math.radians(40.0 + e_deg), 8.5, w_follower)
    D, h = 10.0, 1e-4
    ahead = control_point_offset(_arc(follower, h), _arc(leader, h), D)
    back = control_point_offset(_arc(follower, -h), _arc(leader, -h), D)
    numeric = ((ahead[0] - back[0]) / (2 * h), (ahead[1] - back[1]) / (2 * h))
    # central difference: truncation ~ h^2 |d'''| ~ 1e-8 m/s, far below the tolerance
    assert offset_rates(follower, leader, D) == pytest.approx(numeric, abs=1e-6)


@pytest.mark.parametrize("e_deg", [0.0, 45.0, 90.0, 180.0, -135.0])
def test_the_inverse_is_exact_and_nonsingular_at_zero_heading_error(e_deg: float) -> None:
    e = math.radians(e_deg)
    M = np.array(input_matrix(e, 10.0))
    Minv = np.array(input_matrix_inverse(e, 10.0))
    assert np.linalg.det(M) == pytest.approx(10.0, rel=1e-12)
    assert Minv @ M == pytest.approx(np.eye(2), abs=1e-14)
    with pytest.raises(ValueError, match="control point"):
        input_matrix_inverse(e, 0.0)


# ---------------------------------------------------------------- the PI law (240')


def _params(**kw: float) -> FormationPiParams:
    base = dict(forward_offset_m=-100.0, lateral_offset_m=-100.0, leader_speed_mps=10.0, spacing_m=100.0,
                d_min_m=50.0, heading_bandwidth_rad_s=10.0, min_speed_mps=0.0, max_speed_mps=40.0, max_turn_rate_rad_s=2.0)
    base.update(kw)
    return FormationPiParams.from_spacing(**base)  # type: ignore[arg-type]


def test_the_gain_rule_gives_a_critically_damped_pair_at_the_spacing_frequency() -> None:
    p = _params()
    w = 10.0 / 100.0
    assert (p.k_1p, p.k_1i, p.k_2p, p.k_2i, p.control_point_m) == pytest.approx((2 * w, w * w, 2 * w, w * w, 10.0))


def test_the_control_point_is_far_enough_for_the_inner_loop_to_follow_its_zero_dynamics() -> None:
    """D = max(d_min / 5, 3 v / omega_h): a 1 rad/s heading loop at 10 m/s needs D = 30 m (rate v / D = 1/3)."""
    assert _params(heading_bandwidth_rad_s=1.0).control_point_m == pytest.approx(30.0)
    assert _params(heading_bandwidth_rad_s=10.0).control_point_m == pytest.approx(10.0)   # d_min / 5 governs


def test_a_forward_error_on_a_straight_leader_slows_the_follower_by_k_p_times_it() -> None:
    """e_psi = 0, leader straight at 10 m/s, the follower 5 m too far forward: v* = 10 - 0.2 * 5 = 9."""
    law = FormationPiLaw(_params())
    leader = UnicycleState(0.0, 0.0, 0.0, 10.0, 0.0)
    follower = UnicycleState(-95.0, -100.0, 0.0, 10.0, 0.0)
    cmd, diag = law.step(0.01, follower, leader)
    assert diag["e_f_m"] == pytest.approx(5.0) and diag["e_l_m"] == pytest.approx(0.0, abs=1e-12)
    assert cmd.speed_mps == pytest.approx(9.0, abs=1e-12)
    assert cmd.turn_rate_rad_s == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("e_deg", [0.0, 25.0, -70.0, 160.0])
def test_the_law_makes_each_error_rate_minus_k_p_times_the_error(e_deg: float) -> None:
    """With zero integrals, (231') under (240') gives e' = -k_P e in both channels, whatever e_psi."""
    p = _params()
    law = FormationPiLaw(p)
    leader = UnicycleState(3.0, 4.0, math.radians(10.0), 10.0, math.radians(0.5))
    follower = UnicycleState(-120.0, -70.0, math.radians(10.0 + e_deg), 10.0, 0.0)
    v, w = law.unlimited(follower, leader)
    e_f, e_l = law.errors(follower, leader)
    rates = offset_rates(_with(follower, v, w), leader, p.control_point_m)
    assert rates == pytest.approx((-p.k_1p * e_f, -p.k_2p * e_l), abs=1e-9)


def test_the_errors_decay_as_the_designed_critically_damped_pair_behind_a_turning_leader() -> None:
    """e(t) = e0 (1 - w t) exp(-w t) for e'' + 2 w e' + w^2 e = 0, e'(0) = -2 w e0 (integral 0 at start)."""
    p = _params()
    law = FormationPiLaw(p)
    dt = 0.01
    leader = UnicycleState(0.0, 0.0, 0.0, 10.0, math.radians(0.5))   # the thesis's v_L, w_L
    follower = UnicycleState(-100.0 + 4.0, -100.0 - 3.0, 0.0, 10.0, 0.0)  # 4 m too far forward, 3 m too far left
    e0_f, e0_l = law.errors(follower, leader)
    assert (e0_f, e0_l) == pytest.approx((4.0, -3.0), abs=1e-12)
    w = 0.1
    worst = 0.0
    for k in range(1, 12001):
        cmd, diag = law.step(dt, follower, leader)
        assert diag["limited"] == 0.0
        follower = _arc(_with(follower, cmd.speed_mps, cmd.turn_rate_rad_s), dt)
        leader = _arc(leader, dt)
        t = k * dt
        shape = (1 - w * t) * math.exp(-w * t)
        e_f, e_l = law.errors(follower, leader)
        worst = max(worst, abs(e_f - e0_f * shape), abs(e_l - e0_l * shape))
    # the command is held over each 10 ms step: the sampled loop departs from the continuous one by O(w dt)
    assert worst < 0.01 * 4.0
    # at 120 s the designed response is e0 (1 - 12) exp(-12) ~ -7e-5 e0: the formation is held
    assert abs(e_f) < 1e-3 and abs(e_l) < 1e-3


def test_the_integrators_stop_while_the_speed_is_limited() -> None:
    law = FormationPiLaw(_params(max_speed_mps=12.0))
    leader = UnicycleState(0.0, 0.0, 0.0, 10.0, 0.0)
    far_behind = UnicycleState(-300.0, -100.0, 0.0, 10.0, 0.0)
    for _ in range(100):
        cmd, diag = law.step(0.1, far_behind, leader)
    assert cmd.speed_mps == 12.0 and diag["limited"] == 1.0
    assert diag["int_e_f_ms"] == 0.0 and diag["int_e_l_ms"] == 0.0


def test_bad_gains_are_refused_with_the_field() -> None:
    with pytest.raises(ValueError, match="k_1p"):
        FormationPiParams(-100, -100, 0.0, 0.01, 0.2, 0.01, 10.0, 0.0, 20.0, 0.5)
    with pytest.raises(ValueError, match="min_speed_mps"):
        FormationPiParams(-100, -100, 0.2, 0.01, 0.2, 0.01, 10.0, 20.0, 20.0, 0.5)


# ---------------------------------------------------------------- impedance (242)-(245)


def test_the_force_is_242_calibrated_by_243_on_table_5_2() -> None:
    p = ImpedanceParams()
    assert p.c == pytest.approx(2.5 / 50.0 ** 2)
    assert repulsive_force(50.0, p) == pytest.approx(2.5)              # F_max at d_min, (243)
    assert repulsive_force(75.0, p) == pytest.approx(0.001 * 25.0 ** 2)  # 0.625
    assert repulsive_force(100.0, p) == 0.0 and repulsive_force(250.0, p) == 0.0
    assert repulsive_force(-3.0, p) == pytest.approx(0.001 * 100.0 ** 2)  # inside the disc: as at its edge


def test_one_over_phi_has_the_second_order_step_response_of_table_5_2() -> None:
    """K_I 0.1, K_D 0.2, K_E 1: w_n = sqrt(10), zeta = 0.2 / (2 sqrt(0.1)); overshoot exp(-zeta pi / sqrt(1 - zeta^2))."""
    f = ImpedanceFilter(ImpedanceParams())
    dt = 1e-3
    ys = [f.step(dt, 1.0) for _ in range(20000)]
    zeta = 0.2 / (2.0 * math.sqrt(0.1))
    wn = math.sqrt(10.0)
    peak = 1.0 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2))
    t_peak = math.pi / (wn * math.sqrt(1 - zeta ** 2))
    k = int(np.argmax(ys))
    assert max(ys) == pytest.approx(peak, abs=1e-5)
    assert (k + 1) * dt == pytest.approx(t_peak, abs=dt)
    # static gain 1 / K_E, reached within the envelope exp(-zeta w_n t) = exp(-20) ~ 2e-9 at t = 20 s
    assert ys[-1] == pytest.approx(1.0 / 1.0, abs=1e-8)


def test_a_first_order_and_a_static_impedance() -> None:
    f1 = ImpedanceFilter(ImpedanceParams(k_i=0.0, k_d=2.0, k_e=0.5))
    y = [f1.step(0.5, 1.0) for _ in range(2)]
    # 1 / (2 s + 0.5): y(t) = 2 (1 - exp(-t / 4)), exact under the hold
    assert y == pytest.approx([2 * (1 - math.exp(-0.125)), 2 * (1 - math.exp(-0.25))], rel=1e-12)
    f0 = ImpedanceFilter(ImpedanceParams(k_i=0.0, k_d=0.0, k_e=4.0))
    assert f0.step(0.1, 2.0) == 0.5
    with pytest.raises(ValueError, match="k_e"):
        ImpedanceParams(k_e=0.0)


def test_sides_are_by_the_bearing_relative_to_the_heading() -> None:
    own = UnicycleState(0.0, 0.0, math.pi / 2)       # heading east: south is on the right
    obstacles = [Obstacle(-60.0, 0.0, 5.0), Obstacle(80.0, 0.0), Obstacle(120.0, 30.0)]
    left, right = closest_by_side(own, obstacles)
    assert right == pytest.approx(55.0)
    assert left == pytest.approx(80.0)


def test_an_obstacle_on_the_right_turns_the_vehicle_left_and_settles_at_the_static_gains() -> None:
    """F_R = 0.625 held (an obstacle 75 m away on the right): w_v -> -0.625 deg/s, psi_cR -> 0.625 deg,
    v_v -> 0.625 sin(0.625 deg)."""
    ca = CollisionAvoidance()
    own = UnicycleState(0.0, 0.0, 0.0)
    ob = [Obstacle(0.0, 75.0)]
    for _ in range(3000):
        v_v, w_v, diag = ca.step(0.01, own, ob)
    assert diag["f_right"] == pytest.approx(0.625) and diag["f_left"] == 0.0
    assert w_v == pytest.approx(-math.radians(0.625), rel=1e-6)
    assert diag["psi_cr_rad"] == pytest.approx(math.radians(0.625), rel=1e-6)
    assert v_v == pytest.approx(0.625 * math.sin(math.radians(0.625)), rel=1e-5)
    ca.reset()
    _, w_left, _ = ca.step(0.01, own, [Obstacle(0.0, -75.0)])
    assert w_left > 0.0   # on the left: a right turn


def test_equal_obstacles_on_both_sides_cancel_in_the_turn_and_add_in_the_speed() -> None:
    ca = CollisionAvoidance()
    own = UnicycleState(0.0, 0.0, 0.0)
    for _ in range(500):
        v_v, w_v, _ = ca.step(0.01, own, [Obstacle(10.0, 60.0), Obstacle(10.0, -60.0)])
    assert w_v == 0.0
    assert v_v > 0.0


def test_semi_rigid_adds_the_corrections_and_keeps_the_limits() -> None:
    p = _params(max_turn_rate_rad_s=0.3)
    law = SemiRigidFormation(p)
    leader = UnicycleState(0.0, 0.0, 0.0, 10.0, 0.0)
    follower = UnicycleState(-100.0, -100.0, 0.0, 10.0, 0.0)   # on its desired offset: v* = 10, w* = 0
    cmd, diag = law.step(0.01, follower, leader, [])
    assert (cmd.speed_mps, cmd.turn_rate_rad_s) == pytest.approx((10.0, 0.0), abs=1e-12)
    for _ in range(2000):
        cmd, diag = law.step(0.01, follower, leader, [Obstacle(-100.0, -40.0)])   # 60 m to its right
    assert cmd.turn_rate_rad_s < 0.0
    assert cmd.turn_rate_rad_s == pytest.approx(diag["w_star_rad_s"] + diag["w_v_rad_s"], abs=1e-12)
    assert abs(cmd.turn_rate_rad_s) <= 0.3
