"""The 4.4 laws' per-step algebra on flat arrays: :class:`uvpilot.control.tracking.LpvFtcTracking` (lpv-ftc) and
:class:`~uvpilot.control.tracking.LpvLqrTracking` (lpv-lqr) with the law
:class:`uvpilot.control.lpv_ftc.LpvFtcController` (the scheduled gain (194), the smooth switch (225), the
integrals (182) with conditional integration, the saturation), the mass estimator :class:`uvpilot.fdd.mass_estimator.MassEstimator` (217)-(220) and the fault
observer :class:`uvpilot.fdd.lpv_fault_observer.LpvFaultObserver` (197)-(206); and the fault report's decisions
on the observer's two effectiveness estimates (:class:`uvpilot.fdd.fault_decision.FaultDecider` with isolation).

The designs (the law's vertex gains and box, the observer's vertex gains and T) stay Python-side and come in as
arrays: :func:`lpv_params` packs the numbers that never change into ``p`` (``L_*``); the law's gains ``kv``
(``(N, 2, 5)``) and its box ``box`` (the lower corner then the upper, empty for lpv-lqr's fixed gain) are what a
re-design (:meth:`LpvFtcController.retarget`) replaces. The state is ``s`` (``LS_*``), the step's diagnostics go
into ``d`` in :data:`DIAG_KEYS` order.

Each kernel repeats its reference's floating-point operations in order. The small matrix products the reference
leaves to numpy (``K @ x_a``, ``Phi' T e``, ``M l``, ``Phi_f' Phi_f``, the tensordot ``sum mu_i K_i``) go through
numba's ``np.dot``, the same BLAS calls numpy makes (BLAS groups their sums its own way, with fused multiply-adds,
so a loop summing left to right would differ in the last place): called from Python (the 4.4 scenario runner),
:func:`law_step` is the reference bit for bit. Inlined into :func:`uvpilot.kernels.gnc.lpv_gnc_step` a few
results still come out one unit in the last place apart, so the pipeline twin agrees within 1e-12
(tests/test_lpv_compiled_twin.py), its float32 commands to the bit.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.adaptive_ftc import DP_CLEAR, DS_DETECTED, DS_DEVIATION, decider_reset, decider_step
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import py_max, wrap_pi
# the layout (lpv_ftc_layout.py), read as lpv_ftc's by these kernels and by their callers
from uvpilot.kernels.lpv_ftc_layout import (  # noqa: F401
    law_gains, lpv_params, lpv_params_of, lpv_state, report_arrays, DIAG_KEYS, D_EFF_RUDDER, D_EFF_THRUST,
    D_FALLBACK, D_MASS, D_PSI, D_R, D_RAW_TAU, D_RAW_THETA, D_SAT_RUDDER, D_SAT_THRUST, D_TAU, D_THETA, D_U, LS_EFF,
    LS_ERR, LS_ERR_SET, LS_K, LS_K_SET, LS_LAST_CMD, LS_MASS, LS_ME_H, LS_ME_P, LS_ME_XI, LS_ME_XI_SET, LS_OB_AXF,
    LS_OB_M, LS_OB_N, LS_OB_PHIF, LS_OB_XHAT, LS_OB_XHAT_SET, LS_OB_XI, LS_PSI, LS_PSI_SET, LS_YAW, LS_Z, L_D11,
    L_D33_0, L_D33_PER_KG, L_K_PER, L_LIM_TAU, L_LIM_THETA, L_M11_OFF, L_M33, L_MASS_MAX, L_MASS_MIN, L_ME_FORGET,
    L_ME_LAMBDA, L_ME_MASS0, L_ME_P0, L_ME_PMAX, L_N_THETA, L_OB_BOUNDARY, L_OB_BOX_HI, L_OB_BOX_LO, L_OB_G0,
    L_OB_G1, L_OB_HI, L_OB_KF, L_OB_KFF, L_OB_LO, L_OB_T, L_OB_W1, L_OB_W2, L_SWITCH_RATE, N_DIAG, N_PARAMS,
    N_REPORT, N_STATE, R_ISOLATED, R_MASS)

__all__ = ["lpv_params", "lpv_params_of", "law_gains", "lpv_state", "lpv_reset", "lpv_step", "law_step", "report_state",
           "report_reset", "report_step",
           "DIAG_KEYS", "py_remainder"]


@njit(cache=True)
def lpv_reset(p: np.ndarray, s: np.ndarray) -> None:
    """``LpvFtcTracking.reset()``: the law with no gain yet and zero integrals, the estimators at the design
    point (nominal mass, healthy actuators), no heading yet."""
    s[:] = 0.0
    s[LS_MASS] = p[L_ME_MASS0]
    s[LS_EFF] = 1.0
    s[LS_EFF + 1] = 1.0
    s[LS_ME_P] = p[L_ME_P0]


@njit(cache=True)
def py_remainder(x: float, y: float) -> float:
    """``math.remainder(x, y)`` for finite x and y > 0, as CPython computes it (exact)."""
    absx = abs(x)
    m = np.fmod(absx, y)
    c = y - m
    if m < c:
        r = m
    elif m > c:
        r = -c
    else:  # half way: the even multiple
        r = m - 2.0 * np.fmod(0.5 * (absx - m), y)
    return math.copysign(1.0, x) * r


@njit(cache=True)
def _weights(th: np.ndarray, lo: np.ndarray, hi: np.ndarray, mu: np.ndarray) -> None:
    """:func:`uvpilot.control.synthesis.bounding_box_weights` of the first ``lo.size`` entries of ``th``."""
    k = lo.size
    sv = np.empty(k)
    for j in range(k):
        v = (th[j] - lo[j]) / (hi[j] - lo[j])
        sv[j] = 0.0 if v < 0.0 else 1.0 if v > 1.0 else v
    for i in range(2 ** k):
        w = (sv[0] if i & 1 else 1.0 - sv[0])
        for j in range(1, k):
            w *= sv[j] if (i >> j) & 1 else 1.0 - sv[j]
        mu[i] = w


@njit(cache=True)
def _law_step(p: np.ndarray, kv: np.ndarray, box: np.ndarray, s: np.ndarray, dt_s: float, x: np.ndarray,
              y0: float, y1: float, delta: np.ndarray, cmd: np.ndarray, raw: np.ndarray, sat: np.ndarray) -> bool:
    """``LpvFtcController.step``; returns the fallback flag (a NaN input: the last command held)."""
    bad = False
    for i in range(3):
        if not math.isfinite(x[i]):
            bad = True
    if not (math.isfinite(y0) and math.isfinite(y1)):
        bad = True
    n_box = box.size // 2
    if n_box > 0:
        for j in range(n_box):
            if not math.isfinite(delta[j]):
                bad = True
    if bad:
        cmd[0], cmd[1] = s[LS_LAST_CMD], s[LS_LAST_CMD + 1]
        raw[0], raw[1] = cmd[0], cmd[1]
        sat[0] = sat[1] = False
        return True
    n_v = kv.shape[0]
    mu = np.ones((1, n_v))
    if n_box > 0:
        _weights(delta, box[:n_box], box[n_box:], mu[0])
    # (194): numpy's tensordot is this product, so BLAS sums it as it does there
    target = np.dot(mu, kv.reshape((n_v, 10)))[0]
    # (225): K = K_target + (K - K_target) exp(-tau dt), the target at once with no K yet
    decay = math.exp(-p[L_SWITCH_RATE] * dt_s)
    K = np.empty((2, 5))
    for j in range(10):
        k = target[j] if s[LS_K_SET] == 0.0 else target[j] + (s[LS_K + j] - target[j]) * decay
        s[LS_K + j] = k
        K[j // 5, j % 5] = k
    s[LS_K_SET] = 1.0
    e_psi = py_remainder(x[1] - y1, 2 * math.pi)
    e0, e2 = x[0] - y0, x[2]
    xa = np.array([s[LS_Z], s[LS_Z + 1], e0, e_psi, e2])
    kx = np.dot(K, xa)
    lim = (p[L_LIM_TAU], p[L_LIM_THETA])
    ff = (p[L_D11] * y0, 0.0)
    for r in range(2):
        raw[r] = ff[r] + kx[r]
        cmd[r] = -lim[r] if raw[r] < -lim[r] else lim[r] if raw[r] > lim[r] else raw[r]
        sat[r] = abs(raw[r]) > lim[r]
    # conditional integration: freeze an integrator whose channel it would push further into saturation
    zdot = [-e0, -e_psi]
    for k in range(2):
        freeze = False
        for c in range(2):
            push = K[c, k] * zdot[k]  # K[:, :2] diag(zdot): one term of each sum is not zero
            if sat[c] and push != 0.0 and np.sign(raw[c]) == np.sign(push):
                freeze = True
        if freeze:
            zdot[k] = 0.0
    s[LS_Z] = s[LS_Z] + dt_s * zdot[0]
    s[LS_Z + 1] = s[LS_Z + 1] + dt_s * zdot[1]
    s[LS_LAST_CMD], s[LS_LAST_CMD + 1] = cmd[0], cmd[1]
    s[LS_ERR_SET] = 1.0
    s[LS_ERR], s[LS_ERR + 1], s[LS_ERR + 2] = e0, e_psi, e2
    return False


@njit(cache=True)
def _step_inputs_finite(dt_s: float, x: np.ndarray, u: np.ndarray) -> bool:
    """Whether an estimator's step has a finite dt > 0, a finite state ``x[0:3]`` and input ``u[0:2]`` (the
    reference estimators' input check: a step without them is a fallback)."""
    ok = math.isfinite(dt_s) and dt_s > 0
    for i in range(3):
        ok = ok and math.isfinite(x[i])
    return ok and math.isfinite(u[0]) and math.isfinite(u[1])


