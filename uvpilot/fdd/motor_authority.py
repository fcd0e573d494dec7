"""What a quadrotor's fault estimate says about its remaining thrust: can it still hover?

The 4.2 adaptive FTTC (:mod:`uvpilot.control.quad_aftc`) estimates each motor's lost thrust
in PWM units, ``f_hat_i`` = (healthy - delivered thrust) / K_m. A motor that has lost the
fraction l_i of its effectiveness and is commanded u_i (steady, F = K_m u) loses
``l_i K_m u_i``, so ``l_i = f_hat_i / u_i``: its estimated effectiveness is
``1 - f_hat_i / u_i``. With those, :func:`uvpilot.models.quadrotor.max_level_thrust_n`
is the most thrust the vehicle can make while level; below its weight no controller holds
altitude, and a motor at (almost) no effectiveness is an outage, which a four-motor
vehicle cannot fly with either.

Pure functions; the daemon's failsafe calls :func:`hover_authority_lost`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.quadrotor import QuadrotorParams, max_level_thrust_n

__all__ = ["MIN_EVIDENCE_PWM", "estimated_effectiveness", "hover_authority_lost"]

#: Below this command a motor's loss ratio f_hat / u is not evidence (idle or nearly so).
MIN_EVIDENCE_PWM = 1e-3


def estimated_effectiveness(f_hat_pwm: ArrayLike, pwm: ArrayLike) -> np.ndarray:
    """``1 - f_hat_i / u_i`` clipped to [0, 1] per motor; 1 (no evidence) where u_i is tiny or a value is NaN."""
    f = np.asarray(f_hat_pwm, dtype=float)
    u = np.asarray(pwm, dtype=float)
    if f.shape != (4,) or u.shape != (4,):
        raise ValueError(f"f_hat_pwm and pwm must be (4,), got {f.shape} and {u.shape}")
    eff = np.ones(4)
    ok = np.isfinite(f) & np.isfinite(u) & (u >= MIN_EVIDENCE_PWM)
    eff[ok] = np.clip(1.0 - f[ok] / u[ok], 0.0, 1.0)
    return eff


def hover_authority_lost(quad: QuadrotorParams, f_hat_pwm: ArrayLike, pwm: ArrayLike,
                         min_effectiveness: float) -> bool:
    """True when the estimate leaves a motor below ``min_effectiveness`` or less level thrust than the weight.

    ``quad`` is the airframe (its nominal mass: a payload the controller does not know
    about is not counted).
    """
    eff = estimated_effectiveness(f_hat_pwm, pwm)
    if np.any(eff < min_effectiveness):
        return True
    return max_level_thrust_n(quad, eff) < quad.weight_n
