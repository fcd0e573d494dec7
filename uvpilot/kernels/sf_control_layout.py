"""The 3.2 laws' arrays as :mod:`uvpilot.kernels.sf_control`'s kernels read them: the parameters ``p``
(``SP_*`` scalars and the matrices at the ``SM_*`` offsets), the state ``s`` (``SS_*``), the
diagnostics (:data:`DIAG_KEYS`, ``D_*``), and :func:`sf_params` that packs a controller's numbers.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["sf_params", "sf_state", "DIAG_KEYS", "N_PARAMS", "N_STATE", "N_DIAG"]

N_X, N_W = 6, 2  # the augmented state [z, e, psi_e, r, v, theta] of (49) and the two disturbance channels

# scalars: the law's limits, its kind, the rudder estimate's actuator, the QP's numbers
(SP_DT, SP_T, SP_RATE, SP_MARGIN, SP_A, SP_B, SP_CONSTRAINED, SP_ESTIMATOR, SP_TIME_VARYING, SP_K_PER, SP_RUD_A,
 SP_RUD_B, SP_RUD_RATE, SP_RUD_LO, SP_RUD_HI, SP_QUAD, SP_LIN0, SP_LIN1, SP_SLACK_W, SP_YAW_LIMIT, SP_S_GU,
 SP_QP_T, SP_QP_RATE, SP_QP_A, SP_QP_B, SP_RUDDER_INDEX) = range(26)
# matrices, row by row
SM_K = 26                                   # (6,) the normal gain of (50)
SM_PHI = SM_K + N_X                         # (6, 6) the observer's transition over dt
SM_GAM = SM_PHI + N_X * N_X                 # (6, 6) its input integral
SM_B = SM_GAM + N_X * N_X                   # (6, 1)
SM_G = SM_B + N_X                           # (6, 2)
SM_L = SM_G + N_X * N_W                     # (6, 6) the observer gain of (63)
SM_AL = SM_L + N_X * N_X                    # (6, 6) A + L
SM_H = SM_AL + N_X * N_X                    # (2, 6) G^T P
SM_GAMMA = SM_H + N_W * N_X                 # (2, 2) the adaptation gain of (67)
SM_LO = SM_GAMMA + N_W * N_W                # (2,) the projection box
SM_HI = SM_LO + N_W
SM_L0_INIT = SM_HI + N_W                    # (2, 6) L0 at reset, -G^+ A_L
SM_X_EQ = SM_L0_INIT + N_W * N_X            # (6, 2) x_eq per unit disturbance
SM_S_PHI = SM_X_EQ + N_X * N_W              # (6,) S Phi of the QP's prediction
SM_S_GW = SM_S_PHI + N_X                    # (2,) S Gamma_w
N_PARAMS = SM_S_GW + N_W

# the law: the integral z, the last command, the last step's diagnostics (a fallback keeps them); the observer;
# the rudder estimate and its clock
SS_Z, SS_U_PREV, SS_UN, SS_UAD, SS_WHAT, SS_SAT = 0, 1, 2, 3, 4, 6
SS_XH = 7
SS_W = SS_XH + N_X
SS_WC = SS_W + N_W
SS_L0 = SS_WC + N_W
SS_E = SS_L0 + N_W * N_X
SS_XPREV_SET = SS_E + N_X
SS_XPREV = SS_XPREV_SET + 1
SS_RUD_POS = SS_XPREV + N_X
SS_RUD_OUT = SS_RUD_POS + 1
SS_RUD_T = SS_RUD_OUT + 1
SS_QP_SLACK = SS_RUD_T + 1
SS_QP_BOX = SS_QP_SLACK + 1
SS_QP_YAW = SS_QP_BOX + 1
SS_QP_EMPTY = SS_QP_YAW + 1
N_STATE = SS_QP_EMPTY + 1

#: the reference's diagnostics keys (SfTracking.step, before the surge PI's), in ``d``'s order
DIAG_KEYS = ("sf_e_m", "sf_psi_e_rad", "sf_rudder_est_rad", "sf_u_c_rad", "sf_u_normal_rad", "sf_u_ad_rad",
             "sf_w_hat_yaw", "sf_w_hat_sway", "sf_fallback", "sf_saturated")
(D_E, D_PSI_E, D_RUDDER, D_U_C, D_U_N, D_U_AD, D_W_YAW, D_W_SWAY, D_FALLBACK, D_SATURATED) = range(10)
D_DIVERGED = 10  # 1: L0 of (75) left the finite numbers (the reference raises SynthesisError)
N_DIAG = 11


def sf_params(tracking, dt_s: float | None) -> np.ndarray:
    """The numbers of an :class:`~uvpilot.control.tracking.SfTracking` for steps of ``dt_s``: its law's gain,
    limits and kind, its observer's matrices (the transition over ``dt_s`` as the observer caches it), its QP's
    coefficients and the rudder estimate's actuator. ``dt_s`` None: all but the transition (``SP_DT`` NaN), enough
    for :func:`sf_reset`."""
    law = tracking.law
    obs, qp = law.observer, law.compensator
    lim = law.limits
    act = tracking.rudder.params
    lo_r, hi_r = act.bounds
    p = np.zeros(N_PARAMS)
    p[SP_DT] = math.nan if dt_s is None else dt_s
    p[SP_T], p[SP_RATE], p[SP_MARGIN] = lim.rudder_rad, lim.rudder_rate_rad_s, lim.safety_margin_rad
    p[SP_A], p[SP_B] = lim.actuator_a_per_s, lim.actuator_b_per_s
    p[SP_CONSTRAINED] = 1.0 if law.spec.constrained else 0.0
    p[SP_ESTIMATOR] = 0.0 if obs is None else 1.0
    p[SP_K_PER] = tracking.steering_moment_per_unit
    p[SP_RUD_A], p[SP_RUD_B], p[SP_RUD_RATE], p[SP_RUD_LO], p[SP_RUD_HI] = (act.a_per_s, act.b_per_s,
                                                                           act.rate_limit, lo_r, hi_r)
    k = law.gain
    if k.shape != (N_X,):
        raise ValueError(f"the compiled Serret-Frenet law feeds back {N_X} states, not {k.shape}")
    p[SM_K:SM_K + N_X] = k
    if obs is not None:
        om = obs.matrices
        if om.B.shape != (N_X, 1) or om.G.shape != (N_X, N_W):
            raise ValueError("the compiled disturbance observer has one input and two disturbance channels")
        phi, gam = (np.zeros((N_X, N_X)), np.zeros((N_X, N_X))) if dt_s is None else obs.transition(dt_s)
        p[SP_TIME_VARYING] = 1.0 if obs.params.time_varying else 0.0
        for off, m in ((SM_PHI, phi), (SM_GAM, gam), (SM_B, om.B), (SM_G, om.G), (SM_L, om.L), (SM_AL, om.A_L),
                       (SM_H, om.H), (SM_GAMMA, om.gamma), (SM_LO, om.lower), (SM_HI, om.upper),
                       (SM_L0_INIT, om.L0_init)):
            flat = np.asarray(m, dtype=float).ravel()
            p[off:off + flat.size] = flat
        qpp, qc = qp.params, qp.coefficients
        p[SP_QUAD], p[SP_LIN0], p[SP_LIN1] = qc.quad, qc.lin_w[0], qc.lin_w[1]
        p[SP_SLACK_W], p[SP_YAW_LIMIT], p[SP_S_GU] = qpp.slack_weight, qpp.state_limit, qp.input_effect
        p[SP_QP_T], p[SP_QP_RATE] = qpp.rudder_limit_rad, qpp.rate_limit_rad_s
        p[SP_QP_A], p[SP_QP_B] = qc.actuator_a_per_s, qc.actuator_b_per_s
        p[SP_RUDDER_INDEX] = qc.rudder_index
        p[SM_X_EQ:SM_X_EQ + N_X * N_W] = qc.x_eq.ravel()
        p[SM_S_PHI:SM_S_PHI + N_X] = qc.s_phi
        p[SM_S_GW:SM_S_GW + N_W] = qc.s_gw
        if not qpp.constrained == law.spec.constrained:
            raise ValueError("the QP's and the law's constraint handling differ")
    return p


def sf_state() -> np.ndarray:
    return np.zeros(N_STATE)
