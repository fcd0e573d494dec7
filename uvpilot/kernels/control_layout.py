"""The los-heading law's arrays as :mod:`uvpilot.kernels.control`'s kernels read them: the parameters
``p`` (``C_*``, :func:`control_params`), the state ``s`` (``H_*``) and the diagnostics (``CD_*``).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.control.heading import heading_gains
from uvpilot.control.params import ControlParams
from uvpilot.models.vessel import VesselParams

__all__ = ["control_params", "control_state"]

(C_K_PSI, C_OMEGA_R, C_KI, C_M33, C_D33, C_R_MAX, C_FILTER_S, C_MAX_MOMENT,
 C_M11, C_D11, C_BANDWIDTH, C_TI, C_MIN_N, C_MAX_N,
 C_MOMENT_PER_UNIT, C_S_LO, C_S_HI, C_P_LO, C_P_HI) = range(19)
N_PARAMS = 19

H_PSI_D_PREV, H_PSI_D_PREV_SET, H_R_D, H_INTEGRAL, S_INTEGRAL = range(5)
N_STATE = 5

(CD_HEADING_ERROR, CD_YAW_RATE_CMD, CD_YAW_RATE_REF, CD_TAU_R, CD_HEADING_SATURATED,
 CD_SPEED_ERROR, CD_TAU_U, CD_SPEED_SATURATED) = range(8)
N_DIAG = 8
#: the reference's diagnostics keys, in ``CD_*`` order
DIAG_KEYS = ("heading_error_rad", "yaw_rate_cmd_rad_s", "yaw_rate_ref_rad_s", "tau_r_nm", "heading_saturated",
             "speed_error_mps", "tau_u_n", "speed_saturated")


def control_params(vessel: VesselParams, control: ControlParams) -> np.ndarray:
    """The numbers of ``LosHeadingController(vessel, control)`` and of the allocation."""
    h, sp = control.heading, control.speed
    g = heading_gains(h, vessel.m33, vessel.d33)
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    s_lo, s_hi = vessel.steering.actuator.bounds
    return np.array([g.k_psi_per_s, g.omega_r_rad_s, g.ki, g.m33, g.d33, h.max_yaw_rate_rad_s, h.yaw_rate_filter_s,
                     vessel.max_yaw_moment_nm, vessel.m11, vessel.d11, sp.bandwidth_rad_s, sp.integral_time_s,
                     p_lo, p_hi, vessel.steering.moment_per_unit, s_lo, s_hi, p_lo, p_hi], dtype=np.float64)


def control_state() -> np.ndarray:
    return np.zeros(N_STATE)
