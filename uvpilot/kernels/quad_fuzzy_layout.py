"""quad-fuzzy's arrays as :mod:`uvpilot.kernels.quad_fuzzy`'s kernels read them: its parameters ``fp``
(``F_*``), its scalar state (``S_*``), its diagnostics (``D_*``), the rule table (:func:`rule_consequents`)
and the placeholders another law passes in their place (:func:`placeholders`).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.control.fuzzy_gain import OUTPUT_LABELS, RULE_TABLE

__all__ = ["F_ERROR_MAX", "F_D_ERROR_MAX", "F_GAIN_MIN", "F_GAIN_MAX", "F_EKF_PERIOD", "F_R", "F_Q",
           "F_IN_HW_MIN", "F_IN_HW_MAX", "F_OUT_HW_MIN", "F_OUT_HW_MAX", "F_TWO", "F_TARGET_E_MAX",
           "F_TARGET_DE_MAX", "N_FP", "S_STEPS", "S_KAPPA", "N_FS", "N_DIAG", "D_WRENCH", "D_PWM_RAW", "D_ERROR",
           "D_INTEGRAL", "D_GAIN_FACTOR", "D_REGULATION", "D_FALLBACK", "D_EKF_UPDATED", "D_EKF_TARGET",
           "D_MODEL_ERROR", "placeholders", "rule_consequents"]

# fp: per channel (3 each) the input scale factors and the gain bounds of (113), then scalars
F_ERROR_MAX, F_D_ERROR_MAX, F_GAIN_MIN, F_GAIN_MAX = 0, 3, 6, 9
(F_EKF_PERIOD, F_R, F_Q, F_IN_HW_MIN, F_IN_HW_MAX, F_OUT_HW_MIN, F_OUT_HW_MAX, F_TWO, F_TARGET_E_MAX,
 F_TARGET_DE_MAX) = range(12, 22)
N_FP = 22
S_STEPS, S_KAPPA = 0, 1
N_FS = 4
# diag: the baseline law's (wrench, raw PWM, eps, integral), then per channel
D_WRENCH, D_PWM_RAW, D_ERROR, D_INTEGRAL = 0, 4, 8, 12
D_GAIN_FACTOR, D_REGULATION, D_FALLBACK, D_EKF_UPDATED, D_EKF_TARGET, D_MODEL_ERROR = 16, 19, 22, 25, 28, 31
N_DIAG = 34


def rule_consequents() -> np.ndarray:
    """``cons``: Table 4.2 flat (row ``|de|``, column ``|e|``), the index of each rule's output set, int64 (25,)."""
    return np.array([OUTPUT_LABELS.index(c) for row in RULE_TABLE for c in row], dtype=np.int64)


def placeholders() -> tuple:
    """Arrays of :func:`uvpilot.kernels.quad_fuzzy.fuzzy_step`'s types from ``K`` to ``model`` (its arguments after the PWM), all zeros:
    what :func:`uvpilot.kernels.quad_loop.fly` takes in their place for another law."""
    return (np.zeros((4, 16)), np.zeros((4, 16)), np.zeros((4, 4)), np.zeros((4, 12)), np.zeros((16, 16)),
            np.zeros((16, 4)), np.zeros(N_FP), np.zeros(25, dtype=np.int64), np.zeros(N_FS), np.zeros((3, 42)),
            np.zeros((3, 42)), np.zeros((3, 42, 42)), np.zeros(4), np.zeros(4), np.zeros(16))
