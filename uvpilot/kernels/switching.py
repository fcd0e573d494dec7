"""Waypoint switching of :mod:`uvpilot.guidance.switching`: (37)-(39) and the circle of acceptance."""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_hypot, py_max, py_min
# the layout (switching_layout.py), read as switching's by these kernels and by their callers
from uvpilot.kernels.switching_layout import (  # noqa: F401
    switching_params, ALONG_TRACK, CIRCLE, W_ACCEPTANCE_RADIUS, W_KIND, W_SWITCH_DISTANCE, _CODES, _TINY_M)

__all__ = ["ALONG_TRACK", "CIRCLE", "switching_params", "along_track_distance", "should_switch"]


@njit(cache=True)
def _r_k(ax: float, ay: float, bx: float, by: float) -> float:
    """(38)-(39) R_k = |R_A| cos(theta) of ``switching._r_k``; 0.0 on a zero-length leg."""
    if py_hypot(bx, by) < _TINY_M:
        return 0.0
    n_a = py_hypot(ax, ay)
    n_b = py_hypot(bx, by)
    if n_a < _TINY_M or n_b < _TINY_M:
        theta = 0.0
    else:
        c = (ax * bx + ay * by) / (n_a * n_b)
        theta = math.acos(py_min(1.0, py_max(-1.0, c)))
    return py_hypot(ax, ay) * math.cos(theta)


@njit(cache=True)
def along_track_distance(px: float, py: float, kx: float, ky: float, lx: float, ly: float) -> float:
    """``switching.along_track_distance``: (39), the distance from wp_k along the leg, m."""
    return _r_k(px - kx, py - ky, lx - kx, ly - ky)


@njit(cache=True)
def should_switch(p: np.ndarray, px: float, py: float, kx: float, ky: float, lx: float, ly: float,
                  radius: float) -> bool:
    """``switching.should_switch``; ``radius`` is the waypoint's own (NaN: none)."""
    if py_hypot(lx - kx, ly - ky) < _TINY_M:
        return True
    ax, ay, bx, by = px - kx, py - ky, lx - kx, ly - ky
    if p[W_KIND] == ALONG_TRACK:
        r_s = p[W_SWITCH_DISTANCE] if math.isnan(radius) else radius
        return py_hypot(bx, by) - _r_k(ax, ay, bx, by) <= r_s  # (37)
    r = p[W_ACCEPTANCE_RADIUS] if math.isnan(radius) else radius
    return py_hypot(ax - bx, ay - by) <= r
