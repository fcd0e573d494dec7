"""The los-heading law's per-step algebra: the heading cascade (:class:`uvpilot.control.heading.HeadingController`),
the surge PI (:class:`uvpilot.control.speed.SpeedController`) and the allocation of
:func:`uvpilot.control.allocation.allocate`, on flat arrays.

Parameters ``p`` (:func:`control_params`, the indices ``C_*``), state ``s`` (``H_*``); diagnostics go
into ``d`` (``CD_*``) as the reference's mappings hold them.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import f32, py_max, py_min, wrap_pi
# the layout (control_layout.py), read as control's by these kernels and by their callers
from uvpilot.kernels.control_layout import (  # noqa: F401
    control_params, control_state, CD_HEADING_ERROR, CD_HEADING_SATURATED, CD_SPEED_ERROR, CD_SPEED_SATURATED,
    CD_TAU_R, CD_TAU_U, CD_YAW_RATE_CMD, CD_YAW_RATE_REF, C_BANDWIDTH, C_D11, C_D33, C_FILTER_S, C_KI, C_K_PSI,
    C_M11, C_M33, C_MAX_MOMENT, C_MAX_N, C_MIN_N, C_MOMENT_PER_UNIT, C_OMEGA_R, C_P_HI, C_P_LO, C_R_MAX, C_S_HI,
    C_S_LO, C_TI, DIAG_KEYS, H_INTEGRAL, H_PSI_D_PREV, H_PSI_D_PREV_SET, H_R_D, N_DIAG, N_PARAMS, N_STATE,
    S_INTEGRAL)

__all__ = ["control_params", "control_state", "control_reset", "heading_step", "speed_step", "allocate"]


@njit(cache=True)
def control_reset(s: np.ndarray) -> None:
    """``HeadingController.reset()`` and ``SpeedController.reset()``."""
    s[H_PSI_D_PREV] = 0.0
    s[H_PSI_D_PREV_SET] = 0.0
    s[H_R_D] = 0.0
    s[H_INTEGRAL] = 0.0
    s[S_INTEGRAL] = 0.0


@njit(cache=True)
def heading_step(p: np.ndarray, s: np.ndarray, dt_s: float, psi_rad: float, r_rad_s: float, psi_d_rad: float,
                 d: np.ndarray) -> float:
    """``HeadingController.step``: r_ref = sat(K_psi e + r_d), tau_r = d33 r_ref + m33 w_r (r_ref - r) + K_i int e."""
    r_max = p[C_R_MAX]
    raw = 0.0 if s[H_PSI_D_PREV_SET] == 0.0 else wrap_pi(psi_d_rad - s[H_PSI_D_PREV]) / dt_s
    s[H_PSI_D_PREV] = psi_d_rad
    s[H_PSI_D_PREV_SET] = 1.0
    raw = py_min(r_max, py_max(-r_max, raw))
    alpha = 1.0 - math.exp(-dt_s / p[C_FILTER_S])
    s[H_R_D] += alpha * (raw - s[H_R_D])
    e = wrap_pi(psi_d_rad - psi_rad)
    r_ref = py_min(r_max, py_max(-r_max, p[C_K_PSI] * e + s[H_R_D]))
    unsat = p[C_D33] * r_ref + p[C_M33] * p[C_OMEGA_R] * (r_ref - r_rad_s) + p[C_KI] * s[H_INTEGRAL]
    m = p[C_MAX_MOMENT]
    tau = py_min(m, py_max(-m, unsat))
    saturated = tau != unsat
    if p[C_KI] > 0.0 and not (saturated and e * unsat > 0.0):
        s[H_INTEGRAL] += e * dt_s
    d[CD_HEADING_ERROR] = e
    d[CD_YAW_RATE_CMD] = s[H_R_D]
    d[CD_YAW_RATE_REF] = r_ref
    d[CD_TAU_R] = tau
    d[CD_HEADING_SATURATED] = 1.0 if saturated else 0.0
    return tau


@njit(cache=True)
def speed_step(p: np.ndarray, s: np.ndarray, dt_s: float, u_mps: float, u_d_mps: float, d: np.ndarray) -> float:
    """``SpeedController.step``: tau_u = d11 u_d + m11 w (e + (1/Ti) int e), limited."""
    e = u_d_mps - u_mps
    kp = p[C_M11] * p[C_BANDWIDTH]
    ki = kp / p[C_TI] if math.isfinite(p[C_TI]) else 0.0
    unsat = p[C_D11] * u_d_mps + kp * e + ki * s[S_INTEGRAL]
    tau = py_min(p[C_MAX_N], py_max(p[C_MIN_N], unsat))
    saturated = tau != unsat
    if ki > 0.0 and not (saturated and e * (unsat - tau) > 0.0):
        s[S_INTEGRAL] += e * dt_s
    d[CD_SPEED_ERROR] = e
    d[CD_TAU_U] = tau
    d[CD_SPEED_SATURATED] = 1.0 if saturated else 0.0
    return tau


@njit(cache=True)
def _normalise(value: float, lower: float, upper: float) -> float:
    return value / upper if value >= 0.0 else -value / lower


@njit(cache=True)
def _clamped(v: float) -> float:
    """``ActuatorCommand.clamped`` of one demand: NaN -> 0, else within [-1, 1]."""
    return 0.0 if not math.isfinite(v) else py_min(1.0, py_max(-1.0, v))


@njit(cache=True)
def allocate(p: np.ndarray, tau_u_n: float, tau_r_nm: float) -> tuple[float, float]:
    """``allocate(vessel, tau_u, tau_r).wire_rounded()``: (steering, throttle), normalised, clamped, float32."""
    steering = _normalise(tau_r_nm / p[C_MOMENT_PER_UNIT], p[C_S_LO], p[C_S_HI])
    throttle = _normalise(tau_u_n, p[C_P_LO], p[C_P_HI])
    return f32(_clamped(steering)), f32(_clamped(throttle))