@njit(cache=True)
def _mass_step(p: np.ndarray, s: np.ndarray, dt_s: float, x: np.ndarray, u: np.ndarray, eff_r: float) -> bool:
    """``MassEstimator.step`` (217)-(220); returns the fallback flag (a NaN input leaves the estimate)."""
    if not (math.isfinite(eff_r) and _step_inputs_finite(dt_s, x, u)):
        return True
    lam = p[L_ME_LAMBDA]
    sig0, sig1 = x[0], x[2]
    if s[LS_ME_XI_SET] == 0.0:
        s[LS_ME_XI], s[LS_ME_XI + 1] = sig0 / lam, sig1 / lam
        s[LS_ME_XI_SET] = 1.0
    h = s[LS_ME_H:LS_ME_H + 4]
    w0 = sig0 - lam * s[LS_ME_XI]
    w1 = sig1 - lam * s[LS_ME_XI + 1]
    z0 = h[2] - p[L_D11] * h[0] - p[L_M11_OFF] * w0
    z1 = p[L_N_THETA] * h[3] - p[L_D33_0] * h[1] - p[L_M33] * w1
    phi = np.array([w0, p[L_D33_PER_KG] * h[1]])
    mass = s[LS_MASS]
    eps = np.array([z0 - mass * phi[0], z1 - mass * phi[1]])
    pp = np.dot(phi, phi)
    n2 = 1.0 + pp
    P = s[LS_ME_P]
    dm = P * np.dot(phi, eps) / n2
    lo, hi = p[L_MASS_MIN], p[L_MASS_MAX]
    if (mass <= lo and dm < 0) or (mass >= hi and dm > 0):  # (220)
        dm = 0.0
    v = mass + dt_s * dm
    s[LS_MASS] = lo if v < lo else hi if v > hi else v
    dP = p[L_ME_FORGET] * P - P ** 2 * pp / n2
    v = P + dt_s * dP
    pmax = p[L_ME_PMAX]
    s[LS_ME_P] = 1e-9 if v < 1e-9 else pmax if v > pmax else v
    a = math.exp(-lam * dt_s)
    b = (1.0 - a) / lam
    s[LS_ME_XI] = a * s[LS_ME_XI] + b * sig0
    s[LS_ME_XI + 1] = a * s[LS_ME_XI + 1] + b * sig1
    h[0] = a * h[0] + b * x[0]
    h[1] = a * h[1] + b * x[2]
    h[2] = a * h[2] + b * u[0]
    h[3] = a * h[3] + b * (eff_r * u[1])
    return False


