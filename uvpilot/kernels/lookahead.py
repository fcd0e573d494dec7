"""The lookahead laws of :mod:`uvpilot.guidance.lookahead`: constant, or the time-varying (35)."""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
# the layout (lookahead_layout.py), read as lookahead's by these kernels and by their callers
from uvpilot.kernels.lookahead_layout import (  # noqa: F401
    lookahead_params, L_DELTA, L_K_E1, L_K_E2, L_MAX, L_MIN, L_TIME_VARYING)

__all__ = ["lookahead_params", "lookahead"]


@njit(cache=True)
def lookahead(p: np.ndarray, eps_m: float, eps_dot_mps: float) -> float:
    """``ConstantLookahead.step`` or ``TimeVaryingLookahead.step``:
    (35) Delta_d = (Delta_max - Delta_min) exp(-(K_e1 eps^2 + K_e2 eps_dot^2)) + Delta_min."""
    if p[L_TIME_VARYING] == 0.0:
        return p[L_DELTA]
    exponent = p[L_K_E1] * eps_m * eps_m + p[L_K_E2] * eps_dot_mps * eps_dot_mps
    return (p[L_MAX] - p[L_MIN]) * math.exp(-exponent) + p[L_MIN]
