"""The learning-based FTTC of thesis 4.1, compiled: one step of :class:`uvpilot.control.quad_fuzzy.QuadFuzzy`.

Per step: the fuzzy regulation (103)-(109) of each channel's gain factor (113)
(:class:`uvpilot.control.fuzzy_gain.FuzzyGainScheduler`), the bumpless integral reset
(:func:`uvpilot.control.quad_fuzzy.bumpless_integral`) when a factor changes, the Theorem 5 law (95) on the
scaled gain (:func:`uvpilot.kernels.quad_control.baseline_step`), the fault-free reference model one ZOH step
ahead, and every ``ekf_period_steps`` the EKF (110)-(112) over the 42 membership parameters of each channel
(:class:`uvpilot.fdd.ekf_membership.MembershipEkf`, with its projection onto the admissible set).

The operations are the reference's, in its order: the triangles (103) and the max-min of (105) one value at a
time (``np.where``/``np.maximum`` are elementwise), the products that numpy hands to BLAS (``@`` of a vector or
a matrix: the centroid sums of (108), ``P h`` and ``h P h``, the gain and model products) through ``np.dot``,
which calls the same BLAS routines, and ``np.linalg.solve`` for the bumpless reset (LAPACK ``gesv``, as
numpy's). The reference squares a half-width with numpy's scalar power, which calls libm's ``pow``; the
compiler would fold a constant exponent into a product (which rounds differently in about 1 case in 1,000),
so the exponent 2.0 comes in at run time (``fp[F_TWO]``).

Arguments: ``fp`` (``F_*``) the law's constants, ``cons`` (25,) the consequent of each rule of Table 4.2
(row ``|de|``, column ``|e|``), ``fs`` (``S_*``) the step count and the gain factors in force; the
membership parameters (3, 42) of the scheduler and of the EKF, the EKF's covariance (3, 42, 42), the
reference model's state (16,) and its twin's integral and PWM are the reference objects' own arrays,
advanced in place.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import quad_control as kc
from uvpilot.kernels.jit import njit
# the layout (quad_fuzzy_layout.py), read as quad_fuzzy's by these kernels and by their callers
from uvpilot.kernels.quad_fuzzy_layout import (  # noqa: F401
    placeholders, rule_consequents, D_EKF_TARGET, D_EKF_UPDATED, D_ERROR, D_FALLBACK, D_GAIN_FACTOR, D_INTEGRAL,
    D_MODEL_ERROR, D_PWM_RAW, D_REGULATION, D_WRENCH, F_D_ERROR_MAX, F_EKF_PERIOD, F_ERROR_MAX, F_GAIN_MAX,
    F_GAIN_MIN, F_IN_HW_MAX, F_IN_HW_MIN, F_OUT_HW_MAX, F_OUT_HW_MIN, F_Q, F_R, F_TARGET_DE_MAX, F_TARGET_E_MAX,
    F_TWO, N_DIAG, N_FP, N_FS, S_KAPPA, S_STEPS)

__all__ = ["F_ERROR_MAX", "F_D_ERROR_MAX", "F_GAIN_MIN", "F_GAIN_MAX", "F_EKF_PERIOD", "F_R", "F_Q",
           "F_IN_HW_MIN", "F_IN_HW_MAX", "F_OUT_HW_MIN", "F_OUT_HW_MAX", "F_TWO", "F_TARGET_E_MAX",
           "F_TARGET_DE_MAX", "N_FP", "S_STEPS", "S_KAPPA", "N_FS", "N_DIAG", "D_WRENCH", "D_PWM_RAW", "D_ERROR",
           "D_INTEGRAL", "D_GAIN_FACTOR", "D_REGULATION", "D_FALLBACK", "D_EKF_UPDATED", "D_EKF_TARGET",
           "D_MODEL_ERROR", "membership", "fuzzy_output", "fuzzy_output_jacobian", "normalise_input",
           "project_membership", "scheduler_step", "ekf_step", "fuzzy_step", "placeholders", "rule_consequents"]


_N_SETS, _N_OUT_SETS, _N_PARAMS, _OUT0 = 5, 4, 42, 30
_EPS_AREA = 1e-12  # fuzzy_gain._EPS_AREA
_OUTPUT_IDX = (2, 0, 1)  # quad_fuzzy.CHANNEL_OUTPUTS: z, x, y
_VELOCITY_IDX = (8, 6, 7)  # quad_fuzzy.CHANNEL_VELOCITIES: vz, vx, vy


@njit(cache=True)
def _np_max(a: float, b: float) -> float:
    """``np.maximum`` of two floats (NaN propagates)."""
    if a != a:
        return a
    return a if a >= b else b


@njit(cache=True)
def _np_min(a: float, b: float) -> float:
    """``np.minimum`` of two floats (NaN propagates)."""
    if a != a:
        return a
    return a if a <= b else b


@njit(cache=True)
def _clip(v: float, lo: float, hi: float) -> float:
    """``np.clip`` of one float."""
    return _np_min(_np_max(v, lo), hi)


@njit(cache=True)
def membership(z: float, centre: float, lower_half_width: float, upper_half_width: float) -> float:
    """``triangle_membership`` (103) of one value."""
    d = z - centre
    if d <= 0.0:
        return _np_max(0.0, 1.0 + d / lower_half_width)
    return _np_max(0.0, 1.0 - d / upper_half_width)


@njit(cache=True)
def normalise_input(value: float, value_max: float) -> float:
    """``normalise_input``: ``|value|`` onto the universe [-2, 2], saturating (Python's ``min``)."""
    frac = abs(value) / value_max
    if 1.0 < frac:
        frac = 1.0
    return -2.0 + 4.0 * frac


@njit(cache=True)
def _infer(theta: np.ndarray, z_error: float, z_d_error: float, cons: np.ndarray, mu_e: np.ndarray,
           mu_de: np.ndarray, w: np.ndarray, winner: np.ndarray) -> None:
    """``_memberships`` and ``rule_activation``: the memberships of both inputs, then per output set the
    largest min (105) over its rules and the first rule that gives it."""
    for k in range(_N_SETS):
        mu_e[k] = membership(z_error, theta[3 * k + 2], theta[3 * k], theta[3 * k + 1])
        b = 3 * (_N_SETS + k)
        mu_de[k] = membership(z_d_error, theta[b + 2], theta[b], theta[b + 1])
    for j in range(_N_OUT_SETS):
        best, at = -1.0, -1
        for rule in range(_N_SETS * _N_SETS):
            if cons[rule] != j:
                continue
            a, b2 = mu_de[rule // _N_SETS], mu_e[rule % _N_SETS]
            s = a if (a <= b2 or a != a) else b2  # np.minimum
            if at < 0 or s > best:
                best, at = s, rule
        w[j] = best
        winner[j] = at


@njit(cache=True)
def _output_sets(theta: np.ndarray, area: np.ndarray, centroid_area: np.ndarray, centroid: np.ndarray) -> None:
    """``triangle_area`` and ``triangle_centroid`` (109) of the output sets, and their products."""
    for j in range(_N_OUT_SETS):
        b = _OUT0 + 3 * j
        lo, hi, gamma = theta[b], theta[b + 1], theta[b + 2]
        area[j] = 0.5 * (lo + hi)
        centroid[j] = gamma + (hi - lo) / 3.0
        centroid_area[j] = centroid[j] * area[j]


@njit(cache=True)
def fuzzy_output(theta: np.ndarray, z_error: float, z_d_error: float, cons: np.ndarray) -> float:
    """``fuzzy_output``: the crisp output (108) of one channel's parameters ``theta`` (42,); NaN when no rule
    fires."""
    mu_e, mu_de = np.empty(_N_SETS), np.empty(_N_SETS)
    w, winner = np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS, dtype=np.int64)
    _infer(theta, z_error, z_d_error, cons, mu_e, mu_de, w, winner)
    area, ca, centroid = np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS)
    _output_sets(theta, area, ca, centroid)
    den = np.dot(w, area)
    if den <= _EPS_AREA:
        return math.nan
    return np.dot(w, ca) / den