@njit(cache=True)
def _observer_step(p: np.ndarray, ko: np.ndarray, s: np.ndarray, dt_s: float, x: np.ndarray, u: np.ndarray,
                   mass_kg: float) -> bool:
    """``LpvFaultObserver.step`` (197)-(206) at ``delta = [1/m11, m, 1]``; returns the fallback flag. Its matrix
    products are numpy's, through the same BLAS calls."""
    inv_m11 = 1.0 / (mass_kg + p[L_M11_OFF])
    if not (math.isfinite(inv_m11) and math.isfinite(mass_kg) and _step_inputs_finite(dt_s, x, u)):
        return True
    kf = p[L_OB_KF]
    if s[LS_OB_XHAT_SET] == 0.0:
        for i in range(3):
            s[LS_OB_XHAT + i] = x[i]
            s[LS_OB_XI + i] = x[i] / kf
        s[LS_OB_XHAT_SET] = 1.0
    xhat = s[LS_OB_XHAT:LS_OB_XHAT + 3].copy()
    xi = s[LS_OB_XI:LS_OB_XI + 3].copy()
    # LpvUsvModel.matrices(delta)
    A = np.zeros((3, 3))
    A[0, 0], A[1, 2], A[2, 2] = -p[L_D11] * inv_m11, 1.0, -(p[L_D33_0] + p[L_D33_PER_KG] * mass_kg) / p[L_M33]
    B = np.zeros((3, 2))
    B[0, 0], B[2, 1] = inv_m11, 1.0 * p[L_N_THETA] / p[L_M33]
    mu = np.empty((1, ko.shape[0]))
    _weights(np.array([inv_m11, mass_kg, 1.0]), p[L_OB_BOX_LO:L_OB_BOX_LO + 3], p[L_OB_BOX_HI:L_OB_BOX_HI + 3], mu[0])
    K = np.dot(mu, ko.reshape((ko.shape[0], 9))).reshape((3, 3))  # (198)
    Phi = np.empty((3, 2))
    for r in range(3):
        for c in range(2):
            Phi[r, c] = B[r, c] * u[c]
    e = xhat - x
    Axf = s[LS_OB_AXF:LS_OB_AXF + 3].copy()
    y_f = x - kf * xi - Axf
    M = s[LS_OB_M:LS_OB_M + 4].copy().reshape((2, 2))
    N = s[LS_OB_N:LS_OB_N + 2].copy()
    eff = s[LS_EFF:LS_EFF + 2].copy()
    Nt = np.dot(M, eff) - N
    nrm = py_max(math.sqrt(np.dot(Nt, Nt)), p[L_OB_BOUNDARY])
    R = np.dot(M, p[L_OB_W1] * Nt / nrm) + np.dot(M, p[L_OB_W2] * Nt)  # (206)
    T = p[L_OB_T:L_OB_T + 9].copy().reshape((3, 3))
    g = np.dot(np.dot(Phi.T, T), e) + R
    lo, hi = p[L_OB_LO], p[L_OB_HI]
    for c in range(2):  # (205), projected
        v = eff[c] + dt_s * (-p[L_OB_G0 + c] * g[c])
        eff[c] = lo if v < lo else hi if v > hi else v
    s[LS_EFF], s[LS_EFF + 1] = eff[0], eff[1]
    # observer (197), forward Euler at the step
    xn = xhat + dt_s * (np.dot(A, xhat) + np.dot(Phi, eff) - np.dot(K, e))
    # (202) with y_f and H[Phi] taken at the same instant, then the filters (exact zero-order hold)
    cf = math.exp(-p[L_OB_KFF] * dt_s)
    phif = s[LS_OB_PHIF:LS_OB_PHIF + 6].copy().reshape((3, 2))
    Mn = cf * M + (1 - cf) * np.dot(phif.T, phif)
    Nn = cf * N + (1 - cf) * np.dot(phif.T, y_f)
    a = math.exp(-kf * dt_s)
    b = (1.0 - a) / kf
    xin = a * xi + b * x
    axn = a * Axf + b * np.dot(A, x)
    phin = a * phif + b * Phi
    for i in range(3):
        s[LS_OB_XHAT + i] = xn[i]
        s[LS_OB_XI + i] = xin[i]
        s[LS_OB_AXF + i] = axn[i]
        for c in range(2):
            s[LS_OB_PHIF + 2 * i + c] = phin[i, c]
    for r in range(2):
        s[LS_OB_N + r] = Nn[r]
        for c in range(2):
            s[LS_OB_M + 2 * r + c] = Mn[r, c]
    return False


