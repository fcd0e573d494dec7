"""The USV GNC step's arrays as :mod:`uvpilot.kernels.gnc`'s kernels read them: the law codes, the
pipeline state (``P_*``), the outputs (``O_*``, the follower's ``G_*`` at the front) and the packing of
a route's and the laws' arrays into one blob (:func:`pack_segments`, :func:`views`).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.kernels import control_layout as kc
from uvpilot.kernels import follower_layout as kf

__all__ = ["N_OUT"]

#: the heading law of a step: the los-heading cascade (:func:`gnc_step`), adaptive-ftc (:func:`aftc_gnc_step`),
#: the 4.4 surge-steering law of lpv-ftc and lpv-lqr (:func:`lpv_gnc_step`, which commands the surge force too),
#: or a 3.2 Serret-Frenet rudder law (:func:`sf_gnc_step`)
LOS_HEADING, ADAPTIVE_FTC, LPV_FTC, SF_CONTROL = 0, 1, 2, 3

P_OVERRIDE, P_OVERRIDE_BASE, P_PROGRAMMED = range(3)
N_STATE = 3

O_TAU_U = kf.N_OUT
O_TAU_R = O_TAU_U + 1
O_STEERING = O_TAU_U + 2
O_THROTTLE = O_TAU_U + 3
O_CONTROL = O_TAU_U + 4
N_OUT = O_CONTROL + kc.N_DIAG


# gnc_step_packed's float segments, in ``f``'s order; ``ints`` holds the route kind, the law and
# then each segment's start (and the last one's end)
F_SEGMENTS = ("pts", "chords", "lengths", "coef", "radius", "target_of_piece", "speed_of_piece", "need", "sradius",
              "last_index", "station_speed", "station_p", "law_p", "look_p", "switch_p", "ctrl_p", "min_speed")
(F_PTS, F_CHORDS, F_LENGTHS, F_COEF, F_RADIUS, F_TARGET, F_SPEED, F_NEED, F_SRADIUS, F_LAST, F_STATION_SPEED,
 F_STATION_P, F_LAW_P, F_LOOK_P, F_SWITCH_P, F_CTRL_P, F_MIN_SPEED) = range(len(F_SEGMENTS))
#: the states' segments in ``s``: the pipeline's, the follower's, the law's, the controller's
S_SEGMENTS = ("pipe_s", "fol_s", "law_s", "ctrl_s")
I_KIND, I_LAW, I_F = 0, 1, 2


def pack_segments(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """One float64 array holding ``arrays`` end to end, and the segment starts (then the end)."""
    flat = [np.ascontiguousarray(a, dtype=np.float64).ravel() for a in arrays]
    starts = np.zeros(len(flat) + 1, dtype=np.int64)
    np.cumsum([len(a) for a in flat], out=starts[1:])
    return (np.concatenate(flat) if flat else np.zeros(0)), starts


def views(blob: np.ndarray, starts: np.ndarray) -> list[np.ndarray]:
    """The segments of :func:`pack_segments`, as 1-D views into ``blob``."""
    return [blob[starts[i]:starts[i + 1]] for i in range(len(starts) - 1)]
