"""Adaptive estimation of the overall mass of the surge-steering LPV model, after (217)-(220).

The mass enters (178) through ``m11 = m + m11_offset`` and ``d33 = d33_0 + k m``.
Filtering both equations with ``1/(s + lambda)`` removes the unmeasured derivatives
and leaves a model linear in m (Ioannou & Sun, sec. 2.4.1):

    z_u = H[tau] - d11 H[u_u] - m11_offset w_u = m w_u,           w_u = H[u_u']
    z_r = N_theta H[l_r theta] - d33_0 H[r] - m33 w_r = m k H[r],  w_r = H[r']

with ``H[x'] = x - lambda xi``, ``xi' = -lambda xi + x``, ``xi(0) = x(0)/lambda``.
The estimate follows a least-squares law with forgetting and the projection (220)
onto ``[mass_min, mass_max]``.

References
----------
P. A. Ioannou, J. Sun, *Robust Adaptive Control*, Prentice Hall, 1996, sec. 4.3.6
(least squares with forgetting factor), 4.4 (projection).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.discretisation import first_order_zoh
from uvpilot.models.lpv_usv import LpvUsvParams

__all__ = ["MassEstimatorParams", "MassEstimator", "MassEstimatorState"]


@dataclass(frozen=True)
class MassEstimatorParams:
    """Tuning of :class:`MassEstimator`.

    Attributes
    ----------
    filter_rate_per_s:
        ``lambda`` of the regressor filter ``1/(s + lambda)``.
    forgetting_per_s:
        Forgetting factor beta of the least-squares covariance.
    covariance0, covariance_max:
        Initial and largest covariance (kg^2 per unit regressor^2).
    """

    filter_rate_per_s: float = 2.0
    forgetting_per_s: float = 1.0
    covariance0: float = 1e5
    covariance_max: float = 1e7

    def __post_init__(self) -> None:
        for name in ("filter_rate_per_s", "forgetting_per_s", "covariance0", "covariance_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.covariance_max < self.covariance0:
            raise ValueError("covariance_max must be >= covariance0")


@dataclass(frozen=True)
class MassEstimatorState:
    """What a :class:`MassEstimator` carries from step to step: the estimate, its covariance, the derivative
    filters' states ``[xi_u, xi_r]`` (None before the first step) and the regressor filters
    ``H[u], H[r], H[tau], H[l_r theta]``."""

    mass_kg: float
    covariance: float
    derivative_filters: np.ndarray | None
    regressor_filters: np.ndarray


class MassEstimator:
    """Mass estimate with projection (220) from surge and yaw measurements.

    Parameters
    ----------
    model:
        Table 4.3 coefficients and the mass bounds.
    params:
        Filter and adaptation tuning.
    mass0_kg:
        Initial estimate (the nominal mass).
    """

    def __init__(self, model: LpvUsvParams, params: MassEstimatorParams | None = None,
                 mass0_kg: float | None = None) -> None:
        self.model = model
        self.params = params or MassEstimatorParams()
        self.mass0_kg = model.mass_min_kg if mass0_kg is None else float(mass0_kg)
        if not model.mass_min_kg <= self.mass0_kg <= model.mass_max_kg:
            raise ValueError("mass0_kg must lie within the model's mass bounds")
        self.reset()

    def reset(self) -> None:
        self.mass_kg = self.mass0_kg
        self._P = self.params.covariance0
        self._xi: np.ndarray | None = None  # [xi_u, xi_r] for the derivative filters
        self._h = np.zeros(4)  # H[u], H[r], H[tau], H[l_r theta]
        self._w = np.zeros(2)

    def state(self) -> MassEstimatorState:
        """The state carried to the next step (copies)."""
        return MassEstimatorState(mass_kg=self.mass_kg, covariance=self._P,
                                  derivative_filters=None if self._xi is None else self._xi.copy(),
                                  regressor_filters=self._h.copy())

    def restore(self, state: MassEstimatorState) -> None:
        """Carry on from ``state`` (a compiled twin's, or one :meth:`state` returned), copied."""
        xi = state.derivative_filters
        self.mass_kg = float(state.mass_kg)
        self._P = float(state.covariance)
        self._xi = None if xi is None else np.array(xi, dtype=float)
        self._h = np.array(state.regressor_filters, dtype=float)

    def step(self, dt_s: float, x: ArrayLike, u_applied: ArrayLike, rudder_effectiveness: float = 1.0
             ) -> tuple[float, dict[str, Any]]:
        """Advance by ``dt_s`` with measured ``x = [u_u, psi, r]`` and the applied ``[tau, theta]``.

        Returns the mass estimate (kg) and diagnostics (``residual``, ``covariance``,
        ``regressor``, ``fallback``). A NaN input leaves the estimate unchanged and
        sets ``fallback``.
        """
        x = np.asarray(x, dtype=float).reshape(3)
        u = np.asarray(u_applied, dtype=float).reshape(2)
        if not (np.isfinite(x).all() and np.isfinite(u).all() and math.isfinite(rudder_effectiveness)
                and math.isfinite(dt_s) and dt_s > 0):
            return self.mass_kg, {"residual": np.full(2, np.nan), "covariance": self._P,
                                  "regressor": np.full(2, np.nan), "fallback": True}
        p, lam = self.model, self.params.filter_rate_per_s
        sig = np.array([x[0], x[2]])
        if self._xi is None:
            self._xi = sig / lam
        # regression at the start of the step, from the filter states
        w = sig - lam * self._xi
        z = np.array([self._h[2] - p.d11 * self._h[0] - p.m11_offset_kg * w[0],
                      p.rudder_moment_per_rad_nm * self._h[3] - p.d33_0 * self._h[1] - p.m33_kg * w[1]])
        phi = np.array([w[0], p.d33_per_kg * self._h[1]])
        eps = z - self.mass_kg * phi
        n2 = 1.0 + float(phi @ phi)
        dm = self._P * float(phi @ eps) / n2
        # (220): no motion outward across a bound
        if (self.mass_kg <= p.mass_min_kg and dm < 0) or (self.mass_kg >= p.mass_max_kg and dm > 0):
            dm = 0.0
        self.mass_kg = float(np.clip(self.mass_kg + dt_s * dm, p.mass_min_kg, p.mass_max_kg))
        dP = self.params.forgetting_per_s * self._P - self._P ** 2 * float(phi @ phi) / n2
        self._P = float(np.clip(self._P + dt_s * dP, 1e-9, self.params.covariance_max))
        # exact zero-order-hold update of the first-order filters 1/(s + lambda)
        a, b = first_order_zoh(lam, dt_s)
        self._xi = a * self._xi + b * sig
        self._h = a * self._h + b * np.array([x[0], x[2], u[0], rudder_effectiveness * u[1]])
        return self.mass_kg, {"residual": eps, "covariance": self._P, "regressor": phi, "fallback": False}