@njit(cache=True)
def _add_triangle_gradient(jac: np.ndarray, base: int, scale: float, z: float, lo: float, hi: float, c: float,
                           two: float) -> None:
    """``jac[base:base + 3] += scale * _triangle_gradient(z, lo, hi, c)`` (the zeros added too, as numpy does)."""
    d = z - c
    g0, g1, g2 = 0.0, 0.0, 0.0
    if -lo <= d and d <= 0.0:
        g0, g2 = -d / lo ** two, -1.0 / lo
    elif 0.0 < d and d <= hi:
        g1, g2 = d / hi ** two, 1.0 / hi
    jac[base] = jac[base] + scale * g0
    jac[base + 1] = jac[base + 1] + scale * g1
    jac[base + 2] = jac[base + 2] + scale * g2


@njit(cache=True)
def fuzzy_output_jacobian(theta: np.ndarray, z_error: float, z_d_error: float, cons: np.ndarray, two: float,
                          jac: np.ndarray) -> float:
    """``fuzzy_output_jacobian``: the output (108), returned, and its gradient over (112) into ``jac`` (42,);
    NaN and zeros when no rule fires. ``two`` is 2.0 (see the module text)."""
    mu_e, mu_de = np.empty(_N_SETS), np.empty(_N_SETS)
    w, winner = np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS, dtype=np.int64)
    _infer(theta, z_error, z_d_error, cons, mu_e, mu_de, w, winner)
    area, ca, centroid = np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS), np.empty(_N_OUT_SETS)
    _output_sets(theta, area, ca, centroid)
    jac[:] = 0.0
    den = np.dot(w, area)
    if den <= _EPS_AREA:
        return math.nan
    y = np.dot(w, ca) / den
    for j in range(_N_OUT_SETS):
        b = _OUT0 + 3 * j
        lo, hi, gamma = theta[b], theta[b + 1], theta[b + 2]
        jac[b] = w[j] * (gamma / 2.0 - lo / 3.0 - y * 0.5) / den
        jac[b + 1] = w[j] * (gamma / 2.0 + hi / 3.0 - y * 0.5) / den
        jac[b + 2] = w[j] * (area[j] - y * 0.0) / den
        if w[j] <= 0.0:
            continue
        row, col = winner[j] // _N_SETS, winner[j] % _N_SETS
        dy_dw = area[j] * (centroid[j] - y) / den
        if mu_e[col] <= mu_de[row]:  # the error membership is the min of (105)
            s = 3 * col
            _add_triangle_gradient(jac, s, dy_dw, z_error, theta[s], theta[s + 1], theta[s + 2], two)
        else:
            s = 3 * (_N_SETS + row)
            _add_triangle_gradient(jac, s, dy_dw, z_d_error, theta[s], theta[s + 1], theta[s + 2], two)
    return y