@njit(cache=True)
def lpv_step(p: np.ndarray, kv: np.ndarray, box: np.ndarray, ko: np.ndarray, s: np.ndarray, dt_s: float,
             surge_mps: float, yaw_rad: float, yaw_rate_rad_s: float, speed_cmd_mps: float, heading_cmd_rad: float,
             d: np.ndarray) -> tuple[float, float]:
    """``LpvFtcTracking.step``: (tau_u N, tau_r N m) and the diagnostics into ``d``.

    The state ``x = [u_u, psi, r]`` with psi made continuous across +-180 deg, the scheduling vector from the
    last step's estimates (its first ``box.size // 2`` entries: a re-design's box holds the mass parameters
    only), the law, then the mass estimator and the observer on the command sent.
    """
    if math.isfinite(yaw_rad):  # LpvFtcTracking.state
        if s[LS_PSI_SET] == 0.0 or not math.isfinite(s[LS_PSI]):
            s[LS_PSI] = yaw_rad
        else:
            s[LS_PSI] += wrap_pi(yaw_rad - s[LS_YAW])
        s[LS_PSI_SET] = 1.0
        s[LS_YAW] = yaw_rad
    psi = s[LS_PSI] if s[LS_PSI_SET] != 0.0 and math.isfinite(yaw_rad) else math.nan
    cmd = law_step(p, kv, box, ko, s, dt_s, np.array([surge_mps, psi, yaw_rate_rad_s]), speed_cmd_mps,
                   heading_cmd_rad, d)
    return cmd[0], p[L_K_PER] * cmd[1]


