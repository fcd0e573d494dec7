"""The quadrotor's carrot reference (:class:`uvpilot.guidance.quad_reference.QuadReference`), compiled.

One period of the outer loop: the carrot moves along the leg at the leg speed within the lookahead of
the vehicle, points are reached and hovered at, a landing counts its time on the ground, and the
guidance signals about the leg are formed, in the reference's order of operations (``np.dot`` for its
``@`` and norms, :mod:`uvpilot.kernels.scalar` for ``min``/``max``/``math.hypot``).

Route ``pts`` (N, 3) resolved north/east/up (:meth:`QuadRoute.resolve`), ``kinds`` (N,) codes
(``TAKEOFF``...), ``speeds`` (N,) leg speeds, ``radii`` (N,) acceptance radii (the default filled in),
``hover`` (N,) hover times; parameters ``rp`` (``R_*``); state ``cs`` (``C_*``); the step writes
``go`` (``G_*``).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.guidance.quad_reference import POINT_KINDS, QuadReferenceParams, QuadRoute
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_hypot, py_max, py_min

__all__ = ["route_arrays", "reference_params", "carrot_state", "carrot_step", "N_CARROT", "N_GUIDANCE"]

TAKEOFF, WAYPOINT, RTL, LAND = range(4)
R_LOOKAHEAD, R_VERTICAL_SPEED, R_LANDED_ALT, R_LANDED_S, R_SPEED_OVERRIDE = range(5)
C_TARGET, C_S, C_ARRIVED, C_HOVER_CLOCK, C_FINISHED, C_LEG_START, C_CARROT, C_YAW = 0, 1, 2, 3, 4, 5, 8, 11
N_CARROT = 12
(G_YAW, G_VERTICAL_ERROR, G_XTRACK, G_CHI, G_LEAD, G_WP_DIST, G_TARGET, G_FINISHED, G_SPEED_CMD, G_REMAINING,
 G_REACHED, G_CARROT_S, G_LEG_LENGTH, G_HOVER_CLOCK, G_KEEPING_STATION) = range(15)
N_GUIDANCE = 15
_MIN_LEG_M = 1e-9


def route_arrays(route: QuadRoute, points_neu: np.ndarray, params: QuadReferenceParams
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``pts``, ``kinds``, ``speeds``, ``radii``, ``hover`` of ``route`` with its resolved ``points_neu``."""
    n = len(route)
    kinds = np.array([float(POINT_KINDS.index(k)) for k in route.kinds])
    radii = np.array([params.acceptance_radius_m if r is None else float(r) for r in route.acceptance_radii_m])
    hover = np.array([route.hover_at(i) for i in range(n)], dtype=np.float64)
    return (np.ascontiguousarray(points_neu, dtype=np.float64), kinds, np.array(route.speeds_mps, dtype=np.float64),
            radii, hover)


def reference_params(params: QuadReferenceParams, speed_override_mps: float | None) -> np.ndarray:
    return np.array([params.lookahead_m, params.vertical_speed_mps, params.landed_altitude_m, params.landed_s,
                     math.nan if speed_override_mps is None else speed_override_mps])


def carrot_state(target: int, s: float, arrived: bool, hover_clock_s: float, finished: bool, leg_start: np.ndarray,
                 carrot: np.ndarray, yaw_rad: float) -> np.ndarray:
    cs = np.zeros(N_CARROT)
    cs[C_TARGET], cs[C_S], cs[C_ARRIVED] = target, s, arrived
    cs[C_HOVER_CLOCK], cs[C_FINISHED] = hover_clock_s, finished
    cs[C_LEG_START:C_LEG_START + 3] = leg_start
    cs[C_CARROT:C_CARROT + 3] = carrot
    cs[C_YAW] = yaw_rad
    return cs


@njit(cache=True)
def _speed(kinds: np.ndarray, speeds: np.ndarray, rp: np.ndarray, i: int) -> float:
    """``QuadReference._speed``: a take-off or landing leg at the vertical speed, else the leg's (or the override)."""
    k = int(kinds[i])
    if k == TAKEOFF or k == LAND:
        return rp[R_VERTICAL_SPEED]
    return speeds[i] if math.isnan(rp[R_SPEED_OVERRIDE]) else rp[R_SPEED_OVERRIDE]


@njit(cache=True)
def _lead_limited_s(rp: np.ndarray, a: np.ndarray, u: np.ndarray, s: float, s_new: float, x: np.ndarray) -> float:
    """``QuadReference.lead_limited_s``."""
    w = x - a
    p = np.dot(u, w)
    h2 = py_max(0.0, np.dot(w, w) - p * p)
    lead2 = rp[R_LOOKAHEAD] ** 2
    if h2 > lead2:
        return s
    s_max = p + math.sqrt(lead2 - h2)
    if s_max <= s:
        return s
    return py_min(s_new, s_max)