@njit(cache=True)
def _isotonic(vals: np.ndarray, out: np.ndarray) -> None:
    """``isotonic``: pool-adjacent-violators, the blocks' sums and counts as the reference's Python floats."""
    n = vals.shape[0]
    ordered = True
    for i in range(1, n):
        if not vals[i] >= vals[i - 1]:
            ordered = False
    if ordered:
        out[:] = vals
        return
    sums, counts = np.empty(n), np.empty(n)
    m = 0
    for i in range(n):
        sums[m], counts[m] = vals[i], 1.0
        m += 1
        while m > 1 and sums[m - 2] / counts[m - 2] > sums[m - 1] / counts[m - 1]:
            sums[m - 2] += sums[m - 1]
            counts[m - 2] += counts[m - 1]
            m -= 1
    k = 0
    for b in range(m):
        mean = sums[b] / counts[b]
        for _ in range(int(counts[b])):
            out[k] = mean
            k += 1


@njit(cache=True)
def _project_group(theta: np.ndarray, start: int, n: int, hw_min: float, hw_max: float, u0: float, u1: float,
                   cover: bool, out: np.ndarray) -> None:
    """``_project_group`` of the ``n`` sets at ``theta[start:]`` into ``out[start:]``."""
    centres, c = np.empty(n), np.empty(n)
    for i in range(n):
        centres[i] = theta[start + 3 * i + 2]
    _isotonic(centres, c)
    for i in range(n):
        c[i] = _np_min(_np_max(c[i], u0), u1)
    lo, hi = np.empty(n), np.empty(n)
    if cover:  # each triangle reaches its neighbours' centres; the outer ones pass the ends
        for i in range(n - 1):
            gap = _np_max(c[i + 1] - c[i], hw_min)
            lo[i + 1], hi[i] = gap, gap
        lo[0] = c[0] - u0 + hw_min
        hi[n - 1] = u1 - c[n - 1] + hw_min
        for i in range(n):
            lo[i], hi[i] = _np_min(lo[i], hw_max), _np_min(hi[i], hw_max)
    else:
        lo[:], hi[:] = hw_min, hw_min
    for i in range(n):
        b = start + 3 * i
        out[b] = _np_min(_np_max(theta[b], lo[i]), hw_max)
        out[b + 1] = _np_min(_np_max(theta[b + 1], hi[i]), hw_max)
        out[b + 2] = c[i]


