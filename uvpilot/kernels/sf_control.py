"""The 3.2 laws' per-step algebra on flat arrays: :class:`uvpilot.control.tracking.SfTracking` (sf-controller-1..5)
with its law :class:`uvpilot.control.sf_controllers.SfController` (the integral (48), the normal input (50) with
its holds, the compensating input (62) from the exact QP (80)-(82)), the disturbance observer
:class:`uvpilot.fdd.disturbance_observer.DisturbanceObserver` (63), (67), (75), (79) and the rudder estimate the
tracking wrapper runs (the vessel's actuator (42)-(44) on the law's commands).

The designs stay Python-side: :func:`sf_params` packs a controller's numbers for one step length into ``p``
(``SP_*`` scalars, then the matrices at the ``SM_*`` offsets, row by row); the state is ``s`` (``SS_*``); a step's
diagnostics go into ``d`` in :data:`DIAG_KEYS` order (the reference's ``sf_*`` keys), then the fallback's and
the QP's.

Each kernel repeats its reference's floating-point operations in order. The observer's and the equilibrium's
small matrix products, which the reference leaves to numpy, go through numba's ``np.dot`` on arrays of the same
shapes; the QP's sums are written out term by term on both sides (:mod:`uvpilot.control.disturbance_qp`), and
the QP itself is :func:`uvpilot.control.exact_qp.solve_slack_qp` line by line.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_max, py_min, wrap_pi
# the layout (sf_control_layout.py), read as sf_control's by these kernels and by their callers
from uvpilot.kernels.sf_control_layout import (  # noqa: F401
    sf_params, sf_state, DIAG_KEYS, D_DIVERGED, D_E, D_FALLBACK, D_PSI_E, D_RUDDER, D_SATURATED, D_U_AD, D_U_C,
    D_U_N, D_W_SWAY, D_W_YAW, N_DIAG, N_PARAMS, N_STATE, N_W, N_X, SM_AL, SM_B, SM_G, SM_GAM, SM_GAMMA, SM_H, SM_HI,
    SM_K, SM_L, SM_L0_INIT, SM_LO, SM_PHI, SM_S_GW, SM_S_PHI, SM_X_EQ, SP_A, SP_B, SP_CONSTRAINED, SP_DT,
    SP_ESTIMATOR, SP_K_PER, SP_LIN0, SP_LIN1, SP_MARGIN, SP_QP_A, SP_QP_B, SP_QP_RATE, SP_QP_T, SP_QUAD, SP_RATE,
    SP_RUDDER_INDEX, SP_RUD_A, SP_RUD_B, SP_RUD_HI, SP_RUD_LO, SP_RUD_RATE, SP_SLACK_W, SP_S_GU, SP_T,
    SP_TIME_VARYING, SP_YAW_LIMIT, SS_E, SS_L0, SS_QP_BOX, SS_QP_EMPTY, SS_QP_SLACK, SS_QP_YAW, SS_RUD_OUT,
    SS_RUD_POS, SS_RUD_T, SS_SAT, SS_UAD, SS_UN, SS_U_PREV, SS_W, SS_WC, SS_WHAT, SS_XH, SS_XPREV, SS_XPREV_SET,
    SS_Z)

__all__ = ["sf_params", "sf_state", "sf_reset", "sf_step", "DIAG_KEYS", "N_PARAMS", "N_STATE", "N_DIAG"]


@njit(cache=True)
def sf_reset(p: np.ndarray, s: np.ndarray) -> None:
    """``SfTracking.reset()``: the law's integral, last command and diagnostics zero, the observer at rest with
    L0 = -G^+ A_L, the rudder estimate at rest at 0 and its clock at 0."""
    s[:] = 0.0
    if p[SP_ESTIMATOR] != 0.0:
        for i in range(N_W):
            w0 = py_min(py_max(0.0, p[SM_LO + i]), p[SM_HI + i])  # np.clip(0, lo, hi)
            s[SS_W + i] = w0
            s[SS_WC + i] = w0
        s[SS_L0:SS_L0 + N_W * N_X] = p[SM_L0_INIT:SM_L0_INIT + N_W * N_X]
    s[SS_RUD_POS] = py_min(py_max(0.0, p[SP_RUD_LO]), p[SP_RUD_HI])
    s[SS_RUD_OUT] = s[SS_RUD_POS]


@njit(cache=True)
def _clip_np(x: float, lo: float, hi: float) -> float:
    """``np.clip(x, lo, hi)`` of finite numbers: min(max(x, lo), hi)."""
    return py_min(py_max(x, lo), hi)


@njit(cache=True)
def _riccati_rate(L0: np.ndarray, AL: np.ndarray, G: np.ndarray, gH: np.ndarray) -> np.ndarray:
    """(75): -(L0 A_L + L0 G L0 + Gamma H)."""
    return -(np.dot(L0, AL) + np.dot(np.dot(L0, G), L0) + gH)


@njit(cache=True)
def observer_step(p: np.ndarray, s: np.ndarray, dt_s: float, x: np.ndarray, u_prev: float) -> bool:
    """``DisturbanceObserver.step(dt_s, x, u_prev)``: wc into ``s[SS_WC:]``; False when L0 diverged (the
    reference raises; the state is then left as it was)."""
    phi = p[SM_PHI:SM_PHI + N_X * N_X].reshape((N_X, N_X))
    gam = p[SM_GAM:SM_GAM + N_X * N_X].reshape((N_X, N_X))
    B = p[SM_B:SM_B + N_X].reshape((N_X, 1))
    G = p[SM_G:SM_G + N_X * N_W].reshape((N_X, N_W))
    L = p[SM_L:SM_L + N_X * N_X].reshape((N_X, N_X))
    H = p[SM_H:SM_H + N_W * N_X].reshape((N_W, N_X))
    gamma = p[SM_GAMMA:SM_GAMMA + N_W * N_W].reshape((N_W, N_W))
    w = s[SS_W:SS_W + N_W].copy()
    if s[SS_XPREV_SET] == 0.0:
        xh = x.copy()
    else:
        uv = np.empty(1)
        uv[0] = u_prev
        x_prev = s[SS_XPREV:SS_XPREV + N_X].copy()
        # the reference's E_ref @ [0.0] adds exact zeros
        drive = np.dot(B, uv) + np.dot(G, w) - np.dot(L, x_prev)
        xh = np.dot(phi, s[SS_XH:SS_XH + N_X].copy()) + np.dot(gam, drive)  # (63)
        if p[SP_TIME_VARYING] != 0.0:
            AL = p[SM_AL:SM_AL + N_X * N_X].reshape((N_X, N_X))
            gH = np.dot(gamma, H)
            L0 = s[SS_L0:SS_L0 + N_W * N_X].copy().reshape((N_W, N_X))
            k1 = _riccati_rate(L0, AL, G, gH)
            k2 = _riccati_rate(L0 + 0.5 * dt_s * k1, AL, G, gH)
            k3 = _riccati_rate(L0 + 0.5 * dt_s * k2, AL, G, gH)
            k4 = _riccati_rate(L0 + dt_s * k3, AL, G, gH)
            L0 = L0 + dt_s / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)  # (75)
            for v in L0.ravel():
                if not math.isfinite(v):
                    return False
            s[SS_L0:SS_L0 + N_W * N_X] = L0.ravel()
    s[SS_XH:SS_XH + N_X] = xh
    s[SS_XPREV:SS_XPREV + N_X] = x
    s[SS_XPREV_SET] = 1.0
    e = xh - x  # (64)
    s[SS_E:SS_E + N_X] = e
    rate = np.dot(-gamma, np.dot(H, e))  # (67)
    for i in range(N_W):
        lo, hi = p[SM_LO + i], p[SM_HI + i]
        if (w[i] <= lo and rate[i] <= 0.0) or (w[i] >= hi and rate[i] >= 0.0):  # project_rate
            rate[i] = 0.0
        w[i] = _clip_np(w[i] + dt_s * rate[i], lo, hi)
    s[SS_W:SS_W + N_W] = w
    if p[SP_TIME_VARYING] != 0.0:
        corr = np.dot(s[SS_L0:SS_L0 + N_W * N_X].copy().reshape((N_W, N_X)), e)
        for i in range(N_W):
            s[SS_WC + i] = _clip_np(w[i] - corr[i], p[SM_LO + i], p[SM_HI + i])  # (79)
    else:
        s[SS_WC:SS_WC + N_W] = w
    return True


@njit(cache=True)
def slack_qp(a: float, lin: float, mu: float, nu: float, c0: float, c1: float, F: float, lo: float,
             hi: float) -> tuple[float, float, int, int]:
    """:func:`uvpilot.control.exact_qp.solve_slack_qp` (its checks are the caller's): (u, s, box code, yaw code)."""
    u_star = -lin / (2.0 * a)
    on_kink = False
    if c1 != 0.0:
        k = abs(c1)
        pa = (F - c0) / c1
        pb = (-F - c0) / c1
        p1 = pa if pa < pb else pb
        p2 = pb if pa < pb else pa
        w = mu * k * k
        if u_star > p2:
            u_r = (2.0 * w * p2 - lin - nu * k) / (2.0 * (a + w))
            if u_r > p2:
                u_star = u_r
            else:
                u_star = p2
                on_kink = True
        elif u_star < p1:
            u_l = (2.0 * w * p1 - lin + nu * k) / (2.0 * (a + w))
            if u_l < p1:
                u_star = u_l
            else:
                u_star = p1
                on_kink = True
    if lo == hi:
        u, box = lo, 3
    elif u_star <= lo:
        u, box = lo, 1
    elif u_star >= hi:
        u, box = hi, 2
    else:
        u, box = u_star, 0
    if on_kink and box == 0:
        return u, 0.0, 0, 1
    sl = abs(c0 + c1 * u) - F
    if sl > 0.0:
        return u, sl, box, 2
    return u, 0.0, box, 0


@njit(cache=True)
def _qp_solve(p: np.ndarray, s: np.ndarray, x: np.ndarray, u_n: float, w: np.ndarray) -> float:
    """``DisturbanceQp.solve(x, u_n, w).u_ad``; the slack, the active set and the empty-box flag into ``s``."""
    lin = 0.0
    lin += p[SP_LIN0] * w[0]
    lin += p[SP_LIN1] * w[1]
    if p[SP_CONSTRAINED] == 0.0:
        s[SS_QP_SLACK], s[SS_QP_BOX], s[SS_QP_YAW], s[SS_QP_EMPTY] = 0.0, -1.0, -1.0, 0.0
        return -lin / (2.0 * p[SP_QUAD])
    theta = x[int(p[SP_RUDDER_INDEX])]
    T, rate, a, b = p[SP_QP_T], p[SP_QP_RATE], p[SP_QP_A], p[SP_QP_B]
    lo = py_max(-T - u_n, (a * theta - rate) / b - u_n)
    hi = py_min(T - u_n, (a * theta + rate) / b - u_n)
    empty = lo > hi
    if empty:
        lo = hi = 0.5 * (lo + hi)
    c0 = 0.0
    for i in range(N_X):
        c0 += p[SM_S_PHI + i] * x[i]
    c0 += p[SP_S_GU] * u_n
    for j in range(N_W):
        c0 += p[SM_S_GW + j] * w[j]
    u, sl, box, yaw = slack_qp(p[SP_QUAD], lin, p[SP_SLACK_W], p[SP_SLACK_W], c0, p[SP_S_GU], p[SP_YAW_LIMIT], lo, hi)
    s[SS_QP_SLACK], s[SS_QP_BOX], s[SS_QP_YAW], s[SS_QP_EMPTY] = sl, box, yaw, 1.0 if empty else 0.0
    return u


@njit(cache=True)
def _law_step(p: np.ndarray, s: np.ndarray, dt_s: float, meas: np.ndarray, d: np.ndarray) -> float:
    """``SfController.step(dt_s, meas)``: the rudder command; the law's diagnostics into ``d``."""
    finite = True
    for i in range(5):
        if not math.isfinite(meas[i]):
            finite = False
    if not finite:  # the last command held, the integral, observer and QP untouched
        d[D_FALLBACK] = 1.0
        d[D_U_N], d[D_U_AD], d[D_W_YAW], d[D_W_SWAY] = s[SS_UN], s[SS_UAD], s[SS_WHAT], s[SS_WHAT + 1]
        d[D_SATURATED] = s[SS_SAT]
        return s[SS_U_PREV]
    x = np.empty(N_X)
    x[0] = s[SS_Z]
    x[1:] = meas
    theta = meas[4]
    u_ad = 0.0
    w_hat = np.zeros(N_W)
    x_eq = np.zeros(N_X)
    estimator = p[SP_ESTIMATOR] != 0.0
    if estimator:
        if not observer_step(p, s, dt_s, x, s[SS_U_PREV]):
            d[D_DIVERGED] = 1.0
            return math.nan
        w_hat = s[SS_WC:SS_WC + N_W].copy()
        x_eq = np.dot(p[SM_X_EQ:SM_X_EQ + N_X * N_W].reshape((N_X, N_W)), w_hat)
    u_n = np.dot(p[SM_K:SM_K + N_X], x - x_eq)  # (50)
    T = p[SP_T]
    constrained = p[SP_CONSTRAINED] != 0.0
    if constrained:
        limit = T - p[SP_MARGIN] if estimator else T
        u_n = -limit if u_n < -limit else limit if u_n > limit else u_n
    if estimator:
        u_ad = _qp_solve(p, s, x, u_n, w_hat)  # (80)-(82)
    u_c = u_n + u_ad  # (62), (83)
    saturated = False
    if constrained:
        a, b, rate = p[SP_A], p[SP_B], p[SP_RATE]
        lo = py_max(-T, (a * theta - rate) / b)
        hi = py_min(T, (a * theta + rate) / b)
        clipped = (lo if u_c < lo else hi if u_c > hi else u_c) if lo <= hi else 0.5 * (lo + hi)
        saturated = clipped != u_c
        u_c = clipped
    s[SS_Z] += dt_s * (0.0 - meas[0])  # (48)
    s[SS_U_PREV] = u_c
    s[SS_UN], s[SS_UAD], s[SS_WHAT], s[SS_WHAT + 1] = u_n, u_ad, w_hat[0], w_hat[1]
    s[SS_SAT] = 1.0 if saturated else 0.0
    d[D_FALLBACK] = 0.0
    d[D_U_N], d[D_U_AD], d[D_W_YAW], d[D_W_SWAY], d[D_SATURATED] = u_n, u_ad, w_hat[0], w_hat[1], s[SS_SAT]
    return u_c


@njit(cache=True)
def _rudder_step(p: np.ndarray, s: np.ndarray, command: float, dt_s: float) -> None:
    """``Actuator.step(command, t_s, dt_s)`` of a healthy actuator (the estimate has no faults)."""
    lo, hi = p[SP_RUD_LO], p[SP_RUD_HI]
    u_o = lo if command < lo else hi if command > hi else command
    u = s[SS_RUD_POS]
    a, b, rate_max = p[SP_RUD_A], p[SP_RUD_B], p[SP_RUD_RATE]
    u_ss = b * u_o / a  # (42)
    gap = u_ss - u
    if a * abs(gap) <= rate_max * (1.0 + 1e-12):
        u_new = u_ss - gap * math.exp(-a * dt_s)
    else:
        direction = 1.0 if gap > 0 else -1.0
        t_switch = (abs(gap) - rate_max / a) / rate_max  # (44)
        if dt_s <= t_switch:
            u_new = u + direction * rate_max * dt_s
        else:
            gap_switch = direction * rate_max / a
            u_new = u_ss - gap_switch * math.exp(-a * (dt_s - t_switch))
    u_new = lo if u_new < lo else hi if u_new > hi else u_new
    s[SS_RUD_POS] = u_new
    s[SS_RUD_OUT] = lo if u_new < lo else hi if u_new > hi else u_new


@njit(cache=True)
def sf_step(p: np.ndarray, s: np.ndarray, dt_s: float, xtrack_m: float, path_angle_rad: float, yaw_rad: float,
            yaw_rate_rad_s: float, vn_mps: float, ve_mps: float, d: np.ndarray) -> float:
    """``SfTracking.step`` without the surge PI: the measurement [e, psi_e, r, v, theta] of (40)-(41), the law,
    the rudder estimate; returns tau_r (N m), the diagnostics into ``d``. NaN (and ``d[D_DIVERGED]``) when the
    correction gain of (75) diverged."""
    d[D_DIVERGED] = 0.0
    psi_e = wrap_pi(yaw_rad - path_angle_rad)
    c, sn = math.cos(yaw_rad), math.sin(yaw_rad)
    meas = np.empty(5)
    meas[0], meas[1], meas[2], meas[3], meas[4] = xtrack_m, psi_e, yaw_rate_rad_s, -sn * vn_mps + c * ve_mps, \
        s[SS_RUD_OUT]
    u_c = _law_step(p, s, dt_s, meas, d)
    if d[D_DIVERGED] != 0.0:
        return math.nan
    _rudder_step(p, s, u_c, dt_s)
    s[SS_RUD_T] += dt_s
    d[D_E], d[D_PSI_E], d[D_RUDDER], d[D_U_C] = meas[0], meas[1], meas[4], u_c
    return p[SP_K_PER] * u_c
