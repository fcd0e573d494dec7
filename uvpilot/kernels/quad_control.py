"""The quadrotor's inner laws' per-step algebra, compiled: the Theorem 5 tracker (95) of
:class:`uvpilot.control.quad_baseline.QuadBaseline`, the 4.2 normal controller (121) of
:class:`uvpilot.control.quad_aftc.QuadNormalController`, the 4.2 adaptive FTTC (139)-(152) of
:class:`uvpilot.control.quad_aftc.QuadAdaptiveController` and the 4.4.5 LPV law (185), (194) on the filter (228)
and observer of :class:`uvpilot.control.quad_lpv.QuadLpvController` (K_lqr too), with the shared PWM limits of
:func:`uvpilot.control.quad_pwm.limit_pwm`.

The designs stay in Python: the gains come in as the reference's own arrays (the same memory layout,
so ``np.dot`` calls the BLAS routine the reference's ``@`` calls and sums in the same order). Limits
``lp`` (``L_*``); the law's state arrays are the reference object's, advanced in place; ``out`` (12,)
receives the limited PWM, then the amplitude and the rate flags (1.0 where the limit cut).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
# the layout (quad_control_layout.py), read as quad_control's by these kernels and by their callers
from uvpilot.kernels.quad_control_layout import (  # noqa: F401
    limit_params, L_ARM, L_HOVER_PWM, L_KM, L_MOMENT, L_PWM_MAX, L_PWM_MIN, L_PWM_RATE, L_WM, N_AFTC_DIAG, N_LPV_DIAG,
    N_OUT, O_PWM, O_RATE_SAT, O_SAT)

__all__ = ["limit_params", "limit_pwm", "baseline_step", "normal_step", "aftc_step", "lpv_step", "N_OUT", "N_AFTC_DIAG",
           "N_LPV_DIAG"]



@njit(cache=True)
def limit_pwm(lp: np.ndarray, raw: np.ndarray, prev: np.ndarray, dt_s: float, out: np.ndarray) -> None:
    """``limit_pwm``: ``raw`` clipped to [pwm_min, pwm_max], then to ``prev`` +- the rate limit times ``dt_s``;
    ``prev`` becomes the limited PWM."""
    step_max = lp[L_PWM_RATE] * dt_s
    for i in range(4):
        v = raw[i]
        pwm = lp[L_PWM_MIN] if v < lp[L_PWM_MIN] else lp[L_PWM_MAX] if v > lp[L_PWM_MAX] else v
        lo, hi = prev[i] - step_max, prev[i] + step_max
        limited = lo if pwm < lo else hi if pwm > hi else pwm
        out[O_PWM + i] = limited
        out[O_SAT + i] = 1.0 if pwm != v else 0.0
        out[O_RATE_SAT + i] = 1.0 if limited != pwm else 0.0
        prev[i] = limited


@njit(cache=True)
def baseline_step(lp: np.ndarray, K: np.ndarray, C: np.ndarray, trim: np.ndarray, integral: np.ndarray,
                  pwm_prev: np.ndarray, x: np.ndarray, r: np.ndarray, dt_s: float, out: np.ndarray,
                  diag: np.ndarray) -> None:
    """``QuadBaseline.step``: (95) ``u = u_hover + K [int eps; x]``, the inverse mixer (5) and F = K_m u_pwm,
    the PWM limits, then ``int eps += eps dt``. ``diag`` (16,) gets the wrench, the raw PWM, eps and the
    new integral."""
    err = r - np.dot(C, x)
    xa = np.empty(16)
    xa[0:4] = integral
    xa[4:16] = x
    wrench = trim + np.dot(K, xa)
    # thrust_from_wrench, then / K_m
    two_l = 2.0 * lp[L_ARM]
    a, b = wrench[0] / 4.0, wrench[1] / two_l
    c, d = wrench[2] / two_l, wrench[3] / (4.0 * lp[L_MOMENT])
    km = lp[L_KM]
    raw = np.empty(4)
    raw[0] = (a - b + d) / km
    raw[1] = (a + b + d) / km
    raw[2] = (a + c - d) / km
    raw[3] = (a - c - d) / km
    limit_pwm(lp, raw, pwm_prev, dt_s, out)
    for i in range(4):
        integral[i] = integral[i] + err[i] * dt_s
        diag[i] = wrench[i]
        diag[4 + i] = raw[i]
        diag[8 + i] = err[i]
        diag[12 + i] = integral[i]


@njit(cache=True)
def normal_step(lp: np.ndarray, K: np.ndarray, C: np.ndarray, xi: np.ndarray, dF: np.ndarray,
                pwm_prev: np.ndarray, x: np.ndarray, r: np.ndarray, dt_s: float, out: np.ndarray,
                diag: np.ndarray) -> None:
    """``QuadNormalController.step``: (121) ``u = u_hover + K (s - s_ref)`` on s = [xi, x, dF], the PWM
    limits, the motor lag (8) over the step on the applied PWM, then ``xi += eps dt``. ``diag`` (12,) gets
    the raw PWM, eps and the new integral."""
    err = r - np.dot(C, x)
    s = np.empty(20)
    s[0:4] = xi
    s[4:16] = x
    s[16:20] = dF
    # _reference_state(r): the position and yaw references at x, y, z, psi of the 12-state
    s_ref = np.zeros(20)
    s_ref[4] = r[0]
    s_ref[5] = r[1]
    s_ref[6] = r[2]
    s_ref[9] = r[3]
    raw = lp[L_HOVER_PWM] + np.dot(K, s - s_ref)
    limit_pwm(lp, raw, pwm_prev, dt_s, out)
    decay = math.exp(-lp[L_WM] * dt_s)
    for i in range(4):
        target = lp[L_KM] * (out[O_PWM + i] - lp[L_HOVER_PWM])
        dF[i] = target + (dF[i] - target) * decay
        xi[i] = xi[i] + err[i] * dt_s
        diag[i] = raw[i]
        diag[4 + i] = err[i]
        diag[8 + i] = xi[i]


@njit(cache=True)
def aftc_step(lp: np.ndarray, K: np.ndarray, C: np.ndarray, gamma: np.ndarray, bpe: np.ndarray, phi: np.ndarray,
              gam: np.ndarray, pe: np.ndarray, est_p: np.ndarray, f: np.ndarray, e_prev: np.ndarray,
              flags: np.ndarray, target: np.ndarray, xi: np.ndarray, dF: np.ndarray, pwm_prev: np.ndarray,
              x: np.ndarray, r: np.ndarray, dt_s: float, out: np.ndarray, diag: np.ndarray) -> None:
    """``QuadAdaptiveController.step``: the fault law (144) on e = s_hat - s (the shared estimator's (166) with
    k_D, fed -e), the compensating input (152), the PWM limits, the target model (141) over the step with the
    amplitude clip's deficit, the motor lag (8), ``xi += eps dt``.

    ``est_p`` (16,) is the estimator's k_P, k_D, lower and upper per channel; ``flags[0]`` whether e(k-1) is
    known and ``flags[1]`` whether the target model has started (else it starts at the plant, e = 0); ``phi``,
    ``gam`` the ZOH of (141) for [du, f_hat, y_ref]. ``diag`` (22,) gets f_hat, u_n, the raw PWM, eps, the
    integral, |e| and whether the projection acted."""
    hover, km = lp[L_HOVER_PWM], lp[L_KM]
    s = np.empty(20)
    s[0:4] = xi
    s[4:16] = x
    s[16:20] = dF
    if flags[1] == 0.0:
        target[:] = s
        flags[1] = 1.0
    e = target - s
    # AdaptiveFaultEstimator.step(dt_s, -e)
    err_in = -e
    de = np.zeros(20) if flags[0] == 0.0 else err_in - e_prev
    e_prev[:] = err_in
    flags[0] = 1.0
    xi_pe = np.dot(err_in, pe) * dt_s + est_p[4:8] * np.dot(de, pe)
    raw_f = f + est_p[0:4] * xi_pe
    projected = False
    for i in range(4):
        lo, hi = est_p[8 + i], est_p[12 + i]
        v = raw_f[i]
        c = lo if v < lo else hi if v > hi else v
        if c != v:
            projected = True
        f[i] = c
    s_ref = np.zeros(20)
    s_ref[4] = r[0]
    s_ref[5] = r[1]
    s_ref[6] = r[2]
    s_ref[9] = r[3]
    delivered = target.copy()
    for i in range(4):
        delivered[16 + i] = delivered[16 + i] - km * f[i]
    r_target = np.dot(K, delivered - s_ref) - np.dot(bpe, f)  # r(t) of (151)
    du = r_target - np.dot(gamma, e)  # (152)
    pwm_raw = hover + du
    limit_pwm(lp, pwm_raw, pwm_prev, dt_s, out)
    u_in = np.empty(12)
    for i in range(4):
        v = pwm_raw[i]
        c = lp[L_PWM_MIN] if v < lp[L_PWM_MIN] else lp[L_PWM_MAX] if v > lp[L_PWM_MAX] else v
        u_in[i] = r_target[i] + (c - v)  # the amplitude clip's deficit
        u_in[4 + i] = f[i]
        u_in[8 + i] = r[i]
    nxt = np.dot(phi, target) + np.dot(gam, u_in)
    # the integrals advance by Euler as the plant's do
    nxt[0:4] = target[0:4] + (r - np.dot(C, target[4:16])) * dt_s
    target[:] = nxt
    err = r - np.dot(C, x)
    decay = math.exp(-lp[L_WM] * dt_s)
    for i in range(4):
        tgt = km * (out[O_PWM + i] - hover)
        dF[i] = tgt + (dF[i] - tgt) * decay
        xi[i] = xi[i] + err[i] * dt_s
    u_n = hover + np.dot(K, s - s_ref)
    for i in range(4):
        diag[i] = f[i]
        diag[4 + i] = u_n[i]
        diag[8 + i] = pwm_raw[i]
        diag[12 + i] = err[i]
        diag[16 + i] = xi[i]
    diag[20] = math.sqrt(np.dot(e, e))
    diag[21] = 1.0 if projected else 0.0


@njit(cache=True)
def lpv_step(lp: np.ndarray, K: np.ndarray, C: np.ndarray, phi: np.ndarray, gamma: np.ndarray, L: np.ndarray,
             obs_B: np.ndarray, fp: np.ndarray, obs_x: np.ndarray, filt: np.ndarray, integral: np.ndarray,
             pwm_prev: np.ndarray, y: np.ndarray, r: np.ndarray, dt_s: float, out: np.ndarray,
             diag: np.ndarray) -> None:
    """``QuadLpvController.step``: (185) on the observer's prediction ``u = trim + K(delta) [int eps; x_hat]``,
    the PWM limits, the pose through the filter (228), the observer's exact ZOH update (``phi``, ``gamma``) with
    the PWM sent, then ``int eps += eps dt``. ``fp`` is the filter's bandwidth, the observer's trim and the law's;
    ``diag`` (30,) gets the estimate used, the filtered pose, the raw PWM, eps and the new integral."""
    x_hat = obs_x[0:12].copy()
    err = r - np.dot(C, x_hat)
    xa = np.empty(16)
    xa[0:4] = integral
    xa[4:16] = x_hat
    pwm_raw = fp[2] + np.dot(K, xa)
    limit_pwm(lp, pwm_raw, pwm_prev, dt_s, out)
    a = math.exp(-fp[0] * dt_s)  # LowPassFilter.step
    for i in range(6):
        filt[i] = a * filt[i] + (1.0 - a) * y[i]
    du = out[O_PWM:O_PWM + 4] - fp[1]
    nxt = np.dot(phi, obs_x) + np.dot(gamma, np.dot(obs_B, du) + np.dot(L, filt))
    obs_x[:] = nxt
    for i in range(4):
        integral[i] = integral[i] + err[i] * dt_s
    diag[0:12] = x_hat
    diag[12:18] = filt
    diag[18:22] = pwm_raw
    diag[22:26] = err
    diag[26:30] = integral
