"""The closest approaches in a world of vehicles at one instant, compiled: the numbers
:meth:`uvpilot.sitl.world.SeparationMonitor.update` finds with numpy, in O(N) memory.

:func:`closest_pair`: the 3-D distance ``sqrt((dx dx + dy dy) + dz dz)`` (``np.linalg.norm``'s
order of operations) of the closest pair, the first pair in row-major order of the distance matrix
when several tie (``np.argmin``'s choice), a NaN distance winning as ``np.argmin`` lets it. It sweeps
the vehicles in north order and compares only pairs whose north gap is within the closest distance
so far (a wider gap cannot make a distance as short: the margin covers the rounding), so a spread
fleet costs far fewer than its N (N - 1) / 2 pairs; positions that are not all finite take every pair.
:func:`closest_to_obstacle`: ``hypot(dn, de) - radius`` for one disc, the first vehicle on a tie.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit

__all__ = ["closest_pair", "closest_to_obstacle"]


@njit(cache=True)
def closest_pair(p: np.ndarray) -> tuple[float, int, int]:
    """(distance, i, j) with i < j of the closest two of the positions ``p`` ((N, 3), N >= 2)."""
    n = p.shape[0]
    for i in range(n):
        if not (math.isfinite(p[i, 0]) and math.isfinite(p[i, 1]) and math.isfinite(p[i, 2])):
            return _every_pair(p)
    order = np.argsort(p[:, 0], kind="mergesort")
    best, bi, bj = math.inf, 0, 1
    for a in range(n - 1):
        i = order[a]
        xi, yi, zi = p[i, 0], p[i, 1], p[i, 2]
        for b in range(a + 1, n):
            j = order[b]
            if p[j, 0] - xi > best * (1.0 + 1e-9):  # this and every later one is farther than the best
                break
            dx, dy, dz = xi - p[j, 0], yi - p[j, 1], zi - p[j, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            lo, hi = (i, j) if i < j else (j, i)
            # the first of equal distances in row-major order: the smallest (row, column)
            if d < best or (d == best and (lo < bi or (lo == bi and hi < bj))):
                best, bi, bj = d, lo, hi
    return best, bi, bj


@njit(cache=True)
def _every_pair(p: np.ndarray) -> tuple[float, int, int]:
    """:func:`closest_pair` over every pair, in row-major order (NaN and infinite positions included)."""
    n = p.shape[0]
    best, bi, bj = math.inf, 0, 1
    # the upper triangle in row-major order finds the matrix's first minimum: its mirror comes later
    for i in range(n - 1):
        xi, yi, zi = p[i, 0], p[i, 1], p[i, 2]
        for j in range(i + 1, n):
            dx, dy, dz = xi - p[j, 0], yi - p[j, 1], zi - p[j, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if d < best:
                best, bi, bj = d, i, j
            elif math.isnan(d):
                return d, i, j
    return best, bi, bj


@njit(cache=True)
def closest_to_obstacle(p: np.ndarray, north_m: float, east_m: float, radius_m: float) -> tuple[float, int]:
    """(clearance, k): the vehicle of ``p`` ((N, 3)) nearest the disc's edge, and its clearance."""
    best, bk = math.inf, 0
    for k in range(p.shape[0]):
        c = math.hypot(p[k, 0] - north_m, p[k, 1] - east_m) - radius_m
        if c < best:
            best, bk = c, k
        elif math.isnan(c):
            return c, k
    return best, bk
