"""The 4.4 laws' arrays as :mod:`uvpilot.kernels.lpv_ftc`'s kernels read them: the parameters ``p``
(``L_*``), the state ``s`` (``LS_*``), the diagnostics (:data:`DIAG_KEYS`, ``D_*``), the fault report's
(``R_*``), and the functions that pack them and the gains from a design.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

__all__ = ["lpv_params", "lpv_params_of", "law_gains", "lpv_state", "report_arrays", "DIAG_KEYS"]

(L_LIM_TAU, L_LIM_THETA, L_D11, L_SWITCH_RATE, L_K_PER, L_ME_LAMBDA, L_ME_FORGET, L_ME_P0, L_ME_PMAX, L_ME_MASS0,
 L_M11_OFF, L_M33, L_D33_0, L_D33_PER_KG, L_N_THETA, L_MASS_MIN, L_MASS_MAX, L_OB_KF, L_OB_KFF, L_OB_G0, L_OB_G1,
 L_OB_W1, L_OB_W2, L_OB_BOUNDARY, L_OB_LO, L_OB_HI) = range(26)
L_OB_T = 26  # T of (200), 3 x 3 row by row
L_OB_BOX_LO = L_OB_T + 9  # the observer's scheduling box (the design's, three parameters)
L_OB_BOX_HI = L_OB_BOX_LO + 3
N_PARAMS = L_OB_BOX_HI + 3

# the law: integrals, last command and error (held on a NaN input, used by a retarget), the gain in use (225)
LS_Z = 0
LS_LAST_CMD = 2
LS_ERR_SET = 4
LS_ERR = 5
LS_K_SET = 8
LS_K = 9  # 2 x 5 row by row
# the tracking wrapper: the estimates it schedules with, the continuous heading
LS_MASS, LS_EFF, LS_PSI_SET, LS_PSI, LS_YAW = 19, 20, 22, 23, 24
# the mass estimator: covariance, the derivative filters' state, H[u], H[r], H[tau], H[l_r theta]
LS_ME_P, LS_ME_XI_SET, LS_ME_XI, LS_ME_H = 25, 26, 27, 29
# the fault observer: x_hat, the signal filters xi, H[Phi] (3 x 2), H[A x], M (2 x 2), N
LS_OB_XHAT_SET, LS_OB_XHAT, LS_OB_XI, LS_OB_PHIF, LS_OB_AXF, LS_OB_M, LS_OB_N = 33, 34, 37, 40, 46, 49, 53
N_STATE = 55

#: the reference's diagnostics keys (LpvFtcTracking.step), in ``d``'s order
DIAG_KEYS = ("lpv_u_mps", "lpv_psi_rad", "lpv_r_rad_s", "lpv_tau_n", "lpv_theta_rad", "lpv_raw_tau_n",
             "lpv_raw_theta_rad", "lpv_saturated_thrust", "lpv_saturated_rudder", "lpv_mass_hat_kg", "lpv_eff_thrust",
             "lpv_eff_rudder", "lpv_fallback")
(D_U, D_PSI, D_R, D_TAU, D_THETA, D_RAW_TAU, D_RAW_THETA, D_SAT_THRUST, D_SAT_RUDDER, D_MASS, D_EFF_THRUST,
 D_EFF_RUDDER, D_FALLBACK) = range(13)
N_DIAG = 13

#: the fault report beside the deciders' states: the mass estimate it reports (NaN before the first step) and
#: the isolated channel (-1: none)
R_MASS, R_ISOLATED = 0, 1
N_REPORT = 2


def lpv_params(tracking, vessel) -> np.ndarray:
    """The fixed numbers of an :class:`~uvpilot.control.tracking.LpvFtcTracking` (:func:`lpv_params_of` its law,
    estimators and design box) with the vessel's steering moment per unit."""
    return lpv_params_of(tracking.law, tracking.mass_estimator, tracking.observer, tracking.design.box,
                         vessel.steering.moment_per_unit)


def lpv_params_of(law, estimator, observer, box, moment_per_unit: float) -> np.ndarray:
    """The fixed numbers of a 4.4 law (its limits, feedforward and switch rate), its mass estimator (tuning and the
    model's coefficients) and fault observer (tuning, T, and ``box``: the design's three-parameter box its gains
    are scheduled on), and the moment per unit of steering (``tau_r`` of the rudder command)."""
    m, ep, op = estimator.model, estimator.params, observer.params
    if observer.weights != box.weights or box.lower.size != 3:
        raise ValueError("the compiled LPV observer schedules on the design's three-parameter box")
    if m.d11 != law.params.d11:
        raise ValueError("the compiled LPV law takes its feedforward d11 from the model")
    p = np.array([law.params.input_limits[0], law.params.input_limits[1], law.params.d11, law.params.switch_rate_per_s,
                  moment_per_unit, ep.filter_rate_per_s, ep.forgetting_per_s, ep.covariance0, ep.covariance_max,
                  estimator.mass0_kg, m.m11_offset_kg, m.m33_kg, m.d33_0, m.d33_per_kg, m.rudder_moment_per_rad_nm,
                  m.mass_min_kg, m.mass_max_kg, op.filter_rate_per_s, op.forgetting_per_s, op.gamma[0], op.gamma[1],
                  op.omega1, op.omega2, op.boundary, op.bounds[0], op.bounds[1],
                  *np.asarray(observer.T, dtype=float).ravel(), *box.lower, *box.upper], dtype=np.float64)
    assert p.shape == (N_PARAMS,)
    return p


def law_gains(law) -> tuple[np.ndarray, np.ndarray]:
    """An :class:`~uvpilot.control.lpv_ftc.LpvFtcController`'s vertex gains ``(N, 2, 5)`` and box (the lower
    corner, then the upper; empty for a fixed gain), as :func:`lpv_step` takes them."""
    kv = np.ascontiguousarray(law.gains.K, dtype=np.float64)
    return kv, (np.zeros(0) if law.box is None else np.concatenate([law.box.lower, law.box.upper]))


def lpv_state() -> np.ndarray:
    return np.zeros(N_STATE)


def report_arrays() -> tuple[np.ndarray, np.ndarray]:
    """The two deciders' states (thrust, rudder; ``DS_*`` columns) and the report's (``R_*``), not yet reset
    (:func:`uvpilot.kernels.lpv_ftc.report_reset`)."""
    return np.zeros((2, 4)), np.zeros(N_REPORT)
