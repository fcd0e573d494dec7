"""Path geometry and projection of :mod:`uvpilot.guidance.path`, on arrays packed at route start.

A route's path is ``kind`` (``STRAIGHT`` or ``HERMITE``), its points ``pts`` (N, 2), per piece the
chord ``chords`` (N-1, 2) and its length ``lengths`` (N-1,) (straight) and the power-basis
coefficients ``coef`` (N-1, 8) = (a0, b0, a1, b1, a2, b2, a3, b3) of p(r) = c0 + c1 r + c2 r^2 + c3 r^3
(Hermite), all taken from the reference path object (:func:`pack_path`), so the numbers agree.
:class:`PackedRoute` adds a route's per-point and per-piece tables, which the follower kernels read;
every kind that flies a route on them (the USV's pipeline, the fixed-wing's guidance, a world's batch)
packs it there.

Thesis section 2.4.1: gamma (14), the cross-track error (15), the orthogonality condition (18).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uvpilot.guidance.path import HermitePath, Path, StraightPath
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_hypot, py_max, py_min

__all__ = ["STRAIGHT", "HERMITE", "PackedPath", "PackedRoute", "pack_path", "point", "derivative", "second_derivative",
           "gamma", "curvature", "cross_track", "project"]

STRAIGHT = 0
HERMITE = 1

_NEWTON_STEPS = 8
_NEWTON_STEPS_REFINE = 30
_NEWTON_TOL = 1e-12
_COARSE_SAMPLES = 65


class PackedPath:
    """The arrays the path kernels read, from a reference :class:`StraightPath` or :class:`HermitePath`."""

    __slots__ = ("kind", "pts", "chords", "lengths", "coef")

    def __init__(self, kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray,
                 coef: np.ndarray) -> None:
        self.kind, self.pts, self.chords, self.lengths, self.coef = kind, pts, chords, lengths, coef


def pack_path(path: Path) -> PackedPath:
    """The kernels' view of ``path`` (its own arrays and coefficients, copied contiguous)."""
    # copies: the reference's arrays are read-only, and numba compiles read-only arrays separately
    pts = np.array(path.points_ne, dtype=np.float64, order="C")
    n = pts.shape[0] - 1
    if isinstance(path, HermitePath):
        return PackedPath(HERMITE, pts, np.zeros((n, 2)), np.zeros(n), path.coefficients)
    if isinstance(path, StraightPath):
        # the properties hand out fresh float64 arrays: these only make sure of the layout, copying nothing more
        return PackedPath(STRAIGHT, pts, np.ascontiguousarray(path.chords_ne, dtype=np.float64),
                          np.ascontiguousarray(path.lengths_m, dtype=np.float64), np.zeros((n, 8)))
    raise TypeError(f"no compiled twin for a {type(path).__name__}")


