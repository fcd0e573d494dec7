"""Inner loops of the fixed-wing UAV: laws that make y = [v, chi, h] follow [v_d, chi_d, h_d], by name.

The thesis's output (232) is y = [v, chi] and section 5.1.1 assumes the altitude constant;
nothing holds it there unless a loop does (with y = [v, chi] only, a follower asked for 11 m/s
over trim flew it as a dive and sank 300 m in 32 s). So the laws track the altitude too, on
the model of :meth:`uvpilot.models.fixedwing.FixedWingParams.tracking_matrices` (the ten
states of (232) and h, h' = V_trim (theta - alpha)); see docs/thesis-deviations.md,
"Fixed-wing altitude loop".

``fw-lqr`` is the integral-augmented LQR servo of (233): the state is augmented with the
integral of the tracking error eps = r - y and the fixed gain K_s (Remark 15) comes from
the discrete LQR of the sampled augmented model; the same gain is the baseline of the
adaptive law of section 5.2.2. Laws are made by name through :func:`make_fixedwing_law`
(the registry :data:`FIXEDWING_LAWS`).

Weights (Bryson's rule, written down before the result was looked at): each state, integral
and input gets the weight 1 / (allowed excursion)^2, the excursions being those of
:class:`FwLqrParams`; the inputs' allowed excursion is their limit (238) (``input_limits``). The
altitude's were added by the same rule before the altitude loop was first flown: 10 m of
altitude error (what a cruising autopilot holds in manoeuvres) and 50 m s of its integral (the
speed's ratio of integral to state excursion, 10 m / 2 m/s = 5 s).

Two practical details the thesis's linear design leaves out: the errors fed to the law are
clipped (:mod:`uvpilot.control.fixedwing_tracking`: the course to ``course_error_limit_rad``,
the altitude to ``altitude_error_limit_m``, the speed to its allowed excursion; a large turn,
climb or speed change is flown at the rate the clipped error asks for, not at one the linear
model would allow but no aircraft flies), and the integrators stop while the course or
altitude error is clipped or an input is at its limit (conditional integration, so a long
turn, a long climb or a saturated surface does not wind them up).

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

from uvpilot.control.fixedwing_mrac import FwMracServo
from uvpilot.control.fixedwing_tracking import TrackingClip
from uvpilot.models.discretisation import zoh
from uvpilot.models.fixedwing import N_INPUTS, N_OUTPUTS, N_TRACKED_STATES, FixedWingParams

__all__ = ["FwLqrParams", "FwLqrServo", "FixedWingLaw", "FIXEDWING_LAWS", "DEFAULT_FIXEDWING_LAW",
           "make_fixedwing_law", "augmented_model"]



@dataclass(frozen=True)
class FwLqrParams:
    """Allowed excursions for Bryson's rule and the course- and altitude-error clips.

    ``state_max`` is per state [v m/s, alpha, q, theta, beta, p, r, phi, psi - chi_d, h - h_d m]
    (rad, rad/s), ``integral_max`` per output integral [m, rad s, m s]; the inputs' is the
    airframe's limit.
    """

    state_max: tuple[float, ...] = (2.0, math.radians(3.0), math.radians(10.0), math.radians(5.0),
                                    math.radians(2.0), math.radians(30.0), math.radians(10.0),
                                    math.radians(30.0), math.radians(10.0), 10.0)
    integral_max: tuple[float, ...] = (10.0, 0.2, 50.0)
    course_error_limit_rad: float = math.radians(10.0)
    altitude_error_limit_m: float = 10.0

    def __post_init__(self) -> None:
        if len(self.state_max) != N_TRACKED_STATES or len(self.integral_max) != N_OUTPUTS:
            raise ValueError(f"state_max needs {N_TRACKED_STATES} and integral_max {N_OUTPUTS} excursions")
        if not all(math.isfinite(m) and m > 0 for m in (*self.state_max, *self.integral_max)):
            raise ValueError("every allowed excursion must be a finite number > 0")
        TrackingClip(self.course_error_limit_rad, self.altitude_error_limit_m)  # raises for a bad limit

    @property
    def clip(self) -> TrackingClip:
        return TrackingClip(self.course_error_limit_rad, self.altitude_error_limit_m, self.state_max[0])


def augmented_model(airframe: FixedWingParams, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(233) sampled as the law runs it: the plant by zero-order hold, the integral by z+ = z + dt (r - C x).

    State [z_v, z_chi, z_h, x, h] on the tracking model (module docstring); returns (Phi, Gamma)
    of x_a+ = Phi x_a + Gamma u (r = 0).
    """
    A, B, C = airframe.tracking_matrices()
    Ad, Bd = zoh(A, B, dt_s)
    m = N_OUTPUTS
    n = N_TRACKED_STATES + m
    Phi = np.zeros((n, n))
    Phi[:m, :m] = np.eye(m)
    Phi[:m, m:] = -dt_s * C
    Phi[m:, m:] = Ad
    Gamma = np.zeros((n, N_INPUTS))
    Gamma[m:, :] = Bd
    return Phi, Gamma


