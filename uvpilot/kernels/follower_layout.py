"""The path follower's arrays as :mod:`uvpilot.kernels.follower`'s kernels read them: its state
(``F_*``), its outputs (``G_*``, the LOS law's diagnostics after them at ``G_LAW``), the station
parameters (``S_*``) and the functions that fill them from a route's guidance.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uvpilot.kernels import los_layout as klos
from uvpilot.kernels.lookahead_layout import lookahead_params
from uvpilot.kernels.switching_layout import switching_params

__all__ = ["follower_params", "start_route", "FOLLOWING", "FINISHED", "STATION", "COASTING"]

F_PIECE, F_RHO, F_FINISHED, F_STATION, F_ST_POINT, F_ST_DURATION, F_ST_ARRIVED, F_ST_COASTING = range(8)
N_STATE = 8

#: what a step did: followed the path, passed the last point, kept station thrusting, or coasting
FOLLOWING, FINISHED, STATION, COASTING = 0, 1, 2, 3

(G_STATUS, G_PIECE_BEFORE, G_PIECE, G_PSI_D, G_EPS, G_GAMMA, G_DELTA, G_BETA, G_TARGET, G_SPEED_CMD,
 G_WP_DIST, G_REMAINING, G_CURVATURE, G_RHO, G_EPS_DOT, G_SPEED_USED, G_HEADING_ERROR, G_N_REACHED,
 G_ST_FINISHED, G_ST_POINT, G_ST_RADIUS, G_ST_LEFT) = range(22)
G_LAW = 22
N_OUT = G_LAW + klos.N_DIAG

# station parameters
S_APPROACH_SPEED, S_INNER_FRACTION = range(2)


def follower_params(guidance: Any, station: Any) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, float]:
    """A follower's numbers as :func:`follow_step` takes them after the route's tables: (station_p, the law's
    code, law_p, look_p, switch_p, min_speed_mps), from its :class:`uvpilot.guidance.params.GuidanceParams`
    (a law with a twin: :data:`uvpilot.kernels.los.LAW_CODES`) and
    :class:`uvpilot.guidance.follower.StationParams`."""
    station_p = np.array([station.approach_speed_mps, station.inner_fraction], dtype=np.float64)
    return (station_p, klos.LAW_CODES[guidance.law], klos.law_params(guidance), lookahead_params(guidance.lookahead),
            switching_params(guidance.switching), float(guidance.min_speed_mps))


def start_route(s: np.ndarray, start_station_s: float) -> None:
    """The follower state ``s`` at a route's start (``PathFollower.reset``): no station reached yet, and a
    loiter or hold of ``start_station_s`` on the start point kept from the first step."""
    s[:] = 0.0
    s[F_ST_ARRIVED] = math.nan
    if start_station_s > 0:
        s[F_STATION] = 1.0
        s[F_ST_POINT] = 0.0
        s[F_ST_DURATION] = start_station_s
