"""The quadrotor's carrot reference (uvpilot.guidance.quad_reference), checked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.guidance.quad_reference import QuadReference, QuadReferenceParams, QuadRoute
from uvpilot.guidance.route import Route


def route(points, kinds=None, speed=1.0, hover=(), radii=None):
    pts = np.array(points, dtype=float)
    n = len(pts)
    return QuadRoute(pts, tuple(kinds or ("waypoint",) * n), (speed,) * n, tuple(radii or (None,) * n),
                     tuple(range(n)), tuple(hover))


def test_carrot_moves_at_the_leg_speed_along_two_legs_and_turns_at_the_corner():
    # lookahead 5 m never binds: the vehicle is fed the previous carrot, 0.5 m behind
    ref = QuadReference(QuadReferenceParams(lookahead_m=5.0, acceptance_radius_m=0.3))
    ref.reset(route([[10, 0, 2], [10, 10, 2]]), np.array([0.0, 0.0, 2.0]))
    pos = np.array([0.0, 0.0, 2.0])
    outs = []
    for _ in range(22):
        q = ref.step(0.5, pos)
        outs.append(q)
        pos = q.reference_neu.copy()
    # v dt = 0.5 m per step: after k steps the carrot is at 0.5 k north
    np.testing.assert_allclose(outs[0].reference_neu, [0.5, 0.0, 2.0])
    np.testing.assert_allclose(outs[9].reference_neu, [5.0, 0.0, 2.0])
    np.testing.assert_allclose(outs[19].reference_neu, [10.0, 0.0, 2.0])
    # step 20: the vehicle is 0.5 m short (outside 0.3 m): not reached yet
    assert outs[19].guidance.reached == () and outs[19].guidance.target_index == 0
    # step 21: the vehicle is at the corner: reached, next leg east
    assert outs[20].guidance.reached == (0,) and outs[20].guidance.target_index == 1
    np.testing.assert_allclose(outs[20].reference_neu, [10.0, 0.0, 2.0])
    np.testing.assert_allclose(outs[21].reference_neu, [10.0, 0.5, 2.0])
    g = outs[21].guidance
    assert g.path_angle_rad == pytest.approx(math.pi / 2)  # the second leg heads east
    assert g.speed_cmd_mps == 1.0 and g.wp_dist_m == pytest.approx(10.0)
    assert not g.finished


def test_lead_is_limited_to_the_lookahead():
    ref = QuadReference(QuadReferenceParams(lookahead_m=1.0))
    ref.reset(route([[10, 0, 2]], speed=1.0), np.array([0.0, 0.0, 2.0]))
    still = np.array([0.0, 0.0, 2.0])
    for _ in range(30):
        q = ref.step(0.1, still)
    # 0.1 m per step, stopped after 10 steps at 1 m ahead of a vehicle that does not move
    np.testing.assert_allclose(q.reference_neu, [1.0, 0.0, 2.0], atol=1e-12)
    assert q.guidance.lookahead_m == pytest.approx(1.0)
    # the vehicle at (3, 0.6): p = 3, h^2 = 0.36, so s <= 3 + sqrt(1 - 0.36) = 3.8 even at 100 m/s
    fast = QuadReference(QuadReferenceParams(lookahead_m=1.0))
    fast.reset(route([[10, 0, 2]], speed=100.0), np.array([0.0, 0.0, 2.0]))
    q = fast.step(0.1, np.array([3.0, 0.6, 2.0]))
    np.testing.assert_allclose(q.reference_neu, [3.8, 0.0, 2.0], atol=1e-12)
    assert q.guidance.lookahead_m == pytest.approx(1.0)
    # off the line by 1.5 m > lookahead: the carrot waits
    q = fast.step(0.1, np.array([5.0, 1.5, 2.0]))
    np.testing.assert_allclose(q.reference_neu, [3.8, 0.0, 2.0], atol=1e-12)
    # behind the carrot: it never moves back
    q = fast.step(0.1, np.array([0.0, 0.0, 2.0]))
    np.testing.assert_allclose(q.reference_neu, [3.8, 0.0, 2.0], atol=1e-12)
    assert q.guidance.xtrack_m == pytest.approx(0.0)


def test_lead_limited_s_is_the_largest_arc_within_the_lookahead():
    ref = QuadReference(QuadReferenceParams(lookahead_m=2.0))
    a, u = np.zeros(3), np.array([0.0, 1.0, 0.0])
    # vehicle at (1.2, 4, 0): p = 4, h^2 = 1.44, s_max = 4 + sqrt(4 - 1.44) = 5.6
    assert ref.lead_limited_s(a, u, 0.0, 10.0, np.array([1.2, 4.0, 0.0])) == pytest.approx(5.6)
    assert ref.lead_limited_s(a, u, 0.0, 5.0, np.array([1.2, 4.0, 0.0])) == pytest.approx(5.0)


def test_takeoff_climbs_vertically_where_the_vehicle_is_at_the_vertical_speed():
    ref = QuadReference(QuadReferenceParams(lookahead_m=5.0, vertical_speed_mps=0.5))
    r = route([[math.nan, math.nan, 2.0], [13, 4, 2]], kinds=("takeoff", "waypoint"), speed=1.0)
    start = np.array([3.0, 4.0, 0.0])
    ref.reset(r, start)
    np.testing.assert_array_equal(ref.points_neu, [[3, 4, 2], [13, 4, 2]])
    for _ in range(10):
        q = ref.step(0.1, start)
    np.testing.assert_allclose(q.reference_neu, [3.0, 4.0, 0.5])  # 10 x 0.05 m
    assert q.guidance.speed_cmd_mps == 0.5
    # xtrack on a vertical leg: horizontal distance from the climb line, here 0.3-0.4-0.5
    q = ref.step(0.1, np.array([3.3, 4.4, 0.5]))
    assert q.guidance.xtrack_m == pytest.approx(0.5)
    assert q.vertical_error_m == pytest.approx(0.0)
    # a return-to-launch point takes the altitude of the point before it
    rtl = QuadRoute(np.array([[5, 5, 3.0], [0, 0, math.nan]]), ("waypoint", "rtl"), (1.0, 1.0), (None, None),
                    (0, 1), (), True)
    np.testing.assert_array_equal(rtl.resolve(np.zeros(3)), [[5, 5, 3], [0, 0, 3]])


def test_hover_time_counts_only_inside_the_acceptance_radius():
    ref = QuadReference(QuadReferenceParams(acceptance_radius_m=0.5))
    r = route([[0, 0, 2], [5, 0, 2]], hover=(2.0, 0.0))
    at = np.array([0.0, 0.0, 2.0])
    ref.reset(r, at)
    q = ref.step(0.1, at)
    assert q.guidance.reached == (0,) and q.guidance.keeping_station  # zero-length leg: arrived at once
    steps = 0
    out = np.array([0.0, 0.8, 2.0])
    for k in range(60):
        pos = out if 5 <= k < 10 else at  # 5 steps outside the radius: the clock pauses
        q = ref.step(0.1, pos)
        steps += 1
        if q.guidance.target_index == 1:
            break
    # 2 s / 0.1 s = 20 steps inside, plus the 5 outside
    assert steps == 25
    assert q.guidance.reached == ()
    assert not ref.step(0.1, at).guidance.keeping_station  # the next leg is being flown


def test_finished_hovers_at_the_last_point_and_reports_once():
    ref = QuadReference(QuadReferenceParams(acceptance_radius_m=0.5))
    ref.reset(route([[0.2, 0, 2]]), np.array([0.0, 0.0, 2.0]))
    q = ref.step(1.0, np.array([0.0, 0.0, 2.0]))
    assert q.guidance.reached == (0,) and q.guidance.finished
    q = ref.step(1.0, np.array([0.1, 0.0, 2.0]))
    assert q.guidance.reached == () and q.guidance.finished and q.guidance.keeping_station
    np.testing.assert_allclose(q.reference_neu, [0.2, 0.0, 2.0])


def test_xtrack_is_positive_right_of_the_leg_and_altitude_error_is_up_minus_leg():
    ref = QuadReference(QuadReferenceParams(lookahead_m=5.0))
    ref.reset(route([[10, 0, 2]]), np.array([0.0, 0.0, 2.0]))
    q = ref.step(0.1, np.array([4.0, 0.7, 1.6]))  # east of a northbound leg: starboard
    assert q.guidance.xtrack_m == pytest.approx(0.7)
    assert q.vertical_error_m == pytest.approx(-0.4)
    assert q.guidance.along_track_remaining_m == pytest.approx(6.0)


def test_route_from_a_2d_route_and_refusals():
    r = QuadRoute.from_route(Route.simple(np.array([[1.0, 2.0]]), 0.5), 3.0)
    np.testing.assert_array_equal(r.points_neu, [[1, 2, 3]])
    with pytest.raises(ValueError, match="takeoff"):
        QuadRoute(np.array([[1, 2, 3.0]]), ("takeoff",), (1.0,), (None,), (0,))
    with pytest.raises(ValueError, match="kind"):
        QuadRoute(np.array([[1, 2, 3.0]]), ("hop",), (1.0,), (None,), (0,))
    with pytest.raises(ValueError, match="lookahead_m"):
        QuadReferenceParams(lookahead_m=0.0)


def test_landing_descends_below_the_ground_and_counts_only_time_on_it():
    p = QuadReferenceParams(acceptance_radius_m=0.5, vertical_speed_mps=0.5, land_target_m=0.1,
                            landed_altitude_m=0.03, landed_s=1.0)
    ref = QuadReference(p)
    nan = math.nan
    r = QuadRoute(np.array([[nan, nan, nan]]), ("land",), (1.0,), (None,), (0,))
    assert r.lands
    ref.reset(r, np.array([2.0, 3.0, 1.0]))
    np.testing.assert_array_equal(ref.points_neu, [[2.0, 3.0, -0.1]])  # where it is, 0.1 m below ground
    q = ref.step(0.1, np.array([2.0, 3.0, 1.0]))
    np.testing.assert_allclose(q.reference_neu, [2.0, 3.0, 0.95])  # at the vertical speed
    assert q.guidance.speed_cmd_mps == 0.5
    for _ in range(30):
        q = ref.step(0.1, np.array([2.0, 3.0, 1.0]))
    np.testing.assert_allclose(q.reference_neu, [2.0, 3.0, -0.1])  # 1.1 m in 2.2 s, then it waits
    assert not q.guidance.finished  # the vehicle is still 1 m up
    on = np.array([2.1, 3.0, 0.0])
    steps = 0
    for k in range(30):
        q = ref.step(0.1, on if k != 4 else np.array([2.1, 3.0, 0.05]))  # one noisy frame above 3 cm
        steps += 1
        if q.guidance.finished:
            break
    assert steps == 11 and q.guidance.reached == (0,)  # 1 s = 10 steps on the ground, plus the one above
