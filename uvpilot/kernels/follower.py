"""One step of :class:`uvpilot.guidance.follower.PathFollower` on a route without station keeping.

``PathFollower._follow``: project on the current piece, switch legs by (37)-(39) or the circle,
shift the law's estimate across a switch, then (19) eps_dot, the lookahead (35) and the LOS law
(25)/(34). Routes with a loiter, a held end or no leg are not compiled (the pipeline flies them
on the reference follower). Thesis sections 2.4.1 and 3.1, equations (14)-(39).

Follower state ``s``: ``F_PIECE``, ``F_RHO``, ``F_FINISHED``. The outputs go into ``o`` at the ``G_*``
indices, the law's diagnostics after them at ``G_LAW`` (:mod:`uvpilot.kernels.los`'s ``D_*``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvpilot.kernels import los as klos
from uvpilot.kernels.lookahead import lookahead
from uvpilot.kernels.path import cross_track, curvature, gamma, project
from uvpilot.kernels.scalar import py_hypot, py_max, wrap_pi
from uvpilot.kernels.switching import along_track_distance, should_switch

__all__ = ["follow_step", "FOLLOWING", "FINISHED"]

F_PIECE, F_RHO, F_FINISHED = range(3)
N_STATE = 3

FOLLOWING, FINISHED = 0, 1

(G_STATUS, G_PIECE_BEFORE, G_PIECE, G_PSI_D, G_EPS, G_GAMMA, G_DELTA, G_BETA, G_TARGET, G_SPEED_CMD,
 G_WP_DIST, G_REMAINING, G_CURVATURE, G_RHO, G_EPS_DOT, G_SPEED_USED, G_HEADING_ERROR) = range(17)
G_LAW = 17
N_OUT = G_LAW + klos.N_DIAG


@njit(cache=True)
def follow_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray,
                law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                s: np.ndarray, law_s: np.ndarray, t_s: float, dt_s: float, px: float, py: float, vx: float,
                vy: float, heading_rad: float, o: np.ndarray) -> int:
    """``PathFollower._follow`` (no station): FOLLOWING with the guidance outputs in ``o``, or FINISHED
    after the last point is passed (``o[G_PIECE]`` the last piece; the caller builds that output)."""
    n_pieces = pts.shape[0] - 1
    piece = int(s[F_PIECE])
    o[G_PIECE_BEFORE] = piece
    rho = project(kind, pts, chords, lengths, coef, piece, px, py, s[F_RHO])
    eps_before = cross_track(kind, pts, chords, coef, piece, px, py, rho)
    switched = False
    while True:
        j = piece + 1
        passed = should_switch(switch_p, px, py, pts[piece, 0], pts[piece, 1], pts[j, 0], pts[j, 1], radius[j])
        if not passed:
            break
        if piece + 1 == n_pieces:
            s[F_FINISHED] = 1.0
            o[G_PIECE] = piece
            o[G_STATUS] = FINISHED
            return FINISHED
        piece += 1
        rho = project(kind, pts, chords, lengths, coef, piece, px, py, 0.0)
        switched = True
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