@njit(cache=True)
def law_step(p: np.ndarray, kv: np.ndarray, box: np.ndarray, ko: np.ndarray, s: np.ndarray, dt_s: float,
             x: np.ndarray, speed_cmd_mps: float, heading_cmd_rad: float, d: np.ndarray) -> np.ndarray:
    """The law on ``x = [u_u, psi, r]`` of (178) with the estimators after it, on the command sent: the
    ``[tau N, theta rad]`` command, the diagnostics into ``d`` (the 4.4 scenario runner's composition, and
    :func:`lpv_step`'s once it has the continuous heading)."""
    mass = s[LS_MASS]
    eff_r = s[LS_EFF + 1]
    delta = np.array([1.0 / (mass + p[L_M11_OFF]), mass, eff_r])  # LpvDesign.scheduling
    cmd = np.empty(2)
    raw = np.empty(2)
    sat = np.zeros(2, dtype=np.bool_)
    fb_law = _law_step(p, kv, box, s, dt_s, x, speed_cmd_mps, heading_cmd_rad, delta, cmd, raw, sat)
    fb_mass = _mass_step(p, s, dt_s, x, cmd, eff_r)
    fb_obs = _observer_step(p, ko, s, dt_s, x, cmd, s[LS_MASS])
    d[D_U], d[D_PSI], d[D_R] = x[0], x[1], x[2]
    d[D_TAU], d[D_THETA], d[D_RAW_TAU], d[D_RAW_THETA] = cmd[0], cmd[1], raw[0], raw[1]
    d[D_SAT_THRUST] = 1.0 if sat[0] else 0.0
    d[D_SAT_RUDDER] = 1.0 if sat[1] else 0.0
    d[D_MASS], d[D_EFF_THRUST], d[D_EFF_RUDDER] = s[LS_MASS], s[LS_EFF], s[LS_EFF + 1]
    d[D_FALLBACK] = 1.0 if fb_law or fb_mass or fb_obs else 0.0
    return cmd


def report_state() -> tuple[np.ndarray, np.ndarray]:
    """The two deciders' states (thrust, rudder; ``DS_*`` columns) and the report's (``R_*``), reset."""
    ds, rs = report_arrays()
    report_reset(ds, rs)
    return ds, rs


@njit(cache=True)
def report_reset(ds: np.ndarray, rs: np.ndarray) -> None:
    """``FaultReport.reset()``: nothing detected or isolated, the estimates NaN."""
    decider_reset(ds[0])
    decider_reset(ds[1])
    rs[R_MASS] = math.nan
    rs[R_ISOLATED] = -1.0


@njit(cache=True)
def report_step(dp: np.ndarray, ds: np.ndarray, rs: np.ndarray, dt_s: float, d: np.ndarray) -> None:
    """``FaultReport.step`` on the step's diagnostics: the estimates taken, each channel's detection
    (:func:`uvpilot.kernels.adaptive_ftc.decider_step`), then ``FaultDecider``'s isolation: the detected channel
    of the largest deviation (the lower index on a tie), kept unless another exceeds it by the clear fraction."""
    rs[R_MASS] = d[D_MASS]
    decider_step(dp[0], ds[0], dt_s, d[D_EFF_THRUST])
    decider_step(dp[1], ds[1], dt_s, d[D_EFF_RUDDER])
    on0, on1 = ds[0, DS_DETECTED] != 0.0, ds[1, DS_DETECTED] != 0.0
    dev0, dev1 = ds[0, DS_DEVIATION], ds[1, DS_DEVIATION]
    if on0 and on1:
        isolated = 0 if dev0 >= dev1 else 1
    elif on0:
        isolated = 0
    elif on1:
        isolated = 1
    else:
        isolated = -1
    kept = int(rs[R_ISOLATED])
    if isolated >= 0 and kept >= 0 and ds[kept, DS_DETECTED] != 0.0 and \
            ds[isolated, DS_DEVIATION] - ds[kept, DS_DEVIATION] <= dp[0, DP_CLEAR]:
        isolated = kept
    rs[R_ISOLATED] = float(isolated)