@njit(cache=True)
def project_membership(theta: np.ndarray, fp: np.ndarray, out: np.ndarray) -> None:
    """``project_membership``: ``theta`` (42,) onto the admissible set, into ``out``."""
    n = 3 * _N_SETS
    _project_group(theta, 0, _N_SETS, fp[F_IN_HW_MIN], fp[F_IN_HW_MAX], -2.0, 2.0, True, out)
    _project_group(theta, n, _N_SETS, fp[F_IN_HW_MIN], fp[F_IN_HW_MAX], -2.0, 2.0, True, out)
    _project_group(theta, 2 * n, _N_OUT_SETS, fp[F_OUT_HW_MIN], fp[F_OUT_HW_MAX], 0.0, 1.0, False, out)


@njit(cache=True)
def scheduler_step(fp: np.ndarray, cons: np.ndarray, theta: np.ndarray, error: np.ndarray, d_error: np.ndarray,
                   gain: np.ndarray, regulation: np.ndarray, fallback: np.ndarray) -> None:
    """``FuzzyGainScheduler.step`` of the three channels: the gain factor (113), T clipped and whether the
    channel fell back to T = 0 (an input not finite, or no rule fired)."""
    for i in range(3):
        e, de = error[i], d_error[i]
        ok = math.isfinite(e) and math.isfinite(de)
        t = math.nan
        if ok:
            t = fuzzy_output(theta[i], normalise_input(e, fp[F_ERROR_MAX + i]),
                             normalise_input(de, fp[F_D_ERROR_MAX + i]), cons)
        fb = not math.isfinite(t)
        if fb:
            t = 0.0
        tc = _clip(t, 0.0, 1.0)
        k_min = fp[F_GAIN_MIN + i]
        gain[i] = k_min + tc * (fp[F_GAIN_MAX + i] - k_min)
        regulation[i] = _clip(tc, 0.0, 1.0)
        fallback[i] = 1.0 if fb else 0.0


@njit(cache=True)
def ekf_step(fp: np.ndarray, cons: np.ndarray, theta: np.ndarray, P: np.ndarray, error: np.ndarray,
             d_error: np.ndarray, target: np.ndarray, updated: np.ndarray) -> None:
    """``MembershipEkf.step``: one update (111) per channel, ``P`` downdated by ``(P h)(P h)^T / s`` plus Q,
    then the projection; ``updated`` 1.0 where the channel's estimate moved (its inputs finite, a rule fired,
    the projection finite)."""
    r, q, two = fp[F_R], fp[F_Q], fp[F_TWO]
    h = np.empty(_N_PARAMS)
    new = np.empty(_N_PARAMS)
    proj = np.empty(_N_PARAMS)
    for i in range(3):
        updated[i] = 0.0
        e, de, d = error[i], d_error[i], target[i]
        if not (math.isfinite(e) and math.isfinite(de) and math.isfinite(d)):
            continue
        z_e = normalise_input(e, fp[F_ERROR_MAX + i])
        z_de = normalise_input(de, fp[F_D_ERROR_MAX + i])
        th = theta[i]
        y = fuzzy_output_jacobian(th, z_e, z_de, cons, two, h)
        if not math.isfinite(y):
            continue
        Pi = P[i]
        ph = np.dot(Pi, h)
        s = np.dot(h, ph) + r
        innovation = d - y
        for a in range(_N_PARAMS):
            new[a] = th[a] + ph[a] / s * innovation
        for a in range(_N_PARAMS):  # (111)'s P - k H P as a symmetric rank-one downdate
            pa = ph[a]
            for b in range(_N_PARAMS):
                Pi[a, b] = Pi[a, b] - pa * ph[b] / s
            Pi[a, a] = Pi[a, a] + q
        project_membership(new, fp, proj)
        finite = True
        for a in range(_N_PARAMS):
            if not math.isfinite(proj[a]):
                finite = False
        if not finite:
            continue  # the projection bounds every half-width away from 0, so only NaN can fail
        th[:] = proj
        updated[i] = 1.0


