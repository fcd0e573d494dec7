"""The adaptive-ftc law's arrays as :mod:`uvpilot.kernels.adaptive_ftc`'s kernels read them: the
law's parameters ``p`` (``A_*``), state ``s`` (``S_*``) and diagnostics (:data:`DIAG_KEYS`), the
decider's ``dp`` (``DP_*``) and ``ds`` (``DS_*``), and the functions that pack them from a design.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["aftc_params", "aftc_state", "decider_params", "decider_state", "DIAG_KEYS"]

(A_K_E, A_K_PSI, A_K_R, A_F_E, A_F_PSI, A_F_R, A_BPE, A_U_MAX, A_Z_LIMIT, A_PHI00, A_PHI01, A_PHI10, A_PHI11,
 A_GAM0, A_GAM1, A_PE0, A_PE1, A_PE2, A_K_P, A_K_D, A_F_LO, A_F_HI, A_F0, A_DT) = range(24)
N_PARAMS = 24

S_Z, S_TARGET_SET, S_Z_HAT, S_PSI_HAT, S_R_HAT, S_LAST, S_F_HAT, S_E_PREV_SET, S_E_PREV0, S_E_PREV1, S_E_PREV2 = \
    range(11)
N_STATE = 11

(D_TAU_R, D_U_BC, D_U_AD, D_F_HAT, D_HEADING_ERROR, D_E_Z, D_E_PSI, D_E_R, D_SATURATED, D_PROJECTED,
 D_INPUT_VALID) = range(11)
N_DIAG = 11
#: the reference's diagnostics keys, in ``D_*`` order
DIAG_KEYS = ("tau_r_nm", "u_bc_nm", "u_ad_nm", "f_hat_nm", "heading_error_rad", "e_z", "e_psi_rad", "e_r_rad_s",
             "saturated", "projection_active", "input_valid")

DP_NOMINAL, DP_FULL_SCALE, DP_DETECT, DP_CLEAR, DP_HOLD_S = range(5)
N_DECIDER_PARAMS = 5
#: detected (1/0), how long the changing condition has held (s), the last deviation, the last estimate
#: taken (NaN before the first: the fault report's value)
DS_DETECTED, DS_HELD_S, DS_DEVIATION, DS_ESTIMATE = range(4)
N_DECIDER_STATE = 4


def aftc_params(controller, dt_s: float) -> np.ndarray:
    """The numbers of an :class:`AdaptiveFtcController` (its gains, limits, estimator) with the target
    model's zero-order hold for ``dt_s`` (``NomotoModel.discretize``, what the reference caches per dt)."""
    est = controller.estimator
    if est.n_fault != 1 or est.n_error != 3:
        raise ValueError(f"the compiled adaptive-ftc law estimates one fault from three errors, "
                         f"not {est.n_fault} from {est.n_error}")
    phi, gam = controller.model.discretize(dt_s)
    k, f = controller.gains.k_row, controller.gains.f_row
    pe = est.error_weights[:, 0]
    k_p, k_d, lo, hi = est.channel_params()
    f0 = float(np.clip(0.0, lo[0], hi[0]))  # AdaptiveFaultEstimator.reset(): 0 clipped to the interval
    p = np.array([k[0], k[1], k[2], f[0], f[1], f[2], controller.fault_input_gain, controller.params.max_moment_nm,
                  controller.params.integral_limit_rad_s, phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], gam[0, 0],
                  gam[1, 0], pe[0], pe[1], pe[2], k_p[0], k_d[0], lo[0], hi[0], f0, dt_s],
                 dtype=np.float64)
    assert p.shape == (N_PARAMS,)
    return p


def aftc_state() -> np.ndarray:
    return np.zeros(N_STATE)


def decider_params(channel, params) -> np.ndarray:
    """A :class:`FaultChannel` and :class:`FaultDecisionParams` as ``DP_*``."""
    return np.array([channel.nominal, channel.full_scale, params.detect_fraction, params.clear_fraction,
                     params.hold_s], dtype=np.float64)


def decider_state() -> np.ndarray:
    s = np.zeros(N_DECIDER_STATE)
    s[DS_ESTIMATE] = math.nan
    return s
