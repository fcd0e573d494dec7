"""Paths: (14) path angle, (15) cross-track error, (18) projection, Hermite spline shape."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.guidance.path import HermitePath, Path, StraightPath, make_path

# thesis 3.1.4: start (0, 0) then WP1..WP4
THESIS_POINTS = np.array([(0.0, 0.0), (40.0, 24.0), (30.0, 90.0), (80.0, 100.0), (80.0, 170.0)])


def circle_points(radius_m: float, step_deg: float) -> np.ndarray:
    """Points on a circle about the origin, angle from north increasing clockwise (NED)."""
    th = np.radians(np.arange(0.0, 360.0 + step_deg / 2, step_deg))
    return np.c_[radius_m * np.cos(th), radius_m * np.sin(th)]


@pytest.mark.parametrize("cls", [StraightPath, HermitePath])
def test_both_kinds_satisfy_the_protocol(cls: type) -> None:
    path = cls(THESIS_POINTS)
    assert isinstance(path, Path)
    assert path.n_pieces == 4


# --- cross-track error (15) --------------------------------------------------------------

@pytest.mark.parametrize(
    ("p_ne", "rho", "eps"),
    [
        ((3.0, 2.0), 0.3, 2.0),  # east of a north-going line: starboard, eps = east offset
        ((3.0, -1.5), 0.3, -1.5),  # west: port
        ((-4.0, 0.5), 0.0, 0.5),  # behind the start the foot clamps to rho = 0
        ((12.0, 0.0), 1.0, 0.0),  # on the extension past the end
    ],
)
def test_cross_track_on_a_north_going_line(p_ne: tuple, rho: float, eps: float) -> None:
    path = StraightPath(np.array([(0.0, 0.0), (10.0, 0.0)]))
    assert path.gamma(0, 0.5) == pytest.approx(0.0, abs=1e-15)
    r = path.project(0, np.array(p_ne))
    assert r == pytest.approx(rho, abs=1e-15)
    assert path.cross_track(0, np.array(p_ne), r) == pytest.approx(eps, abs=1e-12)


def test_cross_track_on_a_45_degree_line_by_hand() -> None:
    # (0, 0) -> (10, 10): gamma = 45 deg. For p = (0, 2): rho = (p . d) / |d|^2 = 20 / 200 = 0.1,
    # foot (1, 1), eps = -(0 - 1) sin 45 + (2 - 1) cos 45 = sqrt(2) (south-east of a NE line: starboard)
    path = StraightPath(np.array([(0.0, 0.0), (10.0, 10.0)]))
    p = np.array([0.0, 2.0])
    assert path.gamma(0, 0.0) == pytest.approx(math.pi / 4, abs=1e-15)
    rho = path.project(0, p)
    assert rho == pytest.approx(0.1, abs=1e-15)
    np.testing.assert_allclose(path.point(0, rho), [1.0, 1.0], atol=1e-14)
    assert path.cross_track(0, p, rho) == pytest.approx(math.sqrt(2.0), abs=1e-14)
    # the mirror point north-west of the line is on the port side
    assert path.cross_track(0, np.array([2.0, 0.0]), 0.1) == pytest.approx(-math.sqrt(2.0), abs=1e-14)


def test_cross_track_reverses_with_the_direction_of_travel() -> None:
    # the same point east of the line is to port when the line runs south
    south = StraightPath(np.array([(10.0, 0.0), (0.0, 0.0)]))
    p = np.array([3.0, 2.0])
    assert south.gamma(0, 0.0) == pytest.approx(math.pi, abs=1e-15)
    assert south.cross_track(0, p, south.project(0, p)) == pytest.approx(-2.0, abs=1e-12)


def test_straight_path_lengths_and_angles_by_hand() -> None:
    path = StraightPath(THESIS_POINTS)
    # |(40, 24)| = sqrt(2176), |(-10, 66)| = sqrt(4456), |(50, 10)| = sqrt(2600), |(0, 70)| = 70
    for k, length in enumerate([math.sqrt(2176.0), math.sqrt(4456.0), math.sqrt(2600.0), 70.0]):
        assert path.piece_length(k) == pytest.approx(length, rel=1e-15)
    assert math.degrees(path.gamma(0, 0.0)) == pytest.approx(math.degrees(math.atan2(24.0, 40.0)), abs=1e-12)
    assert math.degrees(path.gamma(3, 0.7)) == pytest.approx(90.0, abs=1e-12)
    assert path.curvature(1, 0.4) == 0.0


def test_straight_path_chords_and_lengths_are_the_pieces() -> None:
    path = StraightPath(THESIS_POINTS)
    np.testing.assert_array_equal(path.chords_ne, np.diff(THESIS_POINTS, axis=0))
    assert path.lengths_m[3] == 70.0 and path.lengths_m[0] == pytest.approx(math.sqrt(2176.0), rel=1e-15)
    path.chords_ne[0, 0] = 99.0  # copies
    assert path.chords_ne[0, 0] == 40.0


def test_hermite_coefficients_give_the_piece_polynomials() -> None:
    path = HermitePath(THESIS_POINTS)
    c = path.coefficients
    assert c.shape == (path.n_pieces, 8)
    for k in range(path.n_pieces):
        for rho in (0.0, 0.3, 1.0):
            want = path.point(k, rho)
            got = [c[k, 0] + c[k, 2] * rho + c[k, 4] * rho ** 2 + c[k, 6] * rho ** 3,
                   c[k, 1] + c[k, 3] * rho + c[k, 5] * rho ** 2 + c[k, 7] * rho ** 3]
            np.testing.assert_allclose(got, want, atol=1e-9)


# --- Hermite spline ------------------------------------------------------------------------

def test_hermite_passes_through_every_point() -> None:
    path = HermitePath(THESIS_POINTS)
    for k in range(path.n_pieces):
        np.testing.assert_allclose(path.point(k, 0.0), THESIS_POINTS[k], atol=1e-12)
        np.testing.assert_allclose(path.point(k, 1.0), THESIS_POINTS[k + 1], atol=1e-12)


def test_hermite_tangents_by_hand_and_continuous_at_interior_points() -> None:
    path = HermitePath(THESIS_POINTS)
    # Catmull-Rom at WP1: ((30, 90) - (0, 0)) / 2 = (15, 45); one-sided at the start: (40, 24)
    np.testing.assert_allclose(path.derivative(0, 1.0), [15.0, 45.0], atol=1e-12)
    np.testing.assert_allclose(path.derivative(0, 0.0), [40.0, 24.0], atol=1e-12)
    np.testing.assert_allclose(path.derivative(3, 1.0), [0.0, 70.0], atol=1e-12)
    for k in range(path.n_pieces - 1):
        np.testing.assert_allclose(path.derivative(k, 1.0), path.derivative(k + 1, 0.0), atol=1e-12)
        assert path.gamma(k, 1.0) == pytest.approx(path.gamma(k + 1, 0.0), abs=1e-14)


def test_hermite_is_c1_but_not_c2() -> None:
    # why the thesis low-passes the yaw-rate command: the second derivative jumps at the nodes
    path = HermitePath(THESIS_POINTS)
    jump = np.linalg.norm(path.second_derivative(0, 1.0) - path.second_derivative(1, 0.0))
    assert jump > 1.0


def test_hermite_curvature_of_collinear_points_is_zero() -> None:
    # unevenly spaced points on the line y = 2 x: every tangent is parallel to (1, 2)
    pts = np.array([(0.0, 0.0), (1.0, 2.0), (3.0, 6.0), (4.0, 8.0), (7.0, 14.0)])
    path = HermitePath(pts)
    for k in range(path.n_pieces):
        for rho in np.linspace(0.0, 1.0, 9):
            assert abs(path.curvature(k, rho)) < 1e-12
            assert path.gamma(k, rho) == pytest.approx(math.atan2(2.0, 1.0), abs=1e-12)


def test_hermite_evenly_spaced_collinear_length_is_exact() -> None:
    path = HermitePath(np.array([(0.0, 0.0), (10.0, 0.0), (20.0, 0.0), (30.0, 0.0)]))
    for k in range(3):
        assert path.piece_length(k) == pytest.approx(10.0, rel=1e-14)


def test_hermite_curvature_at_a_node_matches_the_closed_form() -> None:
    # On a circle of radius R sampled every h rad, a node's tangent is m = R sin(h) t and
    # (with x' = 0 there) kappa R = 2 (3 - 3 cos h - sin^2 h) / sin^2 h = 1 + 3 h^2 / 4 + O(h^4).
    radius, step_deg = 20.0, 15.0
    h = math.radians(step_deg)
    path = HermitePath(circle_points(radius, step_deg))
    expected = 2.0 * (3.0 - 3.0 * math.cos(h) - math.sin(h) ** 2) / (radius * math.sin(h) ** 2)
    for k in range(1, path.n_pieces - 1):
        assert path.curvature(k, 0.0) == pytest.approx(expected, rel=1e-10)


@pytest.mark.parametrize("step_deg", [15.0, 7.5])
def test_hermite_curvature_of_circle_points_is_one_over_r(step_deg: float) -> None:
    # interior pieces only (the end tangents are one-sided, first-order). The error is
    # second order, 3 h^2 / 4 at the nodes from the closed form above; 0.8 h^2 bounds the
    # whole piece (its higher-order terms are positive and small at these h).
    radius = 20.0
    h = math.radians(step_deg)
    path = HermitePath(circle_points(radius, step_deg))
    worst = max(
        abs(path.curvature(k, rho) * radius - 1.0)
        for k in range(1, path.n_pieces - 1)
        for rho in np.linspace(0.0, 1.0, 21)
    )
    assert worst <= 0.8 * h * h
    # positive: angle from north increasing is clockwise in NED, a starboard turn
    assert path.curvature(3, 0.5) > 0.0


def test_hermite_circle_curvature_converges_at_second_order() -> None:
    radius = 20.0

    def worst(step_deg: float) -> float:
        path = HermitePath(circle_points(radius, step_deg))
        return max(abs(path.curvature(k, r) * radius - 1.0)
                   for k in range(1, path.n_pieces - 1) for r in np.linspace(0.0, 1.0, 21))

    ratio = worst(15.0) / worst(7.5)
    assert 3.6 < ratio < 4.4  # halving h quarters an O(h^2) error


def test_hermite_counter_clockwise_circle_has_negative_curvature() -> None:
    pts = circle_points(20.0, 15.0)[::-1]
    path = HermitePath(pts)
    assert path.curvature(5, 0.5) == pytest.approx(-1.0 / 20.0, rel=0.06)


def test_hermite_arc_length_on_a_circle() -> None:
    # chord-to-arc: the spline piece hugs the arc R h; radial error is O(h^4) (1.1e-4 R at 15 deg)
    radius, step_deg = 20.0, 15.0
    path = HermitePath(circle_points(radius, step_deg))
    arc = radius * math.radians(step_deg)
    for k in range(1, path.n_pieces - 1):
        assert path.piece_length(k) == pytest.approx(arc, rel=2e-4)
        assert np.hypot(*path.point(k, 0.5)) == pytest.approx(radius, rel=2e-4)


# --- projection (18) -------------------------------------------------------------------

def test_projection_is_the_foot_of_the_perpendicular_on_the_hermite_path() -> None:
    path = HermitePath(THESIS_POINTS)
    rng = np.random.default_rng(7)
    dense = np.linspace(0.0, 1.0, 20001)
    for k in range(path.n_pieces):
        curve = np.array([path.point(k, r) for r in dense])
        for _ in range(12):
            base = path.point(k, rng.uniform(0.05, 0.95))
            p = base + rng.normal(0.0, 4.0, size=2)
            rho = path.project(k, p, rho_hint=rng.uniform(0.0, 1.0))
            foot = path.point(k, rho)
            d = path.derivative(k, rho)
            dist = float(np.linalg.norm(p - foot))
            best = float(np.min(np.linalg.norm(curve - p, axis=1)))
            # global minimum: never worse than the dense sampling, and within its resolution
            assert dist <= best + 1e-9
            assert best - dist < 1e-4
            if 1e-9 < rho < 1.0 - 1e-9:
                # (18): (p - p_p) . p_p' = 0
                assert abs(float((p - foot) @ d)) <= 1e-9 * max(1.0, dist) * float(np.linalg.norm(d))
                # and |eps| is the whole distance to the foot
                assert abs(path.cross_track(k, p, rho)) == pytest.approx(dist, rel=1e-9, abs=1e-12)


def test_projection_ignores_a_bad_hint() -> None:
    path = HermitePath(THESIS_POINTS)
    p = path.point(1, 0.2) + np.array([0.5, -0.3])
    good = path.project(1, p, 0.2)
    assert path.project(1, p, 1.0) == pytest.approx(good, abs=1e-10)
    assert path.project(1, p, 0.0) == pytest.approx(good, abs=1e-10)


def test_projection_from_near_the_centre_of_a_circle_falls_back_to_the_search() -> None:
    # Newton starting at rho = 1 from a point near the centre of curvature meets f'' < 0
    radius = 20.0
    path = HermitePath(circle_points(radius, 60.0))
    p = np.array([2.0, 1.0])
    assert path._newton(2, p, 1.0) is None  # the case the fallback exists for
    rho = path.project(2, p, 1.0)
    dense = np.linspace(0.0, 1.0, 20001)
    curve = np.array([path.point(2, r) for r in dense])
    best = float(np.min(np.linalg.norm(curve - p, axis=1)))
    assert float(np.linalg.norm(path.point(2, rho) - p)) <= best + 1e-9


@pytest.mark.parametrize("rho_true", [0.0, 1.0])
def test_projection_clamps_at_the_piece_ends(rho_true: float) -> None:
    path = HermitePath(THESIS_POINTS)
    k = 1
    end = path.point(k, rho_true)
    outward = path.derivative(k, rho_true) / np.linalg.norm(path.derivative(k, rho_true))
    p = end + (1.0 if rho_true == 1.0 else -1.0) * 5.0 * outward
    assert path.project(k, p, 0.5) == pytest.approx(rho_true, abs=1e-12)


def test_straight_projection_closed_form() -> None:
    path = StraightPath(THESIS_POINTS)
    # leg 3: (80, 100) -> (80, 170); p = (77, 121) -> rho = 21 / 70 = 0.3, eps = -(77 - 80) = 3
    p = np.array([77.0, 121.0])
    rho = path.project(3, p)
    assert rho == pytest.approx(0.3, abs=1e-15)
    assert path.cross_track(3, p, rho) == pytest.approx(3.0, abs=1e-12)


# --- construction ------------------------------------------------------------------------

@pytest.mark.parametrize("kind, cls", [("straight", StraightPath), ("hermite", HermitePath)])
def test_make_path_by_name(kind: str, cls: type) -> None:
    assert isinstance(make_path(kind, THESIS_POINTS), cls)


@pytest.mark.parametrize(
    "points",
    [
        np.array([(0.0, 0.0)]),
        np.array([(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)]),
        np.array([(0.0, 0.0), (1.0, 1.0), (1.0, 1.0)]),
        np.array([(0.0, 0.0), (np.nan, 1.0)]),
    ],
)
@pytest.mark.parametrize("cls", [StraightPath, HermitePath])
def test_bad_points_are_refused(cls: type, points: np.ndarray) -> None:
    with pytest.raises(ValueError):
        cls(points)


def test_unknown_kind_and_piece_index_are_refused() -> None:
    with pytest.raises(ValueError, match="path kind"):
        make_path("bezier", THESIS_POINTS)
    with pytest.raises(IndexError):
        StraightPath(THESIS_POINTS).point(4, 0.0)
