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

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_hypot, py_max, py_min
# the layout (path_layout.py), read as path's by these kernels and by their callers
from uvpilot.kernels.path_layout import (  # noqa: F401
    pack_path, HERMITE, PackedPath, PackedRoute, STRAIGHT, _COARSE_SAMPLES, _NEWTON_STEPS, _NEWTON_STEPS_REFINE,
    _NEWTON_TOL)

__all__ = ["STRAIGHT", "HERMITE", "PackedPath", "PackedRoute", "pack_path", "point", "derivative", "second_derivative",
           "gamma", "curvature", "cross_track", "project"]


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