@njit(cache=True)
def fuzzy_step(lp: np.ndarray, K_nominal: np.ndarray, C: np.ndarray, trim: np.ndarray, integral: np.ndarray,
               pwm_prev: np.ndarray, K: np.ndarray, K_twin: np.ndarray, K_e: np.ndarray, K_s: np.ndarray,
               phi: np.ndarray, gam: np.ndarray, fp: np.ndarray, cons: np.ndarray, fs: np.ndarray,
               theta_s: np.ndarray, theta_e: np.ndarray, P: np.ndarray, twin_integral: np.ndarray,
               twin_pwm: np.ndarray, model: np.ndarray, x: np.ndarray, r: np.ndarray, dt_s: float, out: np.ndarray,
               diag: np.ndarray) -> None:
    """``QuadFuzzy.step``: the gain factors (103)-(109), (113) from the scheduler's parameters ``theta_s``; when
    one changed, the integral reset that keeps u continuous (``K_e``, ``K_s``: the blocks of ``K_nominal``,
    C-contiguous); ``K`` (4, 16) becomes ``K_nominal`` with the channels' rows scaled; the law (95) on it; the
    reference model (``model``: x and the motor force deviations) one step through ``phi``, ``gam`` under its
    own baseline law (``K_twin``, ``twin_integral``, ``twin_pwm``); every ``ekf_period_steps`` the EKF on
    ``theta_e``, ``P`` towards the target of the module text of :mod:`uvpilot.control.quad_fuzzy`, whose
    estimate the scheduler then takes. ``out`` as :func:`uvpilot.kernels.quad_control.baseline_step`'s,
    ``diag`` (``D_*``, 34)."""
    eps = r - np.dot(C, x)
    err, d_err = np.empty(3), np.empty(3)
    for c in range(3):
        err[c] = eps[_OUTPUT_IDX[c]]
        d_err[c] = -x[_VELOCITY_IDX[c]]
    kappa, regulation, fallback = np.empty(3), np.empty(3), np.empty(3)
    scheduler_step(fp, cons, theta_s, err, d_err, kappa, regulation, fallback)
    same = True
    for c in range(3):
        if kappa[c] != fs[S_KAPPA + c]:
            same = False
    if not same:  # bumpless: u continuous (bumpless_integral)
        ratio = np.ones(4)
        for c in range(3):
            ratio[c] = fs[S_KAPPA + c] / kappa[c]
        ksx = np.dot(K_s, x)
        v = np.dot(K_e, integral) + ksx
        integral[:] = np.linalg.solve(K_e, ratio * v - ksx)
    for c in range(3):
        fs[S_KAPPA + c] = kappa[c]
    K[:, :] = K_nominal
    for c in range(3):
        for j in range(16):
            K[c, j] = K[c, j] * kappa[c]
    kc.baseline_step(lp, K, C, trim, integral, pwm_prev, x, r, dt_s, out, diag)

    # the fault-free reference model, one step under its own baseline law
    x_m = model[0:12].copy()
    twin_out, twin_diag = np.empty(kc.N_OUT), np.empty(16)
    kc.baseline_step(lp, K_twin, C, trim, twin_integral, twin_pwm, x_m, r, dt_s, twin_out, twin_diag)
    du = twin_out[kc.O_PWM:kc.O_PWM + 4] - lp[kc.L_HOVER_PWM]
    model[:] = np.dot(phi, model) + np.dot(gam, du)
    eps_m = r - np.dot(C, x_m)
    err_m, d_err_m = np.empty(3), np.empty(3)
    for c in range(3):
        err_m[c] = eps_m[_OUTPUT_IDX[c]]
        d_err_m[c] = -x_m[_VELOCITY_IDX[c]]

    fs[S_STEPS] += 1.0
    target = np.full(3, math.nan)
    updated = np.zeros(3)
    if fs[S_STEPS] % fp[F_EKF_PERIOD] == 0.0:
        for c in range(3):
            a = _clip((abs(err[c]) - abs(err_m[c])) / fp[F_TARGET_E_MAX], 0.0, 1.0)
            b = _clip((abs(d_err[c]) - abs(d_err_m[c])) / fp[F_TARGET_DE_MAX], 0.0, 1.0)
            target[c] = 0.5 * (a + b)
        ekf_step(fp, cons, theta_e, P, err, d_err, target, updated)
        if updated[0] != 0.0 or updated[1] != 0.0 or updated[2] != 0.0:
            theta_s[:, :] = theta_e
    for c in range(3):
        diag[D_GAIN_FACTOR + c] = kappa[c]
        diag[D_REGULATION + c] = regulation[c]
        diag[D_FALLBACK + c] = fallback[c]
        diag[D_EKF_UPDATED + c] = updated[c]
        diag[D_EKF_TARGET + c] = target[c]
        diag[D_MODEL_ERROR + c] = err_m[c]
