"""Waypoint switching: along-track criterion (37)-(39) and the circle of acceptance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.guidance.params import SwitchingParams
from uvpilot.guidance.switching import along_track_angle, along_track_distance, should_switch

A = np.array([0.0, 0.0])
B = np.array([10.0, 0.0])  # a 10 m leg due north
ALONG = SwitchingParams(kind="along_track", switch_distance_m=2.0)
CIRCLE = SwitchingParams(kind="circle", acceptance_radius_m=3.0)


@pytest.mark.parametrize(
    ("p", "theta_deg", "r_k"),
    [
        # R_A = (9, 5): theta = atan(5 / 9) = 29.0546 deg, R_k = sqrt(106) cos(theta) = 9
        ((9.0, 5.0), math.degrees(math.atan2(5.0, 9.0)), 9.0),
        ((4.0, -3.0), math.degrees(math.atan2(3.0, 4.0)), 4.0),  # 36.87 deg, |R_A| = 5
        ((-3.0, 1.0), 180.0 - math.degrees(math.atan2(1.0, 3.0)), -3.0),  # behind the start
        ((0.0, 7.0), 90.0, 0.0),  # abeam the start
        ((12.0, 0.0), 0.0, 12.0),  # past the end
    ],
)
def test_along_track_geometry_by_hand(p: tuple, theta_deg: float, r_k: float) -> None:
    p_ne = np.array(p)
    assert math.degrees(along_track_angle(p_ne, A, B)) == pytest.approx(theta_deg, abs=1e-9)
    assert along_track_distance(p_ne, A, B) == pytest.approx(r_k, abs=1e-12)


def test_along_track_on_a_45_degree_leg() -> None:
    # R_B = (10, 10), |R_B| = 14.142136; p = (6, 8): R_A . R_B / |R_B| = 140 / 14.142136 = 9.899495
    b = np.array([10.0, 10.0])
    assert along_track_distance(np.array([6.0, 8.0]), A, b) == pytest.approx(140.0 / math.sqrt(200.0), abs=1e-12)
    # R_B - R_k = 4.2426 > 2: keep the leg; at (8.5, 8.5) R_k = 12.0208, R_B - R_k = 2.1213 > 2
    assert not should_switch(ALONG, np.array([6.0, 8.0]), A, b)
    assert not should_switch(ALONG, np.array([8.5, 8.5]), A, b)
    # at (8.6, 8.6): R_B - R_k = sqrt(2) * 1.4 = 1.98 <= 2: switch
    assert should_switch(ALONG, np.array([8.6, 8.6]), A, b)


@pytest.mark.parametrize(("north", "switch"), [(7.9, False), (7.99, False), (8.0, True), (8.1, True)])
def test_along_track_switches_at_r_s_before_the_waypoint(north: float, switch: bool) -> None:
    # (37): R_B - R_k <= R_s with R_B = 10, R_s = 2: from R_k = 8 on
    assert should_switch(ALONG, np.array([north, 0.0]), A, B) is switch


@pytest.mark.parametrize("p", [(9.0, 5.0), (10.0, 5.0), (12.0, 5.0)])
def test_passing_beside_the_waypoint_switches_along_track_but_misses_the_circle(p: tuple) -> None:
    # 5 m east of the line: |p - B| >= 5 > 3 m never enters the circle, R_k >= 9 switches (37)
    p_ne = np.array(p)
    assert should_switch(ALONG, p_ne, A, B)
    assert np.hypot(*(p_ne - B)) > CIRCLE.acceptance_radius_m
    assert not should_switch(CIRCLE, p_ne, A, B)


def test_behind_the_start_never_switches() -> None:
    p = np.array([-3.0, 1.0])  # R_k = -3, R_B - R_k = 13 > 2
    assert not should_switch(ALONG, p, A, B)
    assert not should_switch(CIRCLE, p, A, B)


@pytest.mark.parametrize(("p", "switch"), [((8.0, 2.0), True), ((7.0, 0.0), True), ((7.0, 0.5), False)])
def test_circle_of_acceptance_by_hand(p: tuple, switch: bool) -> None:
    # |(8, 2) - (10, 0)| = sqrt(8) = 2.83 <= 3; |(7, 0.5) - B| = sqrt(9.25) = 3.04 > 3
    assert should_switch(CIRCLE, np.array(p), A, B) is switch


def test_radius_override_replaces_the_default() -> None:
    p = np.array([5.5, 0.0])  # R_B - R_k = 4.5; |p - B| = 4.5
    assert not should_switch(ALONG, p, A, B)
    assert should_switch(ALONG, p, A, B, radius_override=5.0)
    assert not should_switch(ALONG, p, A, B, radius_override=4.0)
    assert not should_switch(CIRCLE, p, A, B)
    assert should_switch(CIRCLE, p, A, B, radius_override=4.5)
    with pytest.raises(ValueError):
        should_switch(ALONG, p, A, B, radius_override=0.0)


def test_degenerate_cases() -> None:
    # vehicle exactly on wp_k: theta of (38) is undefined; R_k = |R_A| cos(theta) = 0
    assert along_track_angle(A, A, B) == 0.0
    assert along_track_distance(A, A, B) == 0.0
    assert not should_switch(ALONG, A, A, B)
    # zero-length leg: nothing left to fly
    assert along_track_distance(np.array([3.0, 4.0]), A, A) == 0.0
    assert should_switch(ALONG, np.array([3.0, 4.0]), A, A)
    assert should_switch(CIRCLE, np.array([30.0, 40.0]), A, A)
    # vehicle on wp_k1
    assert along_track_distance(B, A, B) == pytest.approx(10.0, abs=1e-15)


def test_cosine_rounding_is_clamped() -> None:
    # collinear far out: the cosine rounds to 1 + ulp without the clamp
    b = np.array([0.4116305363741328, 1.0425133694426776])
    p = 2831968.0862266254 * b
    assert float(p @ b) / (math.hypot(*p) * math.hypot(*b)) > 1.0  # acos would raise on this
    assert along_track_angle(p, A, b) == 0.0
    assert along_track_distance(p, A, b) == pytest.approx(math.hypot(*p), rel=1e-12)


def test_bad_positions_are_refused() -> None:
    with pytest.raises(ValueError, match="p_ne"):
        along_track_distance(np.array([1.0, 2.0, 3.0]), A, B)
    with pytest.raises(ValueError, match="wp_k1"):
        should_switch(ALONG, A, A, np.array([np.inf, 0.0]))
