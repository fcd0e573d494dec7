"""The fixed-wing's LOS waypoint guidance on the compiled path follower: :func:`guidance_step`.

The fixed-wing pipeline flies the boats' :class:`uvpilot.guidance.follower.PathFollower`, whose
compiled twin is :func:`uvpilot.kernels.follower.follow_step`; :func:`guidance_step` is that step as
the aircraft calls it (its position and ground velocity, the course as the heading), so that it has
its own compiled entry point, warmed by :func:`warm`.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import follower as kf
from uvpilot.kernels import los as klos
from uvpilot.kernels.jit import njit

__all__ = ["guidance_step", "warm"]


@njit(cache=True)
def guidance_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                  radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
                  sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
                  law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                  s: np.ndarray, law_s: np.ndarray, t_s: float, dt_s: float, north_m: float, east_m: float,
                  vn_mps: float, ve_mps: float, o: np.ndarray, reached: np.ndarray) -> int:
    """``PathFollower.step(t_s, dt_s, [n, e], [vn, ve], atan2(ve, vn))`` on a packed route with a leg
    (:func:`uvpilot.kernels.follower.follow_step`'s arguments and status)."""
    return kf.follow_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need, sradius,
                          last_index, station_speed, station_p, law, law_p, look_p, switch_p, min_speed_mps, s, law_s,
                          t_s, dt_s, north_m, east_m, vn_mps, ve_mps, math.atan2(ve_mps, vn_mps), o, reached)


def warm() -> None:
    """Compile (or load) :func:`guidance_step` with the types the compiled follower calls it with."""
    from uvpilot.kernels.path import STRAIGHT

    pts = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
    chords = np.array(np.diff(pts, axis=0), order="C")
    lengths = np.hypot(chords[:, 0], chords[:, 1])
    coef = np.zeros((2, 8))
    law_p = np.array([0.2, 100.0, 2.1, -0.3, 0.3])
    look_p = np.array([1.0, 400.0, 200.0, 600.0, 400.0, 1.0])
    s = np.zeros(kf.N_STATE)
    s[kf.F_ST_ARRIVED] = math.nan
    for law in (klos.LOS, klos.ILOS, klos.ALOS):
        law_s = klos.law_state()
        klos.law_reset(law_p, law_s)
        guidance_step(STRAIGHT, pts, chords, lengths, coef, np.full(3, math.nan), np.array([0.0, 1.0]),
                      np.array([100.0, 100.0]), np.zeros(3), np.full(3, 400.0), np.array([-1.0, 0.0, 1.0]),
                      np.ones(3), np.array([0.5, 0.5]), law, law_p, look_p, np.array([0.0, 60.0, 3.0]), 0.05,
                      s.copy(), law_s, 0.02, 0.02, 1.0, 0.5, 100.0, 1.0, np.zeros(kf.N_OUT), np.zeros(4))
