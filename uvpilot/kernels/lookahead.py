"""The lookahead laws of :mod:`uvpilot.guidance.lookahead`: constant, or the time-varying (35)."""

from __future__ import annotations

import math

import numpy as np

from uvpilot.guidance.params import LookaheadParams
from uvpilot.kernels.jit import njit

__all__ = ["lookahead_params", "lookahead"]

# parameters: time_varying (0/1), delta_m, min_m, max_m, k_e1, k_e2
L_TIME_VARYING, L_DELTA, L_MIN, L_MAX, L_K_E1, L_K_E2 = range(6)


def lookahead_params(params: LookaheadParams) -> np.ndarray:
    return np.array([1.0 if params.time_varying else 0.0, params.delta_m, params.min_m, params.max_m,
                     params.k_e1, params.k_e2], dtype=np.float64)


@njit(cache=True)
def lookahead(p: np.ndarray, eps_m: float, eps_dot_mps: float) -> float:
    """``ConstantLookahead.step`` or ``TimeVaryingLookahead.step``:
    (35) Delta_d = (Delta_max - Delta_min) exp(-(K_e1 eps^2 + K_e2 eps_dot^2)) + Delta_min."""
    if p[L_TIME_VARYING] == 0.0:
        return p[L_DELTA]
    exponent = p[L_K_E1] * eps_m * eps_m + p[L_K_E2] * eps_dot_mps * eps_dot_mps
    return (p[L_MAX] - p[L_MIN]) * math.exp(-exponent) + p[L_MIN]
