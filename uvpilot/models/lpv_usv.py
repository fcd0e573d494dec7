"""Surge-steering LPV model of a USV, (178)-(184), with Table 4.3's mass-dependent parameters.

State ``x = [u_u, psi, r]`` (surge speed m/s, heading rad, yaw rate rad/s), input
``u = [tau_u, theta]`` (surge force N, rudder angle rad), output ``y = [u_u, psi]``.
Sway is neglected (Assumption 7), so

    u_u' = A_u u_u + B_u tau_u,  psi' = r,  r' = A_r r + B_r theta        (178)

with ``A_u = -d11/m11``, ``B_u = 1/m11``, ``A_r = -d33/m33``, ``B_r = N_theta/m33``,
``m11 = m + 2`` and ``d33 = 1.9 + 0.046 m`` (Table 4.3).

Scheduling. ``A_u`` and ``B_u`` are not affine in the mass m, so the scheduling
vector is ``delta = [1/m11, m, l_r]`` (``l_r`` the rudder effectiveness, 1 healthy):
every matrix entry is affine in one entry of ``delta``, hence the matrices are
multi-affine and the bounding box of ``delta`` (194), (226) holds them exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.integrators import rk4_step

__all__ = [
    "LpvUsvParams",
    "LpvUsvModel",
    "AugmentedSystem",
    "N_STATES",
    "N_INPUTS",
    "N_OUTPUTS",
]

N_STATES = 3
N_INPUTS = 2
N_OUTPUTS = 2


@dataclass(frozen=True)
class LpvUsvParams:
    """Table 4.3 coefficients and the limits of 4.4.4.

    Attributes
    ----------
    m11_offset_kg, m33_kg, d11, d33_0, d33_per_kg:
        ``m11 = m + m11_offset_kg``; ``m33``; ``d11``; ``d33 = d33_0 + d33_per_kg m``.
    rudder_moment_per_rad_nm:
        ``N_theta``, yaw moment per radian of rudder (N m/rad).
    mass_min_kg, mass_max_kg:
        Bounds of the mass (the vertices of the mass box).
    effectiveness_min:
        Lowest rudder effectiveness the controller is designed for (1 = healthy).
    thrust_limit_n, rudder_limit_rad:
        Symmetric actuator amplitude limits.
    """

    m11_offset_kg: float = 2.0
    m33_kg: float = 2.76
    d11: float = 0.7225
    d33_0: float = 1.9
    d33_per_kg: float = 0.046
    rudder_moment_per_rad_nm: float = 0.0284 * 180.0 / math.pi
    mass_min_kg: float = 23.8
    mass_max_kg: float = 80.0
    effectiveness_min: float = 0.5
    thrust_limit_n: float = 2.0
    rudder_limit_rad: float = math.radians(30.0)

    def __post_init__(self) -> None:
        for name in ("m33_kg", "d11", "rudder_moment_per_rad_nm", "mass_min_kg", "thrust_limit_n",
                     "rudder_limit_rad"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("m11_offset_kg", "d33_0", "d33_per_kg"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.mass_max_kg) and self.mass_max_kg > self.mass_min_kg):
            raise ValueError("mass_max_kg must be finite and > mass_min_kg")
        if not 0.0 < self.effectiveness_min < 1.0:
            raise ValueError(f"effectiveness_min must be in (0, 1), got {self.effectiveness_min!r}")

    @property
    def input_limits(self) -> np.ndarray:
        """``[thrust N, rudder rad]`` amplitude limits."""
        return np.array([self.thrust_limit_n, self.rudder_limit_rad])


@dataclass(frozen=True)
class AugmentedSystem:
    """The integral-augmented system (182)-(183): ``x_a = [int(y_r - y), x]``."""

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray


class LpvUsvModel:
    """The LPV model (178)-(184) of one vessel.

    Parameters
    ----------
    params:
        Table 4.3 coefficients and limits.
    """

    #: Output matrix C of (179): surge speed and heading are the tracked outputs.
    C = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])

    def __init__(self, params: LpvUsvParams | None = None) -> None:
        self.params = params or LpvUsvParams()

    # ---------------------------------------------------------------- scheduling
    def scheduling(self, mass_kg: float, rudder_effectiveness: float = 1.0) -> np.ndarray:
        """``delta = [1/m11, m, l_r]`` for a mass and a rudder effectiveness."""
        if not (math.isfinite(mass_kg) and mass_kg + self.params.m11_offset_kg > 0):
            raise ValueError(f"mass_kg must be finite with m11 > 0, got {mass_kg!r}")
        if not math.isfinite(rudder_effectiveness):
            raise ValueError(f"rudder_effectiveness must be finite, got {rudder_effectiveness!r}")
        return np.array([1.0 / (mass_kg + self.params.m11_offset_kg), mass_kg, rudder_effectiveness])

    def scheduling_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of the box holding ``delta`` over the design envelope."""
        p = self.params
        lo = self.scheduling(p.mass_max_kg, p.effectiveness_min)
        hi = self.scheduling(p.mass_min_kg, 1.0)
        return np.array([lo[0], p.mass_min_kg, lo[2]]), np.array([hi[0], p.mass_max_kg, hi[2]])

    # ---------------------------------------------------------------- matrices
    def matrices(self, delta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of (179) at a scheduling vector; multi-affine in ``delta``."""
        inv_m11, mass_kg, l_r = np.asarray(delta, dtype=float).reshape(3)
        p = self.params
        A = np.array([[-p.d11 * inv_m11, 0.0, 0.0],
                      [0.0, 0.0, 1.0],
                      [0.0, 0.0, -(p.d33_0 + p.d33_per_kg * mass_kg) / p.m33_kg]])
        B = np.array([[inv_m11, 0.0],
                      [0.0, 0.0],
                      [0.0, l_r * p.rudder_moment_per_rad_nm / p.m33_kg]])
        return A, B

    def matrices_at(self, mass_kg: float, rudder_effectiveness: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of (179) for a mass and rudder effectiveness."""
        return self.matrices(self.scheduling(mass_kg, rudder_effectiveness))

    @classmethod
    def augmented(cls, A: ArrayLike, B: ArrayLike) -> AugmentedSystem:
        """The integral-augmented matrices (183) with ``S = I``.

        ``x_a' = A_a x_a + B_a u + G_a y_r`` with ``x_a = [int(y_r - y), x]``.
        """
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        n, m = B.shape
        p = cls.C.shape[0]
        A_a = np.zeros((p + n, p + n))
        A_a[:p, p:] = -cls.C
        A_a[p:, p:] = A
        B_a = np.zeros((p + n, m))
        B_a[p:, :] = B
        G_a = np.zeros((p + n, p))
        G_a[:p, :] = np.eye(p)
        C_a = np.zeros((2 * p, p + n))
        C_a[:p, :p] = np.eye(p)
        C_a[p:, p:] = cls.C
        return AugmentedSystem(A_a, B_a, G_a, C_a)

    # ---------------------------------------------------------------- dynamics
    def derivative(self, x: ArrayLike, u: ArrayLike, mass_kg: float,
                   effectiveness: ArrayLike = (1.0, 1.0)) -> np.ndarray:
        """``x'`` of (178) with actuator effectiveness ``L_f = diag(effectiveness)`` (11)."""
        A, B = self.matrices_at(mass_kg, 1.0)
        x = np.asarray(x, dtype=float).reshape(N_STATES)
        u = np.asarray(u, dtype=float).reshape(N_INPUTS) * np.asarray(effectiveness, dtype=float).reshape(N_INPUTS)
        return A @ x + B @ u

    def step(self, x: ArrayLike, u: ArrayLike, dt_s: float, mass_kg: float,
             effectiveness: ArrayLike = (1.0, 1.0)) -> np.ndarray:
        """Advance (178) by ``dt_s`` with ``u``, the mass and effectiveness held (RK4)."""
        A, B = self.matrices_at(mass_kg, 1.0)
        bu = B @ (np.asarray(u, dtype=float).reshape(N_INPUTS) * np.asarray(effectiveness, dtype=float))
        return rk4_step(lambda s: A @ s + bu, np.asarray(x, dtype=float).reshape(N_STATES), dt_s)
