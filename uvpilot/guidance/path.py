"""Piecewise paths through waypoints: a polyline or a C1 cubic Hermite spline.

Every path is a chain of pieces; piece ``k`` runs from point ``k`` to point
``k + 1`` and is parametrised by ``rho`` in [0, 1]. The path-tangential angle
is (14), the cross-track error (15); the closest point satisfies the
orthogonality condition (18). Positions are local NED (north, east) in metres.

References
----------
Thesis section 2.4.1, equations (14)-(18). Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control* (2011), section 10.3.2 (path generation by
cubic Hermite interpolation). Catmull and Rom (1974) for the tangent choice.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Path", "StraightPath", "HermitePath", "make_path", "MIN_PIECE_LENGTH_M"]

#: consecutive points closer than this are one point; a piece needs a direction
MIN_PIECE_LENGTH_M = 1e-6

# 16-point Gauss-Legendre rule on [0, 1]: exact for polynomials of degree 31
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_RHO = 0.5 * (_GL_X + 1.0)
_GL_W01 = 0.5 * _GL_W

_NEWTON_STEPS = 8
_NEWTON_STEPS_REFINE = 30
_NEWTON_TOL = 1e-12
_COARSE_SAMPLES = 65


@runtime_checkable
class Path(Protocol):
    """A chain of ``n_pieces`` parametrised pieces in the NED plane."""

    @property
    def points_ne(self) -> np.ndarray:
        """The (N, 2) points the path passes through, m (read-only)."""
        ...

    @property
    def n_pieces(self) -> int:
        """Number of pieces, N - 1."""
        ...

    def piece_length(self, k: int) -> float:
        """Arc length of piece ``k``, m."""
        ...

    def point(self, k: int, rho: float) -> np.ndarray:
        """(x_p, y_p) of piece ``k`` at ``rho``, m."""
        ...

    def derivative(self, k: int, rho: float) -> np.ndarray:
        """(x_p', y_p') = d/drho of the point, m per unit rho."""
        ...

    def second_derivative(self, k: int, rho: float) -> np.ndarray:
        """d2/drho2 of the point, m per unit rho squared."""
        ...

    def gamma(self, k: int, rho: float) -> float:
        """Path-tangential angle (14), rad, from north clockwise."""
        ...

    def curvature(self, k: int, rho: float) -> float:
        """Signed curvature, 1/m; positive turning to starboard (clockwise)."""
        ...

    def project(self, k: int, p_ne: np.ndarray, rho_hint: float = 0.0) -> float:
        """Parameter of the point of piece ``k`` closest to ``p_ne``, in [0, 1]."""
        ...

    def cross_track(self, k: int, p_ne: np.ndarray, rho: float) -> float:
        """Cross-track error (15) of ``p_ne`` about piece ``k`` at ``rho``, m."""
        ...


def _as_points(points_ne: np.ndarray) -> np.ndarray:
    pts = np.array(points_ne, dtype=float, ndmin=2)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 2:
        raise ValueError(f"points_ne must have shape (N, 2) with N >= 2, got {pts.shape}")
    if not np.isfinite(pts).all():
        raise ValueError("points_ne must be finite")
    gaps = np.hypot(*np.diff(pts, axis=0).T)
    if np.any(gaps < MIN_PIECE_LENGTH_M):
        i = int(np.argmax(gaps < MIN_PIECE_LENGTH_M))
        raise ValueError(
            f"points_ne[{i}] and points_ne[{i + 1}] are closer than {MIN_PIECE_LENGTH_M} m; "
            "remove the duplicate"
        )
    pts.setflags(write=False)
    return pts


def _as_position(p_ne: np.ndarray) -> np.ndarray:
    p = np.asarray(p_ne, dtype=float)
    if p.shape != (2,):
        raise ValueError(f"p_ne must have shape (2,), got {p.shape}")
    return p


class _PiecewisePath(ABC):
    """What every path derives from its point and its first two derivatives."""

    _pts: np.ndarray

    @property
    def points_ne(self) -> np.ndarray:
        return self._pts

    @property
    def n_pieces(self) -> int:
        return int(self._pts.shape[0] - 1)

    def _check_piece(self, k: int) -> int:
        n = self._pts.shape[0] - 1
        if not 0 <= k < n:
            raise IndexError(f"piece {k} out of range 0..{n - 1}")
        return int(k)

    @abstractmethod
    def point(self, k: int, rho: float) -> np.ndarray:
        """(x_p, y_p) of piece ``k`` at ``rho``, m."""

    @abstractmethod
    def derivative(self, k: int, rho: float) -> np.ndarray:
        """d/drho of the point, m per unit rho."""

    @abstractmethod
    def second_derivative(self, k: int, rho: float) -> np.ndarray:
        """d2/drho2 of the point, m per unit rho squared."""

    def gamma(self, k: int, rho: float) -> float:
        """(14) gamma = atan2(y_p', x_p'); at a cusp (zero derivative) the chord's angle."""
        d = self.derivative(k, rho)
        if math.hypot(d[0], d[1]) < 1e-12:
            d = self._pts[k + 1] - self._pts[k]
        return math.atan2(d[1], d[0])

    def curvature(self, k: int, rho: float) -> float:
        """kappa = (x' y'' - y' x'') / |p'|^3: with x north and y east, > 0 turns clockwise."""
        d = self.derivative(k, rho)
        dd = self.second_derivative(k, rho)
        speed = math.hypot(d[0], d[1])
        if speed < 1e-12:
            return 0.0
        return float((d[0] * dd[1] - d[1] * dd[0]) / speed**3)

    def cross_track(self, k: int, p_ne: np.ndarray, rho: float) -> float:
        """(15) eps = -(x - x_p) sin(gamma) + (y - y_p) cos(gamma); > 0 right of the path."""
        p = _as_position(p_ne)
        pp = self.point(k, rho)
        g = self.gamma(k, rho)
        return float(-(p[0] - pp[0]) * math.sin(g) + (p[1] - pp[1]) * math.cos(g))


