"""Line-of-sight guidance laws: proportional LOS, integral LOS and adaptive-observer LOS.

Each law turns the cross-track error eps (15), the path angle gamma (14), the
speed U and the lookahead Delta into a desired heading psi_d. The laws share one
protocol and are chosen by name through ``make_law``.

References
----------
Thesis section 3.1.1, equations (25)-(34). Borhaug, Pavlov and Pettersen (2008),
"Integral LOS control for path following of underactuated marine surface vessels
in the presence of constant ocean currents", IEEE CDC. Ioannou and Sun, *Robust
Adaptive Control* (1996), section 4.11.3, for the projection operator.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Protocol, runtime_checkable

from uvpilot.control.angles import wrap_pi
from uvpilot.guidance.params import AlosParams, GuidanceParams, IlosParams, LosParams

__all__ = ["GuidanceLaw", "Los", "Ilos", "Alos", "make_law", "LAWS"]


@runtime_checkable
class GuidanceLaw(Protocol):
    """A LOS law: (eps, U, Delta, gamma) -> desired heading psi_d."""

    def reset(self) -> None:
        """Forget every internal state (integrators, estimates)."""
        ...

    def step(
        self, t_s: float, dt_s: float, eps_m: float, speed_mps: float, delta_m: float, gamma_rad: float
    ) -> tuple[float, dict[str, float]]:
        """Advance internal states over ``dt_s`` with the newest sample; return (psi_d_rad, diag)."""
        ...

    def shift_path(self, d_eps_m: float) -> None:
        """The path under the vehicle changed (a waypoint switch): eps jumped by ``d_eps_m``.

        Estimates of eps are moved by the same amount so the jump is not read
        as an estimation error; disturbance estimates are kept.
        """
        ...


def _check_inputs(dt_s: float, eps_m: float, speed_mps: float, delta_m: float, gamma_rad: float) -> None:
    if not (math.isfinite(dt_s) and dt_s >= 0.0):
        raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
    if not (math.isfinite(speed_mps) and speed_mps >= 0.0):
        raise ValueError(f"speed_mps must be finite and >= 0, got {speed_mps!r}")
    if not (math.isfinite(delta_m) and delta_m > 0.0):
        raise ValueError(f"delta_m must be finite and > 0, got {delta_m!r}")
    if not (math.isfinite(eps_m) and math.isfinite(gamma_rad)):
        raise ValueError(f"eps_m and gamma_rad must be finite, got {eps_m!r}, {gamma_rad!r}")


class Los:
    """Proportional LOS (25) with alpha = 0: psi_d = gamma + atan(-eps / Delta).

    Memoryless. Under a constant sideslip beta it settles off the path: on the
    error model (27) at eps_ss = Delta beta, on the exact kinematics (21) at
    eps_ss = Delta tan(beta).
    """

    def __init__(self, params: LosParams | None = None) -> None:
        self.params = params if params is not None else LosParams()

    def reset(self) -> None:
        """Memoryless: nothing to forget."""

    def shift_path(self, d_eps_m: float) -> None:
        """Memoryless: nothing to shift."""

    def step(
        self, t_s: float, dt_s: float, eps_m: float, speed_mps: float, delta_m: float, gamma_rad: float
    ) -> tuple[float, dict[str, float]]:
        _check_inputs(dt_s, eps_m, speed_mps, delta_m, gamma_rad)
        psi_rel = math.atan(-eps_m / delta_m)  # (25), alpha = 0
        return wrap_pi(gamma_rad + psi_rel), {"psi_rel_rad": psi_rel}


class Ilos:
    """Integral LOS (Borhaug et al. 2008), see ``IlosParams``.

        psi_d = gamma + atan(-(eps + sigma y_int) / Delta),
        y_int' = Delta eps / (Delta^2 + (eps + sigma y_int)^2).

    y_int is in seconds (its rate is dimensionless) and ``sigma`` in m/s, so
    sigma y_int is the cross-track offset, in m, the integral adds. The rate is
    at most 1/2 in magnitude and shrinks as 1/|eps| far from the path, which is
    the law's own anti-windup; explicit Euler is stable for any sensible step
    because the rate's sensitivity to y_int is below sigma / Delta.
    """

    def __init__(self, params: IlosParams | None = None) -> None:
        self.params = params if params is not None else IlosParams()
        self._y_int_s = 0.0

    @property
    def y_int_s(self) -> float:
        """The integral state, s."""
        return self._y_int_s

    def reset(self) -> None:
        self._y_int_s = 0.0

    def shift_path(self, d_eps_m: float) -> None:
        """The integral holds a disturbance, not an estimate of eps: it is kept."""

    def step(
        self, t_s: float, dt_s: float, eps_m: float, speed_mps: float, delta_m: float, gamma_rad: float
    ) -> tuple[float, dict[str, float]]:
        _check_inputs(dt_s, eps_m, speed_mps, delta_m, gamma_rad)
        sigma = self.params.sigma
        offset = eps_m + sigma * self._y_int_s
        self._y_int_s += dt_s * delta_m * eps_m / (delta_m * delta_m + offset * offset)
        offset = eps_m + sigma * self._y_int_s
        psi_rel = math.atan(-offset / delta_m)
        diag = {
            "psi_rel_rad": psi_rel,
            "y_int_s": self._y_int_s,
            "integral_offset_m": sigma * self._y_int_s,
        }
        return wrap_pi(gamma_rad + psi_rel), diag


class Alos:
    """Adaptive-observer LOS: observer (28), adaptation (30) with projection, command (34).

    Observer (28), with Omega = sqrt(Delta^2 + (eps + alpha)^2) built from the
    measured eps::

        eps_hat' = -U (eps_hat + alpha) / Omega + U Delta beta_hat / Omega + K_o (eps - eps_hat)

    adaptation (30)::

        beta_hat' = Proj_[beta_min, beta_max]{ kappa U Delta (eps - eps_hat) / Omega }

    and, with alpha = Delta beta_hat (Corollary 1), the command (34)
    psi_d = gamma + atan(-eps / Delta - beta_hat).

    Discretisation: over one step eps, U, Delta and beta_hat (hence alpha and
    Omega) are held at their values for the step (zero-order hold). (28) is then
    linear in eps_hat with constant coefficients, eps_hat' = -lam eps_hat + c,
    lam = U / Omega + K_o, and is integrated exactly; the integral of
    eps - eps_hat over the step, also exact, gives the increment of beta_hat,
    which is then projected onto [beta_min, beta_max]. Explicit Euler would
    need lam dt < 2; the thesis's K_o = 100 at 50 Hz gives lam dt > 2.

    The first step after ``reset`` starts the observer on the measurement
    (eps_hat = eps) so a vehicle that starts off the path does not kick
    beta_hat with a spurious estimation error.
    """

    def __init__(self, params: AlosParams | None = None) -> None:
        self.params = params if params is not None else AlosParams()
        self._eps_hat_m: float | None = None
        self._beta_hat_rad = self._initial_beta()

    def _initial_beta(self) -> float:
        p = self.params
        return min(p.beta_max_rad, max(p.beta_min_rad, 0.0))

    @property
    def beta_hat_rad(self) -> float:
        """Sideslip estimate, rad."""
        return self._beta_hat_rad

    @property
    def eps_hat_m(self) -> float | None:
        """Observer's cross-track estimate, m (None before the first step)."""
        return self._eps_hat_m

    def reset(self) -> None:
        self._eps_hat_m = None
        self._beta_hat_rad = self._initial_beta()

    def shift_path(self, d_eps_m: float) -> None:
        if self._eps_hat_m is not None:
            self._eps_hat_m += d_eps_m

    def step(
        self, t_s: float, dt_s: float, eps_m: float, speed_mps: float, delta_m: float, gamma_rad: float
    ) -> tuple[float, dict[str, float]]:
        _check_inputs(dt_s, eps_m, speed_mps, delta_m, gamma_rad)
        p = self.params
        projected = 0.0
        if self._eps_hat_m is None:
            self._eps_hat_m = eps_m
        else:
            beta = self._beta_hat_rad
            alpha = delta_m * beta
            omega = math.hypot(delta_m, eps_m + alpha)
            u_over_omega = speed_mps / omega
            lam = u_over_omega + p.k_o
            # (28) as eps_hat' = -lam eps_hat + c
            forcing = u_over_omega * (delta_m * beta - alpha) + p.k_o * eps_m
            eps_inf = forcing / lam
            e0 = self._eps_hat_m - eps_inf
            decay = math.exp(-lam * dt_s)
            one_minus_decay = -math.expm1(-lam * dt_s)
            self._eps_hat_m = eps_inf + e0 * decay
            # exact integral of eps - eps_hat over the step
            tilde_integral = (eps_m - eps_inf) * dt_s - e0 * one_minus_decay / lam
            # (30), then the projection onto [beta_min, beta_max]
            unprojected = beta + p.kappa * u_over_omega * delta_m * tilde_integral
            self._beta_hat_rad = min(p.beta_max_rad, max(p.beta_min_rad, unprojected))
            projected = float(self._beta_hat_rad != unprojected)
        alpha = delta_m * self._beta_hat_rad
        psi_rel = math.atan(-eps_m / delta_m - self._beta_hat_rad)  # (34)
        diag = {
            "psi_rel_rad": psi_rel,
            "beta_hat_rad": self._beta_hat_rad,
            "eps_hat_m": self._eps_hat_m,
            "eps_tilde_m": eps_m - self._eps_hat_m,
            "alpha_m": alpha,
            "omega_m": math.hypot(delta_m, eps_m + alpha),
            "projection_active": projected,
        }
        return wrap_pi(gamma_rad + psi_rel), diag


#: the guidance laws by the name YAML uses (``guidance.law``)
LAWS: Mapping[str, Callable[[GuidanceParams], GuidanceLaw]] = MappingProxyType({
    "los": lambda params: Los(params.los),
    "ilos": lambda params: Ilos(params.ilos),
    "alos": lambda params: Alos(params.alos),
})


def make_law(params: GuidanceParams) -> GuidanceLaw:
    """The law named by ``params.law``, built from its own parameter block."""
    try:
        factory = LAWS[params.law]
    except KeyError:
        raise ValueError(f"guidance law must be one of {tuple(LAWS)}, got {params.law!r}") from None
    return factory(params)
