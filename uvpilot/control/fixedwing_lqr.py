"""Inner loops of the fixed-wing UAV: laws that make y = [v, chi] of (232) follow [v_d, chi_d], by name.

``fw-lqr`` is the integral-augmented LQR servo of (233): the state is augmented with the
integral of the tracking error eps = r - y and the fixed gain K_s (Remark 15) comes from
the discrete LQR of the sampled augmented model; the same gain is the baseline of the
adaptive law of section 5.2.2. Laws are made by name through :func:`make_fixedwing_law`
(the registry :data:`FIXEDWING_LAWS`).

Weights (Bryson's rule, written down before the result was looked at): each state, integral
and input gets the weight 1 / (allowed excursion)^2, the excursions being those of
:class:`FwLqrParams`; the inputs' allowed excursion is their +-25 deg limit (238).

Two practical details the thesis's linear design leaves out: the course error fed to the
law is clipped to ``course_error_limit_rad`` (a large turn is flown at the bank the clipped
error asks for, not at one the linear model would allow but no aircraft flies), and the
integrator stops while the error is clipped or an input is at its limit (conditional
integration, so a long turn or a saturated surface does not wind it up).

References
----------
Thesis section 5.1.2, (232)-(233), Remark 15. A. E. Bryson, Y.-C. Ho, *Applied Optimal Control*
(1975), section 5.4 (the weighting rule). K. J. Astrom, B. Wittenmark, *Computer-Controlled
Systems*, 3rd ed., section 11.4 (discrete LQ) and 8.5 (integrator windup).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Protocol

import numpy as np
import scipy.linalg

from uvpilot.control.angles import wrap_pi
from uvpilot.control.fixedwing_mrac import FwMracServo
from uvpilot.models.discretisation import zoh
from uvpilot.models.fixedwing import N_INPUTS, N_STATES, FixedWingParams

__all__ = ["FwLqrParams", "FwLqrServo", "FixedWingLaw", "FIXEDWING_LAWS", "DEFAULT_FIXEDWING_LAW",
           "make_fixedwing_law", "augmented_model"]

_I_BETA, _I_PSI = 4, 8


@dataclass(frozen=True)
class FwLqrParams:
    """Allowed excursions for Bryson's rule and the course-error clip.

    ``state_max`` is per state [v m/s, alpha, q, theta, beta, p, r, phi, psi - chi_d] (rad, rad/s),
    ``integral_max`` per output integral [m, rad s]; the inputs' is the airframe's limit.
    """

    state_max: tuple[float, ...] = (2.0, math.radians(3.0), math.radians(10.0), math.radians(5.0),
                                    math.radians(2.0), math.radians(30.0), math.radians(10.0),
                                    math.radians(30.0), math.radians(10.0))
    integral_max: tuple[float, float] = (10.0, 0.2)
    course_error_limit_rad: float = math.radians(10.0)

    def __post_init__(self) -> None:
        if len(self.state_max) != N_STATES or len(self.integral_max) != 2:
            raise ValueError(f"state_max needs {N_STATES} and integral_max 2 excursions")
        if not all(math.isfinite(m) and m > 0 for m in (*self.state_max, *self.integral_max)):
            raise ValueError("every allowed excursion must be a finite number > 0")
        if not (0 < self.course_error_limit_rad <= math.pi):
            raise ValueError("course_error_limit_rad must be in (0, pi]")


def augmented_model(airframe: FixedWingParams, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(233) sampled as the law runs it: the plant by zero-order hold, the integral by z+ = z + dt (r - C x).

    State [z_v, z_chi, x]; returns (Phi, Gamma) of x_a+ = Phi x_a + Gamma u (r = 0).
    """
    A, B = airframe.state_matrices()
    Ad, Bd = zoh(A, B, dt_s)
    C = airframe.output_matrix()
    n = N_STATES + 2
    Phi = np.zeros((n, n))
    Phi[:2, :2] = np.eye(2)
    Phi[:2, 2:] = -dt_s * C
    Phi[2:, 2:] = Ad
    Gamma = np.zeros((n, N_INPUTS))
    Gamma[2:, :] = Bd
    return Phi, Gamma


class FixedWingLaw(Protocol):
    """An inner loop: ``step(dt_s, x, reference)`` with the nine states of (232) and [dv_d, chi_d]."""

    def reset(self) -> None: ...

    def step(self, dt_s: float, x: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, dict[str, float]]: ...