class StraightPath(_PiecewisePath):
    """Polyline through ``points_ne`` (N, 2): piece k is the segment p_k -> p_{k+1}.

    Parameters
    ----------
    points_ne:
        (N, 2) north/east points in m, N >= 2, no two consecutive points closer
        than ``MIN_PIECE_LENGTH_M``.
    """

    def __init__(self, points_ne: np.ndarray) -> None:
        self._pts = _as_points(points_ne)
        self._chords = np.diff(self._pts, axis=0)
        self._lengths = np.hypot(self._chords[:, 0], self._chords[:, 1])

    @property
    def chords_ne(self) -> np.ndarray:
        """The (N - 1, 2) pieces p_{k+1} - p_k, m; a copy."""
        return self._chords.copy()

    @property
    def lengths_m(self) -> np.ndarray:
        """The (N - 1,) piece lengths, m; a copy."""
        return self._lengths.copy()

    def piece_length(self, k: int) -> float:
        return float(self._lengths[self._check_piece(k)])

    def point(self, k: int, rho: float) -> np.ndarray:
        k = self._check_piece(k)
        return self._pts[k] + rho * self._chords[k]

    def derivative(self, k: int, rho: float) -> np.ndarray:
        return self._chords[self._check_piece(k)].copy()

    def second_derivative(self, k: int, rho: float) -> np.ndarray:
        self._check_piece(k)
        return np.zeros(2)

    def curvature(self, k: int, rho: float) -> float:
        self._check_piece(k)
        return 0.0

    def project(self, k: int, p_ne: np.ndarray, rho_hint: float = 0.0) -> float:
        """Foot of the perpendicular in closed form, clamped to the segment."""
        k = self._check_piece(k)
        p = _as_position(p_ne)
        c = self._chords[k]
        rho = float(np.dot(p - self._pts[k], c) / (self._lengths[k] ** 2))
        return min(1.0, max(0.0, rho))


