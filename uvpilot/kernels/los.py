"""The LOS laws of :mod:`uvpilot.guidance.los` on a flat state array.

``law`` is ``LOS``, ``ILOS`` or ``ALOS``; ``p`` the law's numbers (:data:`P_SIGMA` ... from
:func:`law_params`), ``s`` its state (:data:`S_Y_INT`, :data:`S_EPS_HAT`, :data:`S_EPS_HAT_SET`,
:data:`S_BETA_HAT`); :func:`law_step` writes the diagnostics the reference returns into ``d``
(:data:`D_PSI_REL` ...). Thesis section 3.1.1, equations (25)-(34).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_hypot, py_max, py_min, wrap_pi
# the layout (los_layout.py), read as los's by these kernels and by their callers
from uvpilot.kernels.los_layout import (  # noqa: F401
    law_params, law_state, ALOS, D_ALPHA, D_BETA_HAT, D_EPS_HAT, D_EPS_TILDE, D_INTEGRAL_OFFSET, D_OMEGA,
    D_PROJECTED, D_PSI_REL, D_Y_INT, ILOS, LAW_CODES, LOS, N_DIAG, N_PARAMS, N_STATE, P_BETA_MAX, P_BETA_MIN,
    P_KAPPA, P_K_O, P_SIGMA, S_BETA_HAT, S_EPS_HAT, S_EPS_HAT_SET, S_Y_INT)

__all__ = ["LOS", "ILOS", "ALOS", "LAW_CODES", "law_params", "law_state", "law_reset", "law_shift_path", "law_step"]


@njit(cache=True)
def law_reset(p: np.ndarray, s: np.ndarray) -> None:
    """``reset()`` of every law: ILOS's integral 0; ALOS's observer unset, beta_hat = clamp(0)."""
    s[S_Y_INT] = 0.0
    s[S_EPS_HAT] = 0.0
    s[S_EPS_HAT_SET] = 0.0
    s[S_BETA_HAT] = py_min(p[P_BETA_MAX], py_max(p[P_BETA_MIN], 0.0))


@njit(cache=True)
def law_shift_path(law: int, s: np.ndarray, d_eps_m: float) -> None:
    """``shift_path``: ALOS moves its eps estimate by the jump; LOS and ILOS keep everything."""
    if law == ALOS and s[S_EPS_HAT_SET] != 0.0:
        s[S_EPS_HAT] += d_eps_m


@njit(cache=True)
def law_step(law: int, p: np.ndarray, s: np.ndarray, dt_s: float, eps_m: float, speed_mps: float,
             delta_m: float, gamma_rad: float, d: np.ndarray) -> float:
    """psi_d of ``Los.step`` (25), ``Ilos.step`` or ``Alos.step`` (28), (30), (34); diagnostics into ``d``."""
    if law == LOS:
        psi_rel = math.atan(-eps_m / delta_m)  # (25), alpha = 0
        d[D_PSI_REL] = psi_rel
        return wrap_pi(gamma_rad + psi_rel)
    if law == ILOS:
        sigma = p[P_SIGMA]
        offset = eps_m + sigma * s[S_Y_INT]
        s[S_Y_INT] += dt_s * delta_m * eps_m / (delta_m * delta_m + offset * offset)
        offset = eps_m + sigma * s[S_Y_INT]
        psi_rel = math.atan(-offset / delta_m)
        d[D_PSI_REL] = psi_rel
        d[D_Y_INT] = s[S_Y_INT]
        d[D_INTEGRAL_OFFSET] = sigma * s[S_Y_INT]
        return wrap_pi(gamma_rad + psi_rel)
    projected = 0.0
    if s[S_EPS_HAT_SET] == 0.0:
        s[S_EPS_HAT] = eps_m
        s[S_EPS_HAT_SET] = 1.0
    else:
        k_o = p[P_K_O]
        beta = s[S_BETA_HAT]
        alpha = delta_m * beta
        omega = py_hypot(delta_m, eps_m + alpha)
        u_over_omega = speed_mps / omega
        lam = u_over_omega + k_o
        forcing = u_over_omega * (delta_m * beta - alpha) + k_o * eps_m  # (28)
        eps_inf = forcing / lam
        e0 = s[S_EPS_HAT] - eps_inf
        decay = math.exp(-lam * dt_s)
        one_minus_decay = -math.expm1(-lam * dt_s)
        s[S_EPS_HAT] = eps_inf + e0 * decay
        tilde_integral = (eps_m - eps_inf) * dt_s - e0 * one_minus_decay / lam
        unprojected = beta + p[P_KAPPA] * u_over_omega * delta_m * tilde_integral  # (30)
        s[S_BETA_HAT] = py_min(p[P_BETA_MAX], py_max(p[P_BETA_MIN], unprojected))
        projected = 1.0 if s[S_BETA_HAT] != unprojected else 0.0
    alpha = delta_m * s[S_BETA_HAT]
    psi_rel = math.atan(-eps_m / delta_m - s[S_BETA_HAT])  # (34)
    d[D_PSI_REL] = psi_rel
    d[D_BETA_HAT] = s[S_BETA_HAT]
    d[D_EPS_HAT] = s[S_EPS_HAT]
    d[D_EPS_TILDE] = eps_m - s[S_EPS_HAT]
    d[D_ALPHA] = alpha
    d[D_OMEGA] = py_hypot(delta_m, eps_m + alpha)
    d[D_PROJECTED] = projected
    return wrap_pi(gamma_rad + psi_rel)
