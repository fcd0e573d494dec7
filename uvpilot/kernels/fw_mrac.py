"""Compiled twin of the fixed-wing direct adaptive FTC ``fw-mrac`` / ``fw-mrac-classic`` as the pipeline flies it.

:func:`mrac_step` is, operation for operation, the state from the navigation and the error clips of
:mod:`uvpilot.kernels.fw_lqr`, :meth:`uvpilot.control.fixedwing_mrac.FwMracServo.step` (the reference
model shifted when the origins of psi and h move) and :meth:`uvpilot.control.mrac_ftc.DirectAdaptiveFtc.step`:
(247) the adaptive demand, (248) the mu-modification, (238) the limits, (249) the deficiency, (254')
the adaptive laws by forward Euler with the projection of Remark 16, (251') the reference model over
the step, (233)'s integrals; then the wire command. The design (A_m, P, the gains' start K_s0, the
rates, mu, the bound and the reference model's zero-order hold) is made in Python and passed in.

State: the estimates ``k_s`` (m x n_a), ``k_ad1`` (m x q), ``k_ad2`` (m), ``k_m`` (m x m), the integrals
``z`` (q), the reference model ``x_m`` (n_a) and ``flags`` (the ``S_*`` indices: whether x_m and the
origins of psi and h have been set, and those origins).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.fw_lqr import clip_state, state_from_nav, wire_command
# the layout (fw_mrac_layout.py), read as fw_mrac's by these kernels and by their callers
from uvpilot.kernels.fw_mrac_layout import (  # noqa: F401
    D_ALTITUDE_CLIPPED, D_ALTITUDE_ERROR, D_COURSE_CLIPPED, D_COURSE_ERROR, D_DEFICIENCY_NORM, D_DU, D_E_NORM,
    D_SATURATED, D_Z_CHI, D_Z_H, D_Z_V, N_DIAG, N_FLAGS, N_PARAMS, P_BOUND, P_GAMMA_1, P_GAMMA_2, P_GAMMA_3,
    P_GAMMA_S, P_MU, P_MU_MOD, S_OFFSET_H, S_OFFSET_PSI, S_OFFSET_SET, S_XM_SET)
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import wrap_pi

__all__ = ["S_XM_SET", "S_OFFSET_SET", "S_OFFSET_PSI", "S_OFFSET_H", "N_FLAGS", "P_MU", "P_MU_MOD", "P_GAMMA_S",
           "P_GAMMA_1", "P_GAMMA_2", "P_GAMMA_3", "P_BOUND", "N_PARAMS", "D_E_NORM", "D_DEFICIENCY_NORM",
           "D_SATURATED", "D_DU", "N_DIAG", "mrac_step", "warm"]

_I_PSI, _I_H = 8, 9
_N_Z = 3


@njit(cache=True)
def _norm(a: np.ndarray) -> float:
    """``np.linalg.norm`` of a vector or (Frobenius) a matrix: sqrt of the flattened array dotted with itself."""
    flat = a.ravel()
    return math.sqrt(np.dot(flat, flat))


@njit(cache=True)
def _project(value: np.ndarray, initial: np.ndarray, bound: float, out: np.ndarray) -> None:
    """``DirectAdaptiveFtc._project`` (Remark 16) of ``value`` into ``out`` (which may be ``value``)."""
    d = value - initial
    norm = _norm(d)
    if norm <= bound:
        out[...] = value
    else:
        out[...] = initial + d * (bound / norm)


@njit(cache=True)
def mrac_step(p: np.ndarray, u_max: np.ndarray, v_max: np.ndarray, clip_p: np.ndarray, b_a: np.ndarray,
              b_a_t: np.ndarray, pm: np.ndarray, g_a: np.ndarray, c: np.ndarray, ad: np.ndarray, bd: np.ndarray,
              k_s0: np.ndarray, k_s: np.ndarray, k_ad1: np.ndarray, k_ad2: np.ndarray, k_m: np.ndarray,
              z: np.ndarray, x_m: np.ndarray, flags: np.ndarray, trim_speed_mps: float, dt_s: float, vn: float,
              ve: float, vd: float, roll: float, pitch: float, yaw: float, pr: float, qr: float, rr: float,
              down: float, speed_ref: float, course_ref: float, altitude_ref: float, u: np.ndarray,
              cmd: np.ndarray, diag: np.ndarray) -> None:
    """One ``fw-mrac`` step of the pipeline (module docstring): ``u`` the command (rad), ``cmd`` the wire
    command, ``diag`` the diagnostics (the ``D_*`` indices); the estimates and states advanced in place."""
    m = u.shape[0]
    x_raw = np.empty(10)
    state_from_nav(vn, ve, vd, roll, pitch, yaw, pr, qr, rr, down, trim_speed_mps, x_raw)
    xt = x_raw.copy()
    e_v, e_chi, e_h, e_chi_raw, e_h_raw, course_clipped, altitude_clipped = clip_state(
        clip_p, speed_ref, course_ref, altitude_ref, xt)
    # FwMracServo.step: the origins of psi and h moved, so does the reference model
    off_psi = x_raw[_I_PSI] - xt[_I_PSI]
    off_h = x_raw[_I_H] - xt[_I_H]
    if flags[S_OFFSET_SET] != 0.0 and not (off_psi == flags[S_OFFSET_PSI] and off_h == flags[S_OFFSET_H]):
        shift = np.zeros(x_m.shape[0])
        shift[_N_Z + _I_PSI] = -wrap_pi(off_psi - flags[S_OFFSET_PSI])
        shift[_N_Z + _I_H] = -(off_h - flags[S_OFFSET_H])
        if flags[S_XM_SET] != 0.0:
            x_m[:] = x_m + shift
    flags[S_OFFSET_SET] = 1.0
    flags[S_OFFSET_PSI] = off_psi
    flags[S_OFFSET_H] = off_h
    hold_integrals = course_clipped or altitude_clipped
    r = np.zeros(_N_Z)
    r[0] = xt[0] + e_v  # ClippedState.speed_reference
    # DirectAdaptiveFtc.step
    x_a = np.empty(x_m.shape[0])
    x_a[:_N_Z] = z
    x_a[_N_Z:] = xt
    if flags[S_XM_SET] == 0.0:
        x_m[:] = x_a
        flags[S_XM_SET] = 1.0
    u_ad = k_s @ x_a + k_ad1 @ r + k_ad2                                           # (247)
    mu = p[P_MU]
    mu_mod = p[P_MU_MOD] != 0.0
    u_ac = np.empty(m)
    saturated = False
    for j in range(m):
        if mu_mod:                                                                 # (248)
            sat = -v_max[j] if u_ad[j] < -v_max[j] else v_max[j] if u_ad[j] > v_max[j] else u_ad[j]
            u_ac[j] = (u_ad[j] + mu * sat) / (1.0 + mu)
        else:
            u_ac[j] = u_ad[j]
        lim = u_max[j]
        u[j] = -lim if u_ac[j] < -lim else lim if u_ac[j] > lim else u_ac[j]       # (238)
        if abs(u_ac[j]) > lim:
            saturated = True
    du = u - u_ad                                                                  # (249)
    e = x_a - x_m
    bpe = b_a_t @ (pm @ e)
    bound = p[P_BOUND]
    # (254'), forward Euler over the step, each estimate projected
    _project(k_s - dt_s * p[P_GAMMA_S] * np.outer(bpe, x_a), k_s0, bound, k_s)
    _project(k_ad1 - dt_s * p[P_GAMMA_1] * np.outer(bpe, r), np.zeros(k_ad1.shape), bound, k_ad1)
    _project(k_ad2 - dt_s * p[P_GAMMA_2] * bpe, np.zeros(m), bound, k_ad2)
    if mu_mod:
        _project(k_m + dt_s * p[P_GAMMA_3] * np.outer(bpe, du), np.eye(m), bound, k_m)
        drive = b_a @ (k_m @ du)
    else:
        drive = np.zeros(x_a.shape[0])
    x_m[:] = ad @ x_m + bd @ (g_a @ r + drive)                                     # (251')
    if not hold_integrals:
        z[:] = z + dt_s * (r - c @ xt)                                              # (233)'s integrals
    wire_command(u, u_max, cmd)
    diag[D_Z_V], diag[D_Z_CHI], diag[D_Z_H] = z[0], z[1], z[2]
    diag[D_COURSE_ERROR], diag[D_ALTITUDE_ERROR] = e_chi_raw, e_h_raw
    diag[D_COURSE_CLIPPED] = 1.0 if course_clipped else 0.0
    diag[D_ALTITUDE_CLIPPED] = 1.0 if altitude_clipped else 0.0
    diag[D_E_NORM] = _norm(e)
    diag[D_DEFICIENCY_NORM] = _norm(du)
    diag[D_SATURATED] = 1.0 if saturated else 0.0
    for j in range(m):
        diag[D_DU + j] = du[j]


def warm() -> None:
    """Compile (or load) :func:`mrac_step` with the types the compiled pipeline calls it with (``b_a_t`` is
    the transposed view of the C-ordered B_a, as the reference multiplies by it: the same BLAS call)."""
    n_a, m, q = 13, 4, 3
    p = np.array([1.0, 1.0, 0.1, 0.1, 0.1, 0.1, 10.0])
    b_a = np.zeros((n_a, m))
    mrac_step(p, np.full(m, 0.4), np.full(m, 0.3), np.array([0.2, 10.0, 2.0]), b_a, b_a.T,
              np.eye(n_a), np.zeros((n_a, q)), np.zeros((q, 10)), np.eye(n_a), np.eye(n_a), np.zeros((m, n_a)),
              np.zeros((m, n_a)), np.zeros((m, q)), np.zeros(m), np.eye(m), np.zeros(q), np.zeros(n_a),
              np.zeros(N_FLAGS), 100.0, 0.02, 100.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -300.0, 0.0, 0.1,
              300.0, np.zeros(m), np.zeros(m), np.zeros(N_DIAG))
