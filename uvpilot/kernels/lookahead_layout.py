"""The lookahead laws' parameters as :func:`uvpilot.kernels.lookahead.lookahead` reads them.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.guidance.params import LookaheadParams

__all__ = ["lookahead_params"]

# parameters: time_varying (0/1), delta_m, min_m, max_m, k_e1, k_e2
L_TIME_VARYING, L_DELTA, L_MIN, L_MAX, L_K_E1, L_K_E2 = range(6)


def lookahead_params(params: LookaheadParams) -> np.ndarray:
    return np.array([1.0 if params.time_varying else 0.0, params.delta_m, params.min_m, params.max_m,
                     params.k_e1, params.k_e2], dtype=np.float64)
