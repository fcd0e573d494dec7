"""Waypoint switching's parameters as :mod:`uvpilot.kernels.switching`'s kernels read them.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.guidance.params import SwitchingParams

__all__ = ["ALONG_TRACK", "CIRCLE", "switching_params"]

ALONG_TRACK, CIRCLE = 0, 1
_CODES = {"along_track": ALONG_TRACK, "circle": CIRCLE}
# parameters: kind, switch_distance_m, acceptance_radius_m
W_KIND, W_SWITCH_DISTANCE, W_ACCEPTANCE_RADIUS = range(3)

_TINY_M = 1e-9


def switching_params(params: SwitchingParams) -> np.ndarray:
    return np.array([_CODES[params.kind], params.switch_distance_m, params.acceptance_radius_m], dtype=np.float64)