class FwLqrServo:
    """u = -K_s [z; x~] with z the integral of [v_d - v, chi_d - chi] and x~ the state with psi - chi_d.

    The model is the same at every heading, so the heading enters as psi - chi_d (the course
    error, clipped) and any course is flown with one gain. ``step`` returns the input demand
    (rad, clipped to the limit) and diagnostics: the integrals, the course error and whether
    an input is saturated.
    """

    def __init__(self, airframe: FixedWingParams, dt_s: float, params: FwLqrParams | None = None) -> None:
        self.airframe = airframe
        self.params = params if params is not None else FwLqrParams()
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        self.dt_s = float(dt_s)
        self.Phi, self.Gamma = augmented_model(airframe, self.dt_s)
        p = self.params
        self.Q = np.diag(1.0 / np.square(np.array((*p.integral_max, *p.state_max))))
        self.R = np.eye(N_INPUTS) / airframe.limit_rad ** 2
        P = scipy.linalg.solve_discrete_are(self.Phi, self.Gamma, self.Q, self.R)
        self.K = np.linalg.solve(self.R + self.Gamma.T @ P @ self.Gamma, self.Gamma.T @ P @ self.Phi)
        self.reset()

    def closed_loop_eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.Phi - self.Gamma @ self.K)

    def reset(self) -> None:
        self.z = np.zeros(2)

    def step(self, dt_s: float, x: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """One period: ``x`` the nine states (v as V - V_trim, psi absolute), ``reference`` [v_d - V_trim, chi_d]."""
        if abs(dt_s - self.dt_s) > 1e-9:
            raise ValueError(f"this law was designed for dt_s = {self.dt_s:g}, got {dt_s!r}")
        lim = self.params.course_error_limit_rad
        e_chi_raw = wrap_pi(float(reference[1]) - float(x[_I_PSI] + x[_I_BETA]))
        e_chi = min(max(e_chi_raw, -lim), lim)
        xt = np.asarray(x, dtype=float).copy()
        xt[_I_PSI] = -e_chi - xt[_I_BETA]  # psi - chi_d with the clipped error
        e = np.array([float(reference[0]) - float(xt[0]), e_chi])
        u = -self.K @ np.concatenate((self.z, xt))
        u_max = self.airframe.limit_rad
        saturated = bool(np.any(np.abs(u) > u_max))
        clipped = abs(e_chi_raw) > lim
        if not (saturated or clipped):
            self.z = self.z + dt_s * e
        diag = {"z_v_m": float(self.z[0]), "z_chi_rad_s": float(self.z[1]), "course_error_rad": e_chi_raw,
                "saturated": float(saturated), "course_clipped": float(clipped)}
        return np.clip(u, -u_max, u_max), diag


def _adaptive(airframe: FixedWingParams, dt_s: float, mu_modification: bool) -> FwMracServo:
    """The direct adaptive FTC of 5.2.2 about fw-lqr's gain (Remark 15)."""
    lqr = FwLqrServo(airframe, dt_s)
    p = lqr.params
    return FwMracServo(airframe, dt_s, lqr.K, lqr.Q, np.array((*p.integral_max, *p.state_max)),
                       p.course_error_limit_rad, mu_modification)


#: the inner laws by name: the fixed LQR servo and the direct adaptive FTC with and without mu-modification
FIXEDWING_LAWS: Mapping[str, Callable[[FixedWingParams, float], FixedWingLaw]] = MappingProxyType({
    "fw-lqr": lambda airframe, dt_s: FwLqrServo(airframe, dt_s),
    "fw-mrac": lambda airframe, dt_s: _adaptive(airframe, dt_s, True),
    "fw-mrac-classic": lambda airframe, dt_s: _adaptive(airframe, dt_s, False),
})
DEFAULT_FIXEDWING_LAW = "fw-lqr"


def make_fixedwing_law(name: str, airframe: FixedWingParams, dt_s: float) -> FixedWingLaw:
    """The law called ``name`` for ``airframe`` at the period ``dt_s``.

    Raises
    ------
    ValueError
        For a name not in :data:`FIXEDWING_LAWS`, listing the names there are.
    """
    try:
        make = FIXEDWING_LAWS[name]
    except KeyError:
        raise ValueError(f"unknown fixed-wing law {name!r}; expected one of {', '.join(FIXEDWING_LAWS)}") from None
    return make(airframe, dt_s)
