"""Collision avoidance by mechanical impedance (242)-(245) (thesis 5.2.1.2, after its [193]).

Every obstacle closer than ``d_max`` (other vehicles of the formation included) pushes
with the fictitious force (242)

    F = c (d_max - d_o)^alpha  for d_o < d_max,  0 otherwise,   c = F_max / (d_max - d_min)^alpha  (243)

where d_o is the distance to the obstacle's edge (centre distance less its radius, never
below 0). Only the closest obstacle on each side counts: F_L on the left, F_R on the right.
The forces pass through the mechanical impedance Phi = K_I s^2 + K_D s + K_E, i.e. through the
filter 1/Phi, to give the regulation angles (244) and the corrections (245)

    psi_cL = Phi^-1 F_L,  psi_cR = Phi^-1 F_R,
    v_v = Phi^-1 (F_L sin psi_cL + F_R sin psi_cR),   w_v = Phi^-1 (F_L - F_R).

Units and signs (docs/thesis-deviations.md, "Formation"): F is dimensionless; the
thesis's Table 5.1 gives headings in degrees and turn rates in deg/s, so psi_c is read in
degrees and w_v in deg/s (F_max = 2.5 then turns at most 2.5 deg/s), v_v in m/s. The
thesis writes w_v = Phi^-1(F_R - F_L) in a frame where a positive turn is to the left;
in NED a positive turn is to the right, so an obstacle on the right (F_R) must give a
negative w_v: w_v = Phi^-1(F_L - F_R), the same physical turn away.

1/Phi is sampled exactly (zero-order hold, :func:`uvpilot.models.discretisation.zoh`);
K_I = 0 makes it first order, K_I = K_D = 0 a static gain. K_E must be > 0 (a pure
integrator would turn for ever after a constant force has gone).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.formation.leader_frame import UnicycleState
from uvpilot.models.discretisation import zoh

__all__ = ["ImpedanceParams", "Obstacle", "repulsive_force", "ImpedanceFilter", "CollisionAvoidance",
           "closest_by_side"]


@dataclass(frozen=True)
class ImpedanceParams:
    """(242)-(245); defaults are the thesis's Table 5.2."""

    alpha: float = 2.0
    d_max_m: float = 100.0
    d_min_m: float = 50.0
    f_max: float = 2.5
    k_i: float = 0.1
    k_d: float = 0.2
    k_e: float = 1.0

    def __post_init__(self) -> None:
        for name in ("alpha", "d_max_m", "d_min_m", "f_max", "k_e"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("k_i", "k_d"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if self.d_min_m >= self.d_max_m:
            raise ValueError(f"d_min_m ({self.d_min_m}) must be below d_max_m ({self.d_max_m})")
        if self.k_i > 0 and self.k_d == 0:
            raise ValueError("k_i > 0 with k_d = 0 makes 1/Phi an undamped oscillator; give k_d > 0")

    @property
    def c(self) -> float:
        """(243): the calibration constant, F_max / (d_max - d_min)^alpha."""
        return self.f_max / (self.d_max_m - self.d_min_m) ** self.alpha


@dataclass(frozen=True)
class Obstacle:
    """A disc to keep clear of at one instant: NED centre and radius (0 for another vehicle's centre)."""

    north_m: float
    east_m: float
    radius_m: float = 0.0


def repulsive_force(distance_m: float, params: ImpedanceParams) -> float:
    """(242): the fictitious force of an obstacle ``distance_m`` from the vehicle (to its edge)."""
    if distance_m >= params.d_max_m:
        return 0.0
    return params.c * (params.d_max_m - max(distance_m, 0.0)) ** params.alpha


def closest_by_side(own: UnicycleState, obstacles: Sequence[Obstacle]) -> tuple[float, float]:
    """Distances (m, to the edge) of the closest obstacle on the left and on the right; inf if none.

    The side is the sign of the obstacle's bearing relative to the heading (NED: positive is
    to the right); one dead ahead counts as on the right, so the vehicle turns left of it.
    """
    left = right = math.inf
    for ob in obstacles:
        dn, de = ob.north_m - own.north_m, ob.east_m - own.east_m
        d = max(math.hypot(dn, de) - ob.radius_m, 0.0)
        bearing = wrap_pi(math.atan2(de, dn) - own.heading_rad)
        if bearing >= 0.0 or bearing == -math.pi:
            right = min(right, d)
        else:
            left = min(left, d)
    return left, right


class ImpedanceFilter:
    """``1 / (K_I s^2 + K_D s + K_E)`` sampled exactly, input held over each step."""

    def __init__(self, params: ImpedanceParams) -> None:
        self.params = params
        p = params
        if p.k_i > 0:
            self._A = np.array([[0.0, 1.0], [-p.k_e / p.k_i, -p.k_d / p.k_i]])
            self._B = np.array([[0.0], [1.0 / p.k_i]])
        elif p.k_d > 0:
            self._A = np.array([[-p.k_e / p.k_d]])
            self._B = np.array([[1.0 / p.k_d]])
        else:
            self._A = np.zeros((0, 0))
            self._B = np.zeros((0, 1))
        self._dt_s = -1.0
        self._Ad = self._Bd = self._A
        self.reset()

    def reset(self) -> None:
        """Output and its rate to zero."""
        self._x = np.zeros(self._A.shape[0])
        self._static = 0.0

    @property
    def output(self) -> float:
        """The present output (the static gain's is that of the last input)."""
        return float(self._x[0]) if self._x.size else self._static

    def prepare(self, dt_s: float) -> None:
        """Sample the filter for steps of ``dt_s`` now (a loop calls this before its first step, which then
        neither imports scipy nor computes a matrix exponential)."""
        if self._x.size and dt_s != self._dt_s:
            self._Ad, self._Bd = zoh(self._A, self._B, dt_s)
            self._dt_s = dt_s

    def step(self, dt_s: float, u: float) -> float:
        """Hold ``u`` over ``dt_s``; return the output at the end of the step."""
        if not self._x.size:
            self._static = u / self.params.k_e
            return self._static
        self.prepare(dt_s)
        self._x = self._Ad @ self._x + self._Bd[:, 0] * u
        return float(self._x[0])


class CollisionAvoidance:
    """(242)-(245): obstacles around the vehicle -> speed and turn-rate corrections ``(v_v, w_v)``."""

    def __init__(self, params: ImpedanceParams | None = None) -> None:
        self.params = params or ImpedanceParams()
        self._psi_l = ImpedanceFilter(self.params)
        self._psi_r = ImpedanceFilter(self.params)
        self._speed = ImpedanceFilter(self.params)
        self._turn = ImpedanceFilter(self.params)
        self.reset()

    def reset(self) -> None:
        """Every filter to rest."""
        for f in (self._psi_l, self._psi_r, self._speed, self._turn):
            f.reset()

    def prepare(self, dt_s: float) -> None:
        """Every filter sampled for steps of ``dt_s`` (:meth:`ImpedanceFilter.prepare`)."""
        for f in (self._psi_l, self._psi_r, self._speed, self._turn):
            f.prepare(dt_s)

    def step(self, dt_s: float, own: UnicycleState, obstacles: Sequence[Obstacle]
             ) -> tuple[float, float, dict[str, float]]:
        """``(v_v_mps, w_v_rad_s, diag)`` over ``dt_s``; the regulation angles use the forces of this step."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        d_left, d_right = closest_by_side(own, obstacles)
        f_left = repulsive_force(d_left, self.params)
        f_right = repulsive_force(d_right, self.params)
        psi_cl_rad = math.radians(self._psi_l.step(dt_s, f_left))     # (244), degrees
        psi_cr_rad = math.radians(self._psi_r.step(dt_s, f_right))
        v_v = self._speed.step(dt_s, f_left * math.sin(psi_cl_rad) + f_right * math.sin(psi_cr_rad))  # (245)
        w_v = math.radians(self._turn.step(dt_s, f_left - f_right))   # deg/s -> rad/s; NED sign
        diag = {"d_left_m": d_left, "d_right_m": d_right, "f_left": f_left, "f_right": f_right,
                "psi_cl_rad": psi_cl_rad, "psi_cr_rad": psi_cr_rad, "v_v_mps": v_v, "w_v_rad_s": w_v}
        return v_v, w_v, diag