class FixedWingLaw(Protocol):
    """An inner loop: ``step(dt_s, x, reference)`` with the ten tracked states and [dv_d, chi_d, h_d]."""

    def reset(self) -> None: ...

    def step(self, dt_s: float, x: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, dict[str, float]]: ...


class FwLqrServo:
    """u = -K_s [z; x~] with z the integral of [v_d - v, chi_d - chi, h_d - h] and x~ the state with
    psi - chi_d and h - h_d.

    The model is the same at every heading and altitude, so they enter as psi - chi_d and
    h - h_d (the errors clipped) and any course and altitude are flown with one gain. ``step``
    returns the input demand (rad, clipped to the limit) and diagnostics: the integrals, the
    course and altitude errors and whether an input is saturated.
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
        self.R = np.diag(1.0 / np.square(airframe.input_limits))
        P = scipy.linalg.solve_discrete_are(self.Phi, self.Gamma, self.Q, self.R)
        self.K = np.linalg.solve(self.R + self.Gamma.T @ P @ self.Gamma, self.Gamma.T @ P @ self.Phi)
        self.reset()

    def closed_loop_eigenvalues(self) -> np.ndarray:
        return np.linalg.eigvals(self.Phi - self.Gamma @ self.K)

    def reset(self) -> None:
        self.z = np.zeros(N_OUTPUTS)

    def step(self, dt_s: float, x: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """One period: ``x`` the ten states (v as V - V_trim, psi absolute, h in m up), ``reference``
        [v_d - V_trim, chi_d, h_d]."""
        if abs(dt_s - self.dt_s) > 1e-9:
            raise ValueError(f"this law was designed for dt_s = {self.dt_s:g}, got {dt_s!r}")
        c = self.params.clip.apply(x, reference)
        u = -self.K @ np.concatenate((self.z, c.x))
        u_max = self.airframe.input_limits
        saturated = bool(np.any(np.abs(u) > u_max))
        if not (saturated or c.clipped):
            self.z = self.z + dt_s * c.error
        diag = {"z_v_m": float(self.z[0]), "z_chi_rad_s": float(self.z[1]), "z_h_m_s": float(self.z[2]),
                "course_error_rad": c.course_error_rad, "altitude_error_m": c.altitude_error_m,
                "saturated": float(saturated), "course_clipped": float(c.course_clipped),
                "altitude_clipped": float(c.altitude_clipped)}
        return np.clip(u, -u_max, u_max), diag


def _adaptive(airframe: FixedWingParams, dt_s: float, mu_modification: bool) -> FwMracServo:
    """The direct adaptive FTC of 5.2.2 about fw-lqr's gain (Remark 15)."""
    lqr = FwLqrServo(airframe, dt_s)
    p = lqr.params
    return FwMracServo(airframe, dt_s, lqr.K, lqr.Q, np.array((*p.integral_max, *p.state_max)), p.clip, mu_modification)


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