class PackedRoute:
    """``route`` as the follower kernels read it, from ``follower`` reset on it (its path must have a leg).

    ``pts``, ``chords``, ``lengths``, ``coef`` and ``kind``: the path; per point, ``radius`` (NaN: none),
    ``need`` (station time), ``sradius`` (station radius), ``last_index`` (the station's target: the last
    route waypoint on the point, -1 for the start) and ``station_speed``; per piece, ``target_of_piece``
    and ``speed_of_piece``. ``route_of_point``, ``start_station`` and ``pending`` are the layout's.
    """

    __slots__ = ("kind", "pts", "chords", "lengths", "coef", "radius", "target_of_piece", "speed_of_piece",
                 "need", "sradius", "last_index", "station_speed", "route_of_point", "start_station", "pending",
                 "path", "route")

    def __init__(self, route: Any, follower: Any) -> None:
        layout = follower.layout()
        path = follower.path
        if path is None:
            raise ValueError("a route with no leg (every waypoint on the start) has nothing to pack")
        packed = pack_path(path)
        self.kind, self.pts, self.chords, self.lengths, self.coef = (packed.kind, packed.pts, packed.chords,
                                                                     packed.lengths, packed.coef)
        self.radius = np.array([math.nan if r is None else r for r in layout.radius_of_point], dtype=np.float64)
        targets = [layout.route_of_point[k + 1][0] for k in range(path.n_pieces)]
        self.target_of_piece = np.array(targets, dtype=np.float64)
        self.speed_of_piece = np.array([route.speeds_mps[t] for t in targets], dtype=np.float64)
        self.need = np.array(layout.station_need, dtype=np.float64)
        self.sradius = np.array(layout.station_radius, dtype=np.float64)
        # the station's target is the last route waypoint on its point (-1: the start, which has none)
        last = [owners[-1] if owners else -1 for owners in layout.route_of_point]
        self.last_index = np.array(last, dtype=np.float64)
        self.station_speed = np.array([route.speeds_mps[i] if i >= 0 else 1.0 for i in last], dtype=np.float64)
        self.route_of_point = layout.route_of_point
        self.start_station = layout.start_station
        self.pending = layout.pending
        self.path = path
        self.route = route

    @property
    def path_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(pts, chords, lengths, coef)``, in the kernels' argument order."""
        return self.pts, self.chords, self.lengths, self.coef

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """``(radius, target_of_piece, speed_of_piece, need, sradius, last_index, station_speed)``, in the
        kernels' argument order."""
        return (self.radius, self.target_of_piece, self.speed_of_piece, self.need, self.sradius, self.last_index,
                self.station_speed)


@njit(cache=True)
def point(kind: int, pts: np.ndarray, chords: np.ndarray, coef: np.ndarray, k: int,
          rho: float) -> tuple[float, float]:
    """``Path.point``: StraightPath p_k + rho chord_k, HermitePath Horner's c0 + r (c1 + r (c2 + r c3))."""
    if kind == STRAIGHT:
        return pts[k, 0] + rho * chords[k, 0], pts[k, 1] + rho * chords[k, 1]
    c = coef[k]
    return (c[0] + rho * (c[2] + rho * (c[4] + rho * c[6])),
            c[1] + rho * (c[3] + rho * (c[5] + rho * c[7])))


@njit(cache=True)
def derivative(kind: int, chords: np.ndarray, coef: np.ndarray, k: int, rho: float) -> tuple[float, float]:
    """``Path.derivative``: the chord, or c1 + r (2 c2 + 3 r c3)."""
    if kind == STRAIGHT:
        return chords[k, 0], chords[k, 1]
    c = coef[k]
    return (c[2] + rho * (2.0 * c[4] + 3.0 * rho * c[6]),
            c[3] + rho * (2.0 * c[5] + 3.0 * rho * c[7]))


@njit(cache=True)
def second_derivative(kind: int, coef: np.ndarray, k: int, rho: float) -> tuple[float, float]:
    """``Path.second_derivative``: 0, or 2 c2 + 6 r c3."""
    if kind == STRAIGHT:
        return 0.0, 0.0
    c = coef[k]
    return 2.0 * c[4] + 6.0 * rho * c[6], 2.0 * c[5] + 6.0 * rho * c[7]


@njit(cache=True)
def gamma(kind: int, pts: np.ndarray, chords: np.ndarray, coef: np.ndarray, k: int, rho: float) -> float:
    """``_PiecewisePath.gamma``, (14) gamma = atan2(y_p', x_p'); at a cusp the chord's angle."""
    dx, dy = derivative(kind, chords, coef, k, rho)
    if py_hypot(dx, dy) < 1e-12:
        dx = pts[k + 1, 0] - pts[k, 0]
        dy = pts[k + 1, 1] - pts[k, 1]
    return math.atan2(dy, dx)


@njit(cache=True)
def curvature(kind: int, chords: np.ndarray, coef: np.ndarray, k: int, rho: float) -> float:
    """``_PiecewisePath.curvature``: kappa = (x' y'' - y' x'') / |p'|^3 (0 on a straight piece)."""
    if kind == STRAIGHT:
        return 0.0
    dx, dy = derivative(kind, chords, coef, k, rho)
    ddx, ddy = second_derivative(kind, coef, k, rho)
    speed = py_hypot(dx, dy)
    if speed < 1e-12:
        return 0.0
    return (dx * ddy - dy * ddx) / math.pow(speed, 3.0)


