"""Fixed-step integration of autonomous ODEs x' = f(x).

Inputs that drive the system (forces, current) are held constant over a step by
the caller, who closes over them in ``f``; a time-dependent system is integrated
by augmenting the state with t (t' = 1).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["rk4_step"]


def rk4_step(f: Callable[[np.ndarray], np.ndarray], x: ArrayLike, dt_s: float) -> np.ndarray:
    """Advance x' = f(x) by one classical fourth-order Runge-Kutta step.

    Parameters
    ----------
    f:
        Right-hand side; takes and returns an array shaped like ``x``.
    x:
        State at the start of the step.
    dt_s:
        Step length in seconds, finite and > 0.

    Returns
    -------
    numpy.ndarray
        The state after ``dt_s``, a new float array (``x`` is not modified).

    References
    ----------
    E. Hairer, S. P. Norsett, G. Wanner, *Solving Ordinary Differential
    Equations I*, 2nd ed., Springer, 1993, sec. II.1 (the "classical" method).
    """
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    x0 = np.array(x, dtype=float)
    half = 0.5 * dt_s
    k1 = np.asarray(f(x0), dtype=float)
    if k1.shape != x0.shape:
        raise ValueError(f"f(x) has shape {k1.shape}, expected the shape of x {x0.shape}")
    k2 = np.asarray(f(x0 + half * k1), dtype=float)
    k3 = np.asarray(f(x0 + half * k2), dtype=float)
    k4 = np.asarray(f(x0 + dt_s * k3), dtype=float)
    return x0 + (dt_s / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
