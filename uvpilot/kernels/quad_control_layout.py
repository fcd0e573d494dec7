"""The quadrotor laws' arrays as :mod:`uvpilot.kernels.quad_control`'s kernels read them: the limits ``lp``
(``L_*``, :func:`limit_params`), the output (``O_*``, :data:`N_OUT`) and the diagnostics' lengths.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.models.quadrotor import QuadrotorParams

__all__ = ["limit_params", "N_OUT", "N_AFTC_DIAG", "N_LPV_DIAG"]

L_PWM_MIN, L_PWM_MAX, L_PWM_RATE, L_KM, L_HOVER_PWM, L_ARM, L_MOMENT, L_WM = range(8)
O_PWM, O_SAT, O_RATE_SAT = 0, 4, 8
N_OUT = 12
N_AFTC_DIAG = 22
N_LPV_DIAG = 30


def limit_params(q: QuadrotorParams) -> np.ndarray:
    """``lp`` of airframe ``q``: the PWM limits, K_m, the hover PWM, L, C and omega_m."""
    return np.array([q.pwm_min, q.pwm_max, q.pwm_rate_limit_per_s, q.motor_gain_n, q.hover_pwm, q.arm_m,
                     q.thrust_to_moment_m, q.motor_bandwidth_rad_s], dtype=np.float64)
