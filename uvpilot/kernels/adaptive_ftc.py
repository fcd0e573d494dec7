"""The adaptive-ftc law's per-step algebra on flat arrays: :class:`uvpilot.control.adaptive_ftc.AdaptiveFtcController`
(the normal law (157), the target model (160)-(161) with the saturation deficit, the input (162)/(177))
with its fault estimator :class:`uvpilot.fdd.adaptive_fault_estimator.AdaptiveFaultEstimator` (166), and
the detection of :class:`uvpilot.fdd.fault_decision.FaultDecider` on its one channel.

The designs (K, F, P of :func:`uvpilot.control.adaptive_ftc.design_gains`, the zero-order hold of the
Nomoto model for dt) stay Python-side: :func:`aftc_params` packs them once into ``p`` (``A_*``); the
law's state is ``s`` (``S_*``), its diagnostics go into ``d`` in :data:`DIAG_KEYS` order. The decider's
parameters are ``dp`` (``DP_*``) and its state ``ds`` (``DS_*``).

Each kernel repeats its reference's floating-point operations in order; the two small products the
reference leaves to numpy (``K @ x_a``, ``e @ P E``) are summed left to right, as numpy does for
vectors of three.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_max, py_min, wrap_pi
# the layout (adaptive_ftc_layout.py), read as adaptive_ftc's by these kernels and by their callers
from uvpilot.kernels.adaptive_ftc_layout import (  # noqa: F401
    aftc_params, aftc_state, decider_params, decider_state, A_BPE, A_DT, A_F0, A_F_E, A_F_HI, A_F_LO, A_F_PSI,
    A_F_R, A_GAM0, A_GAM1, A_K_D, A_K_E, A_K_P, A_K_PSI, A_K_R, A_PE0, A_PE1, A_PE2, A_PHI00, A_PHI01, A_PHI10,
    A_PHI11, A_U_MAX, A_Z_LIMIT, DIAG_KEYS, DP_CLEAR, DP_DETECT, DP_FULL_SCALE, DP_HOLD_S, DP_NOMINAL, DS_DETECTED,
    DS_DEVIATION, DS_ESTIMATE, DS_HELD_S, D_E_PSI, D_E_R, D_E_Z, D_F_HAT, D_HEADING_ERROR, D_INPUT_VALID,
    D_PROJECTED, D_SATURATED, D_TAU_R, D_U_AD, D_U_BC, N_DECIDER_PARAMS, N_DECIDER_STATE, N_DIAG, N_PARAMS, N_STATE,
    S_E_PREV0, S_E_PREV1, S_E_PREV2, S_E_PREV_SET, S_F_HAT, S_LAST, S_PSI_HAT, S_R_HAT, S_TARGET_SET, S_Z, S_Z_HAT)

__all__ = ["aftc_params", "aftc_state", "aftc_reset", "aftc_step", "decider_params", "decider_state",
           "decider_reset", "decider_step", "DIAG_KEYS"]


@njit(cache=True)
def aftc_reset(p: np.ndarray, s: np.ndarray) -> None:
    """``AdaptiveFtcController.reset()``: no integral, no target model yet, f_hat at its start, no e(k-1)."""
    s[:] = 0.0
    s[S_F_HAT] = p[A_F0]


@njit(cache=True)
def aftc_step(p: np.ndarray, s: np.ndarray, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float,
              d: np.ndarray) -> float:
    """``AdaptiveFtcController.step``: the yaw moment (177), limited to +-u_max; ``p`` must be packed for
    this ``dt_s``. A non-finite input holds the last moment with ``input_valid`` 0 (only ``tau_r``,
    ``f_hat`` and ``input_valid`` are then set, the others NaN, as the reference's shorter mapping)."""
    if not (math.isfinite(psi_d_rad) and math.isfinite(psi_rad) and math.isfinite(r_rad_s)):
        d[:] = math.nan
        d[D_TAU_R] = s[S_LAST]
        d[D_F_HAT] = s[S_F_HAT]
        d[D_INPUT_VALID] = 0.0
        return s[S_LAST]
    z = s[S_Z]
    if s[S_TARGET_SET] == 0.0:  # the target model starts where the plant is: e(0) = 0
        s[S_Z_HAT], s[S_PSI_HAT], s[S_R_HAT] = z, psi_rad, r_rad_s
        s[S_TARGET_SET] = 1.0
    z_hat, psi_hat, r_hat = s[S_Z_HAT], s[S_PSI_HAT], s[S_R_HAT]
    e0 = z - z_hat
    e1 = wrap_pi(psi_rad - psi_hat)
    e2 = r_rad_s - r_hat
    # (166) over one sample, AdaptiveFaultEstimator.step
    if s[S_E_PREV_SET] == 0.0:
        de0 = de1 = de2 = 0.0
    else:
        de0, de1, de2 = e0 - s[S_E_PREV0], e1 - s[S_E_PREV1], e2 - s[S_E_PREV2]
    s[S_E_PREV0], s[S_E_PREV1], s[S_E_PREV2] = e0, e1, e2
    s[S_E_PREV_SET] = 1.0
    pe0, pe1, pe2 = p[A_PE0], p[A_PE1], p[A_PE2]
    xi_pe = (e0 * pe0 + e1 * pe1 + e2 * pe2) * dt_s + p[A_K_D] * (de0 * pe0 + de1 * pe1 + de2 * pe2)
    raw = s[S_F_HAT] + p[A_K_P] * xi_pe
    lo, hi = p[A_F_LO], p[A_F_HI]
    f_hat = lo if raw < lo else hi if raw > hi else raw  # np.clip
    s[S_F_HAT] = f_hat
    projected = raw != f_hat

    eps = wrap_pi(psi_d_rad - psi_rad)
    eps_hat = wrap_pi(psi_d_rad - psi_hat)
    k_e, k_psi, k_r = p[A_K_E], p[A_K_PSI], p[A_K_R]
    u_bc = k_e * z + k_psi * -eps + k_r * r_rad_s  # (157)
    bpe = p[A_BPE]
    r_target = (k_e * z_hat + k_psi * -eps_hat + k_r * r_hat) - bpe * f_hat  # r(t) of (176)
    u = r_target + (p[A_F_E] * e0 + p[A_F_PSI] * e1 + p[A_F_R] * e2)  # (162)
    u_max = p[A_U_MAX]
    tau = py_min(u_max, py_max(-u_max, u))
    saturated = tau != u

    # the target model (161) over one period, driven with the saturation deficit
    tau_hat = r_target + bpe * f_hat + (tau - u)
    psi_next = (p[A_PHI00] * psi_hat + p[A_PHI01] * r_hat) + p[A_GAM0] * tau_hat
    r_next = (p[A_PHI10] * psi_hat + p[A_PHI11] * r_hat) + p[A_GAM1] * tau_hat
    lim = p[A_Z_LIMIT]
    freeze = saturated and k_e * eps * u > 0.0
    if not freeze:
        s[S_Z] = py_min(lim, py_max(-lim, z + eps * dt_s))
        s[S_Z_HAT] = py_min(lim, py_max(-lim, z_hat + eps_hat * dt_s))
    s[S_PSI_HAT] = wrap_pi(psi_next)
    s[S_R_HAT] = r_next
    s[S_LAST] = tau
    d[D_TAU_R] = tau
    d[D_U_BC] = u_bc
    d[D_U_AD] = u - u_bc
    d[D_F_HAT] = f_hat
    d[D_HEADING_ERROR] = eps
    d[D_E_Z] = e0
    d[D_E_PSI] = e1
    d[D_E_R] = e2
    d[D_SATURATED] = 1.0 if saturated else 0.0
    d[D_PROJECTED] = 1.0 if projected else 0.0
    d[D_INPUT_VALID] = 1.0
    return tau


@njit(cache=True)
def decider_reset(ds: np.ndarray) -> None:
    """``FaultReport.reset()``: nothing detected, the estimate NaN."""
    ds[:] = 0.0
    ds[DS_ESTIMATE] = math.nan


@njit(cache=True)
def decider_step(dp: np.ndarray, ds: np.ndarray, dt_s: float, f_hat: float) -> bool:
    """``FaultDecider.step`` on one channel: detected after ``hold_s`` above the detect fraction, cleared
    after ``hold_s`` below the clear fraction; a NaN estimate restarts the timer. Returns detected."""
    ds[DS_ESTIMATE] = f_hat
    if math.isnan(f_hat):
        ds[DS_HELD_S] = 0.0
        return ds[DS_DETECTED] != 0.0
    dev = abs(f_hat - dp[DP_NOMINAL]) / dp[DP_FULL_SCALE]
    ds[DS_DEVIATION] = dev
    detected = ds[DS_DETECTED] != 0.0
    changing = dev < dp[DP_CLEAR] if detected else dev > dp[DP_DETECT]
    ds[DS_HELD_S] = ds[DS_HELD_S] + dt_s if changing else 0.0
    if changing and ds[DS_HELD_S] >= dp[DP_HOLD_S] - 1e-9:
        detected = not detected
        ds[DS_DETECTED] = 1.0 if detected else 0.0
        ds[DS_HELD_S] = 0.0
    return detected