@njit(cache=True)
def cross_track(kind: int, pts: np.ndarray, chords: np.ndarray, coef: np.ndarray, k: int, px: float,
                py: float, rho: float) -> float:
    """``_PiecewisePath.cross_track``, (15) eps = -(x - x_p) sin(gamma) + (y - y_p) cos(gamma)."""
    xp, yp = point(kind, pts, chords, coef, k, rho)
    g = gamma(kind, pts, chords, coef, k, rho)
    return -(px - xp) * math.sin(g) + (py - yp) * math.cos(g)


@njit(cache=True)
def _newton(c: np.ndarray, px: float, py: float, rho: float, steps: int) -> tuple[bool, float]:
    """``HermitePath._newton``: constrained Newton on f'(rho) = 0 of (18); (False, _) when unsettled."""
    a0, b0, a1, b1, a2, b2, a3, b3 = c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]
    for _ in range(steps):
        ex = a0 + rho * (a1 + rho * (a2 + rho * a3)) - px
        ey = b0 + rho * (b1 + rho * (b2 + rho * b3)) - py
        dx = a1 + rho * (2.0 * a2 + 3.0 * rho * a3)
        dy = b1 + rho * (2.0 * b2 + 3.0 * rho * b3)
        ddx = 2.0 * a2 + 6.0 * rho * a3
        ddy = 2.0 * b2 + 6.0 * rho * b3
        grad = ex * dx + ey * dy
        hess = dx * dx + dy * dy + ex * ddx + ey * ddy
        if (rho <= 0.0 and grad >= 0.0) or (rho >= 1.0 and grad <= 0.0):
            return True, rho
        if hess <= 0.0:
            return False, rho
        step = grad / hess
        new = py_min(1.0, py_max(0.0, rho - step))
        if abs(new - rho) < _NEWTON_TOL:
            return True, new
        rho = new
    return False, rho


@njit(cache=True)
def _dist2(c: np.ndarray, px: float, py: float, rho: float) -> float:
    """``HermitePath._dist2`` (the point as numpy forms it, then the squared distance)."""
    ex = c[0] + rho * (c[2] + rho * (c[4] + rho * c[6])) - px
    ey = c[1] + rho * (c[3] + rho * (c[5] + rho * c[7])) - py
    return ex * ex + ey * ey


@njit(cache=True)
def project(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray, k: int,
            px: float, py: float, rho_hint: float) -> float:
    """``Path.project``: the closest point's parameter in [0, 1].

    Straight: the foot of the perpendicular, clamped. Hermite: Newton on (18) from the hint, else
    the best of 65 samples refined by Newton, as ``HermitePath.project`` does.
    """
    if kind == STRAIGHT:
        cx, cy = chords[k, 0], chords[k, 1]
        rho = ((px - pts[k, 0]) * cx + (py - pts[k, 1]) * cy) / (lengths[k] * lengths[k])
        return py_min(1.0, py_max(0.0, rho))
    c = coef[k]
    ok, rho = _newton(c, px, py, py_min(1.0, py_max(0.0, rho_hint)), _NEWTON_STEPS)
    if ok:
        return rho
    best_d2 = math.inf
    best = 0.0
    for i in range(_COARSE_SAMPLES):
        g = i / (_COARSE_SAMPLES - 1.0)
        g2 = g * g
        g3 = math.pow(g, 3.0)
        x = ((c[0] + g * c[2]) + g2 * c[4]) + g3 * c[6]
        y = ((c[1] + g * c[3]) + g2 * c[5]) + g3 * c[7]
        d2 = (x - px) * (x - px) + (y - py) * (y - py)
        if d2 < best_d2:  # np.argmin keeps the first minimum
            best_d2 = d2
            best = g
    ok, refined = _newton(c, px, py, best, _NEWTON_STEPS_REFINE)
    if ok and _dist2(c, px, py, refined) <= best_d2:
        return refined
    return best