class HermitePath(_PiecewisePath):
    """C1 piecewise cubic Hermite spline through ``points_ne`` (N, 2).

    Tangents (per unit rho) are Catmull-Rom central differences
    m_i = (p_{i+1} - p_{i-1}) / 2 at interior points and one-sided differences
    m_0 = p_1 - p_0, m_{N-1} = p_{N-1} - p_{N-2} at the ends. Piece k is

        p(rho) = h00 p_k + h10 m_k + h01 p_{k+1} + h11 m_{k+1},

    with the cubic Hermite basis h00 = 2r^3 - 3r^2 + 1, h10 = r^3 - 2r^2 + r,
    h01 = -2r^3 + 3r^2, h11 = r^3 - r^2. Both pieces meeting at a point use the
    same tangent there, so the derivative is continuous.

    Parameters
    ----------
    points_ne:
        (N, 2) north/east points in m, N >= 2, no two consecutive points closer
        than ``MIN_PIECE_LENGTH_M``.
    """

    def __init__(self, points_ne: np.ndarray) -> None:
        pts = _as_points(points_ne)
        self._pts = pts
        tangents = np.empty_like(pts)
        tangents[0] = pts[1] - pts[0]
        tangents[-1] = pts[-1] - pts[-2]
        tangents[1:-1] = 0.5 * (pts[2:] - pts[:-2])
        self._tangents = tangents
        # power-basis coefficients per piece: p(r) = c0 + c1 r + c2 r^2 + c3 r^3
        p0, p1 = pts[:-1], pts[1:]
        m0, m1 = tangents[:-1], tangents[1:]
        self._c0 = p0
        self._c1 = m0
        self._c2 = -3.0 * p0 - 2.0 * m0 + 3.0 * p1 - m1
        self._c3 = 2.0 * p0 + m0 - 2.0 * p1 + m1
        self._coef = [
            tuple(float(v) for v in (self._c0[k][0], self._c0[k][1], self._c1[k][0], self._c1[k][1],
                                     self._c2[k][0], self._c2[k][1], self._c3[k][0], self._c3[k][1]))
            for k in range(self.n_pieces)
        ]
        self._lengths = np.array([self._arc_length(k) for k in range(self.n_pieces)])

    @property
    def tangents_ne(self) -> np.ndarray:
        """The (N, 2) node tangents m_i, m per unit rho."""
        return self._tangents.copy()

    @property
    def coefficients(self) -> np.ndarray:
        """The (N - 1, 8) cubic coefficients of each piece, p(rho) = c0 + c1 rho + c2 rho^2 + c3 rho^3, as
        (c0_n, c0_e, c1_n, c1_e, c2_n, c2_e, c3_n, c3_e); a new array."""
        return np.array(self._coef, dtype=np.float64).reshape(self.n_pieces, 8)

    def _arc_length(self, k: int) -> float:
        # speed |p'| is smooth on [0, 1]; 16-point Gauss-Legendre is far below 1e-9 m here
        d = (self._c1[k][None, :] + 2.0 * self._c2[k][None, :] * _GL_RHO[:, None]
             + 3.0 * self._c3[k][None, :] * _GL_RHO[:, None] ** 2)
        return float(np.dot(_GL_W01, np.hypot(d[:, 0], d[:, 1])))

    def piece_length(self, k: int) -> float:
        return float(self._lengths[self._check_piece(k)])

    def point(self, k: int, rho: float) -> np.ndarray:
        k = self._check_piece(k)
        return self._c0[k] + rho * (self._c1[k] + rho * (self._c2[k] + rho * self._c3[k]))

    def derivative(self, k: int, rho: float) -> np.ndarray:
        k = self._check_piece(k)
        return self._c1[k] + rho * (2.0 * self._c2[k] + 3.0 * rho * self._c3[k])

    def second_derivative(self, k: int, rho: float) -> np.ndarray:
        k = self._check_piece(k)
        return 2.0 * self._c2[k] + 6.0 * rho * self._c3[k]

    def project(self, k: int, p_ne: np.ndarray, rho_hint: float = 0.0) -> float:
        """Closest point on piece ``k``: Newton on (18) from the hint, else a coarse search.

        Minimises f(rho) = |p(rho) - p_ne|^2 / 2 on [0, 1]. Newton's iteration on
        f'(rho) = (p - p_ne) . p' = 0 (the second line of (18)) starts at
        ``rho_hint``; if it does not converge to a minimum within a few steps,
        the best of ``_COARSE_SAMPLES`` evenly spaced samples seeds it again.
        """
        k = self._check_piece(k)
        p = _as_position(p_ne)
        rho = self._newton(k, p, min(1.0, max(0.0, float(rho_hint))))
        if rho is not None:
            return rho
        grid = np.linspace(0.0, 1.0, _COARSE_SAMPLES)
        pts = (self._c0[k][None, :] + grid[:, None] * self._c1[k][None, :]
               + grid[:, None] ** 2 * self._c2[k][None, :] + grid[:, None] ** 3 * self._c3[k][None, :])
        d2 = np.sum((pts - p[None, :]) ** 2, axis=1)
        best = float(grid[int(np.argmin(d2))])
        refined = self._newton(k, p, best, _NEWTON_STEPS_REFINE)
        if refined is not None and self._dist2(k, p, refined) <= float(np.min(d2)):
            return refined
        return best

    def _dist2(self, k: int, p: np.ndarray, rho: float) -> float:
        e = self.point(k, rho) - p
        return float(e[0] * e[0] + e[1] * e[1])

    def _newton(self, k: int, p: np.ndarray, rho: float, steps: int = _NEWTON_STEPS) -> float | None:
        """Constrained Newton on f'(rho) = 0; None when it does not settle on a minimum."""
        # Python floats: numpy scalar arithmetic would dominate this small loop
        a0, b0, a1, b1, a2, b2, a3, b3 = self._coef[k]
        px, py = float(p[0]), float(p[1])
        for _ in range(steps):
            ex = a0 + rho * (a1 + rho * (a2 + rho * a3)) - px
            ey = b0 + rho * (b1 + rho * (b2 + rho * b3)) - py
            dx = a1 + rho * (2.0 * a2 + 3.0 * rho * a3)
            dy = b1 + rho * (2.0 * b2 + 3.0 * rho * b3)
            ddx = 2.0 * a2 + 6.0 * rho * a3
            ddy = 2.0 * b2 + 6.0 * rho * b3
            grad = ex * dx + ey * dy
            hess = dx * dx + dy * dy + ex * ddx + ey * ddy
            # a minimum held at an end: the gradient points out of [0, 1]
            if (rho <= 0.0 and grad >= 0.0) or (rho >= 1.0 and grad <= 0.0):
                return rho
            if hess <= 0.0:
                return None
            step = grad / hess
            new = min(1.0, max(0.0, rho - step))
            if abs(new - rho) < _NEWTON_TOL:
                return new
            rho = new
        return None


_PATHS = {"straight": StraightPath, "hermite": HermitePath}


def make_path(kind: str, points_ne: np.ndarray) -> Path:
    """Build the path named ``kind`` (``"straight"`` or ``"hermite"``) through ``points_ne``."""
    try:
        cls = _PATHS[kind]
    except KeyError:
        raise ValueError(f"path kind must be one of {tuple(_PATHS)}, got {kind!r}") from None
    return cls(points_ne)
