"""The closest approaches in a world of vehicles at one instant, compiled: the numbers
:meth:`uvpilot.sitl.world.SeparationMonitor.update` finds with numpy, in O(N) memory.

:func:`closest_pair`: the 3-D distance ``sqrt((dx dx + dy dy) + dz dz)`` (``np.linalg.norm``'s
order of operations) of the closest pair, the first pair in row-major order of the distance matrix
when several tie (``np.argmin``'s choice), a NaN distance winning as ``np.argmin`` lets it.
:func:`closest_to_obstacle`: ``hypot(dn, de) - radius`` for one disc, the first vehicle on a tie.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["closest_pair", "closest_to_obstacle"]


@njit(cache=True)
def closest_pair(p: np.ndarray) -> tuple[float, int, int]:
    """(distance, i, j) with i < j of the closest two of the positions ``p`` ((N, 3), N >= 2)."""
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