@njit(cache=True)
def carrot_step(pts: np.ndarray, kinds: np.ndarray, speeds: np.ndarray, radii: np.ndarray, hover: np.ndarray,
                rp: np.ndarray, cs: np.ndarray, dt_s: float, x: np.ndarray, go: np.ndarray) -> None:
    """``QuadReference.step(dt_s, x)`` then its ``_output``; ``go[G_REACHED]`` is the point reached (-1: none)."""
    n = pts.shape[0]
    reached = -1
    i = int(cs[C_TARGET])
    b = pts[i].copy()
    a = cs[C_LEG_START:C_LEG_START + 3].copy()
    leg = b - a
    length = math.sqrt(np.dot(leg, leg))
    u = leg / length if length > _MIN_LEG_M else np.zeros(3)
    finished = cs[C_FINISHED] != 0.0
    if not finished and cs[C_S] < length:
        s_new = py_min(length, cs[C_S] + _speed(kinds, speeds, rp, i) * dt_s)
        cs[C_S] = _lead_limited_s(rp, a, u, cs[C_S], s_new, x)
        if length - cs[C_S] < 1e-12:
            cs[C_S] = length
    if cs[C_S] >= length:
        cs[C_CARROT:C_CARROT + 3] = b
    else:
        cs[C_CARROT:C_CARROT + 3] = a + u * cs[C_S]
    if not finished and cs[C_S] >= length and int(kinds[i]) == LAND:
        if py_hypot(x[0] - b[0], x[1] - b[1]) <= radii[i] and x[2] <= rp[R_LANDED_ALT]:
            cs[C_HOVER_CLOCK] += dt_s
        if cs[C_HOVER_CLOCK] >= rp[R_LANDED_S] - 1e-9:
            cs[C_ARRIVED] = 1.0
            cs[C_FINISHED] = 1.0
            reached = i
    elif not finished and cs[C_S] >= length:
        d = x - b
        inside = math.sqrt(np.dot(d, d)) <= radii[i]
        arrived = cs[C_ARRIVED] != 0.0
        if not arrived and inside:
            cs[C_ARRIVED] = 1.0
            reached = i
        elif arrived and inside:
            cs[C_HOVER_CLOCK] += dt_s
        if cs[C_ARRIVED] != 0.0 and cs[C_HOVER_CLOCK] >= hover[i] - 1e-9:
            if i + 1 >= n:
                cs[C_FINISHED] = 1.0
            else:
                cs[C_TARGET] = i + 1
                cs[C_LEG_START:C_LEG_START + 3] = b
                cs[C_S] = 0.0
                cs[C_ARRIVED] = 0.0
                cs[C_HOVER_CLOCK] = 0.0
    go[G_REACHED] = reached
    _output(pts, kinds, speeds, rp, cs, x, go)


@njit(cache=True)
def _output(pts: np.ndarray, kinds: np.ndarray, speeds: np.ndarray, rp: np.ndarray, cs: np.ndarray, x: np.ndarray,
            go: np.ndarray) -> None:
    """``QuadReference._output``: the signals about the leg flown now (the next one when a point was just left)."""
    i = int(cs[C_TARGET])
    b = pts[i].copy()
    a = cs[C_LEG_START:C_LEG_START + 3].copy()
    ba = b - a
    length = math.sqrt(np.dot(ba, ba))
    u = (b - a) / length if length > _MIN_LEG_M else np.zeros(3)
    w = x - a
    uw = np.dot(u, w)
    proj = py_min(length, py_max(0.0, uw)) if length > _MIN_LEG_M else 0.0
    closest = a + u * proj
    d = x - closest
    horiz = py_hypot(u[0], u[1])
    if horiz > 1e-9:
        chi = math.atan2(u[1], u[0])
        xtrack = -math.sin(chi) * w[0] + math.cos(chi) * w[1]
    else:
        chi = 0.0
        xtrack = py_hypot(d[0], d[1])
    finished = cs[C_FINISHED] != 0.0
    hovering = finished or (cs[C_ARRIVED] != 0.0 and cs[C_S] >= length)
    lc = cs[C_CARROT:C_CARROT + 3] - x
    xb = x - b
    go[G_YAW] = cs[C_YAW]
    go[G_VERTICAL_ERROR] = d[2]
    go[G_XTRACK] = xtrack
    go[G_CHI] = chi
    go[G_LEAD] = math.sqrt(np.dot(lc, lc))
    go[G_WP_DIST] = math.sqrt(np.dot(xb, xb))
    go[G_TARGET] = i
    go[G_FINISHED] = 1.0 if finished else 0.0
    go[G_SPEED_CMD] = 0.0 if hovering else _speed(kinds, speeds, rp, i)
    go[G_REMAINING] = length - uw if length > _MIN_LEG_M else b[2] - x[2]
    go[G_CARROT_S] = cs[C_S]
    go[G_LEG_LENGTH] = length
    go[G_HOVER_CLOCK] = cs[C_HOVER_CLOCK]
    go[G_KEEPING_STATION] = 1.0 if hovering else 0.0
