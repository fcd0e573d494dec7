"""The step-argument checks and the PWM amplitude and rate limits every quadrotor inner law shares.

The motors take PWM within [pwm_min, pwm_max] and change by at most
``pwm_rate_limit_per_s * dt_s`` a step; each law forms its raw PWM demand and
passes it through :func:`limit_pwm`, which reports which motors each limit cut.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.quadrotor import QuadrotorParams

__all__ = ["check_step_args", "start_pwm", "limit_pwm"]


def check_step_args(dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``state`` (12,) and ``reference`` (4,) as float arrays.

    Raises
    ------
    ValueError
        For other shapes, or a ``dt_s`` that is not a finite number > 0.
    """
    x = np.asarray(state, dtype=float)
    r = np.asarray(reference, dtype=float)
    if x.shape != (12,) or r.shape != (4,):
        raise ValueError(f"state must be (12,) and reference (4,), got {x.shape} and {r.shape}")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    return x, r


def start_pwm(default_pwm: float, pwm: ArrayLike | float | None) -> np.ndarray:
    """The four motors' PWM a rate limit starts from: ``pwm`` (broadcast to (4,)), else ``default_pwm``."""
    if pwm is None:
        return np.full(4, default_pwm)
    return np.broadcast_to(np.asarray(pwm, dtype=float), (4,)).copy()


def limit_pwm(quad: QuadrotorParams, pwm_raw: np.ndarray, pwm_prev: np.ndarray,
              dt_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clip ``pwm_raw`` to [pwm_min, pwm_max], then to ``pwm_prev`` +- the rate limit times ``dt_s``.

    Returns
    -------
    The limited PWM (4,), and per motor whether the amplitude limit and whether
    the rate limit changed it.
    """
    pwm = np.clip(pwm_raw, quad.pwm_min, quad.pwm_max)
    step_max = quad.pwm_rate_limit_per_s * dt_s
    limited = np.clip(pwm, pwm_prev - step_max, pwm_prev + step_max)
    return limited, pwm != pwm_raw, limited != pwm
