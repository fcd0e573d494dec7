"""One step of :class:`uvpilot.guidance.follower.PathFollower`: path following and station keeping.

``PathFollower._follow``: project on the current piece, switch legs by (37)-(39) or the circle,
shift the law's estimate across a switch, then (19) eps_dot, the lookahead (35) and the LOS law
(25)/(34). ``PathFollower._station_step``: the dead band about a loiter point or a held route end
(thrust off inside R, a slow approach from beyond it until inside ``inner_fraction * R``). A route
with no leg is not compiled (the pipeline flies it on the reference follower). Thesis sections
2.4.1 and 3.1, equations (14)-(39).

Per route point j: ``radius[j]`` its acceptance radius (NaN: the switching's), ``need[j]`` how long
to keep station there once reached (0: pass, inf: hold), ``sradius[j]`` the station radius,
``last_index[j]`` and ``station_speed[j]`` the last route waypoint on it and that waypoint's speed.
Follower state ``s``: the ``F_*`` indices. The outputs go into ``o`` at the ``G_*`` indices, the law's
diagnostics after them at ``G_LAW``; the path points reached this step into ``reached`` (their
count in ``o[G_N_REACHED]``).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import los as klos
from uvpilot.kernels.jit import njit
from uvpilot.kernels.lookahead import lookahead
from uvpilot.kernels.path import cross_track, curvature, gamma, project
from uvpilot.kernels.scalar import py_hypot, py_max, py_min, wrap_pi
from uvpilot.kernels.switching import along_track_distance, should_switch
# the layout (follower_layout.py), read as follower's by these kernels and by their callers
from uvpilot.kernels.follower_layout import (  # noqa: F401
    follower_params, start_route, COASTING, FINISHED, FOLLOWING, F_FINISHED, F_PIECE, F_RHO, F_STATION,
    F_ST_ARRIVED, F_ST_COASTING, F_ST_DURATION, F_ST_POINT, G_BETA, G_CURVATURE, G_DELTA, G_EPS, G_EPS_DOT, G_GAMMA,
    G_HEADING_ERROR, G_LAW, G_N_REACHED, G_PIECE, G_PIECE_BEFORE, G_PSI_D, G_REMAINING, G_RHO, G_SPEED_CMD,
    G_SPEED_USED, G_STATUS, G_ST_FINISHED, G_ST_LEFT, G_ST_POINT, G_ST_RADIUS, G_TARGET, G_WP_DIST, N_OUT, N_STATE,
    STATION, S_APPROACH_SPEED, S_INNER_FRACTION)

__all__ = ["follow_step", "follower_params", "start_route", "FOLLOWING", "FINISHED", "STATION", "COASTING"]


@njit(cache=True)
def _reach(o: np.ndarray, reached: np.ndarray, j: int) -> None:
    n = int(o[G_N_REACHED])
    reached[n] = j
    o[G_N_REACHED] = n + 1


@njit(cache=True)
def _station_step(pts: np.ndarray, need: np.ndarray, sradius: np.ndarray, last_index: np.ndarray,
                  station_speed: np.ndarray, station_p: np.ndarray, s: np.ndarray, t_s: float, px: float, py: float,
                  heading_rad: float, o: np.ndarray, reached: np.ndarray) -> int:
    """``PathFollower._station_step`` while the station is kept; -1 when its time is over and the
    caller goes on (the last point: finished; else following from the station point)."""
    j = int(s[F_ST_POINT])
    qx, qy = pts[j, 0], pts[j, 1]
    radius = sradius[j]
    d = py_hypot(qx - px, qy - py)
    if math.isnan(s[F_ST_ARRIVED]) and d <= radius:
        s[F_ST_ARRIVED] = t_s
        s[F_ST_COASTING] = 1.0
        _reach(o, reached, j)
    duration = s[F_ST_DURATION]
    if not math.isnan(s[F_ST_ARRIVED]) and t_s - s[F_ST_ARRIVED] >= duration:
        s[F_STATION] = 0.0
        return -1
    if s[F_ST_COASTING] != 0.0 and d > radius:
        s[F_ST_COASTING] = 0.0
    elif s[F_ST_COASTING] == 0.0 and d <= station_p[S_INNER_FRACTION] * radius:
        s[F_ST_COASTING] = 1.0
    last = j == pts.shape[0] - 1
    finished = last and not math.isnan(s[F_ST_ARRIVED]) and math.isinf(duration)
    if finished:
        s[F_FINISHED] = 1.0
    coasting = s[F_ST_COASTING] != 0.0
    heading = wrap_pi(heading_rad) if coasting else math.atan2(qy - py, qx - px)
    o[G_PSI_D] = heading
    o[G_EPS] = 0.0
    o[G_GAMMA] = heading
    o[G_DELTA] = 0.0
    o[G_BETA] = 0.0
    o[G_TARGET] = last_index[j]
    o[G_SPEED_CMD] = 0.0 if coasting else py_min(station_p[S_APPROACH_SPEED], station_speed[j])
    o[G_WP_DIST] = d
    o[G_REMAINING] = d
    o[G_CURVATURE] = 0.0
    o[G_ST_FINISHED] = 1.0 if finished else 0.0
    o[G_ST_POINT] = j
    o[G_ST_RADIUS] = radius
    o[G_ST_LEFT] = math.inf if math.isnan(s[F_ST_ARRIVED]) else duration - (t_s - s[F_ST_ARRIVED])
    o[G_STATUS] = COASTING if coasting else STATION
    return COASTING if coasting else STATION


@njit(cache=True)
def _begin_station(s: np.ndarray, j: int, duration: float) -> None:
    s[F_STATION] = 1.0
    s[F_ST_POINT] = j
    s[F_ST_DURATION] = duration
    s[F_ST_ARRIVED] = math.nan
    s[F_ST_COASTING] = 0.0


@njit(cache=True)
def follow_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
                sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
                law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                s: np.ndarray, law_s: np.ndarray, t_s: float, dt_s: float, px: float, py: float, vx: float,
                vy: float, heading_rad: float, o: np.ndarray, reached: np.ndarray) -> int:
    """``PathFollower.step`` on a route with a leg: the status (``FOLLOWING``, ``FINISHED``: the last
    point passed, the caller builds that output; ``STATION``/``COASTING``: keeping station)."""
    o[G_N_REACHED] = 0.0
    o[G_ST_FINISHED] = 0.0
    n_pieces = pts.shape[0] - 1
    while True:  # at most: a station's end, a leg with its switches, the next station begun
        if s[F_STATION] != 0.0:
            status = _station_step(pts, need, sradius, last_index, station_speed, station_p, s, t_s, px, py,
                                   heading_rad, o, reached)
            if status >= 0:
                return status
            j = int(s[F_ST_POINT])
            if j == n_pieces:
                s[F_FINISHED] = 1.0
                o[G_PIECE] = n_pieces - 1
                o[G_STATUS] = FINISHED
                return FINISHED
            s[F_PIECE] = j
            s[F_RHO] = 0.0
            klos.law_reset(law_p, law_s)  # a fresh leg from the station point (the lookahead is memoryless)
        piece = int(s[F_PIECE])
        o[G_PIECE_BEFORE] = piece
        rho = project(kind, pts, chords, lengths, coef, piece, px, py, s[F_RHO])
        eps_before = cross_track(kind, pts, chords, coef, piece, px, py, rho)
        switched = False
        to_station = False
        while True:
            j = piece + 1
            passed = should_switch(switch_p, px, py, pts[piece, 0], pts[piece, 1], pts[j, 0], pts[j, 1], radius[j])
            if need[j] > 0:
                inside = py_hypot(px - pts[j, 0], py - pts[j, 1]) <= sradius[j]
                if inside or passed:
                    _begin_station(s, j, need[j])
                    to_station = True
                break
            if not passed:
                break
            _reach(o, reached, j)
            if piece + 1 == n_pieces:
                s[F_FINISHED] = 1.0
                o[G_PIECE] = piece
                o[G_STATUS] = FINISHED
                return FINISHED
            piece += 1
            rho = project(kind, pts, chords, lengths, coef, piece, px, py, 0.0)
            switched = True
        if to_station:
            s[F_PIECE] = piece  # PathFollower keeps the piece it was on; its rho is not kept
            continue
        break
    s[F_PIECE] = piece
    s[F_RHO] = rho
    k = piece
    eps = cross_track(kind, pts, chords, coef, k, px, py, rho)
    if switched:
        klos.law_shift_path(law, law_s, eps - eps_before)
    g = gamma(kind, pts, chords, coef, k, rho)
    eps_dot = -vx * math.sin(g) + vy * math.cos(g)  # (19)
    speed = py_max(py_hypot(vx, vy), min_speed_mps)
    delta = lookahead(look_p, eps, eps_dot)
    d = o[G_LAW:]
    psi_d = klos.law_step(law, law_p, law_s, dt_s, eps, speed, delta, g, d)
    wx, wy = pts[k + 1, 0], pts[k + 1, 1]
    ax, ay = pts[k, 0], pts[k, 1]
    o[G_STATUS] = FOLLOWING
    o[G_PIECE] = k
    o[G_PSI_D] = psi_d
    o[G_EPS] = eps
    o[G_GAMMA] = wrap_pi(g)
    o[G_DELTA] = delta
    o[G_BETA] = d[klos.D_BETA_HAT] if law == klos.ALOS else 0.0
    o[G_TARGET] = target_of_piece[k]
    o[G_SPEED_CMD] = speed_of_piece[k]
    o[G_WP_DIST] = py_hypot(px - wx, py - wy)
    o[G_REMAINING] = py_hypot(wx - ax, wy - ay) - along_track_distance(px, py, ax, ay, wx, wy)
    o[G_CURVATURE] = curvature(kind, chords, coef, k, rho)
    o[G_RHO] = rho
    o[G_EPS_DOT] = eps_dot
    o[G_SPEED_USED] = speed
    o[G_HEADING_ERROR] = wrap_pi(psi_d - heading_rad)
    return FOLLOWING
