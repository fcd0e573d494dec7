"""The first-order Nomoto yaw model (154)-(155) and its integral-augmented form (156), (159).

(154) is the yaw row of (3) without the sway coupling:

    psi' = r,    m33 r' + d33 r = tau_r,

i.e. Nomoto's model T r' + r = K tau_r with K = 1/d33 (rad/s per N m) and
T = m33/d33 (s) (Fossen 2011, sec. 7.2). In state-space form (155), x = [psi, r],
u = tau_r:

    A = [[0, 1], [0, -d33/m33]],    B = [0, 1/m33]^T.

The tracking design of 4.3 augments x with the integral of the heading error
eps = psi_ref - S_x x, S_x = [1, 0] (156):

    x_a = [int eps, psi, r],   A_a = [[0, -S_x], [0, A]],   B_a = [0, B],   G_a = [1, 0, 0]^T,

and the fault enters as E f (159). A rudder fault that acts as an additive yaw moment
has E = B, so the augmented fault input is E_0 = [0, E] = B_a.

References
----------
Thesis section 4.3.1, equations (154)-(156), (159). T. I. Fossen, Handbook of Marine
Craft Hydrodynamics and Motion Control, Wiley 2011, sec. 7.2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.models.discretisation import zoh
from uvpilot.models.vessel import VesselParams

__all__ = ["NomotoModel", "AugmentedNomoto"]


@dataclass(frozen=True)
class AugmentedNomoto:
    """The matrices of (156) and (159): state [int eps (rad s), psi (rad), r (rad/s)]."""

    a: np.ndarray  # A_a, 3x3
    b: np.ndarray  # B_a, 3x1
    g: np.ndarray  # G_a, 3x1 (reference input)
    e0: np.ndarray  # E_0 = [0, E], 3x1 (fault input)


@dataclass(frozen=True)
class NomotoModel:
    """Nomoto model T r' + r = K tau_r, psi' = r (154).

    Parameters
    ----------
    gain_rad_s_per_nm:
        K = 1/d33, steady yaw rate per unit yaw moment, rad/s per N m.
    time_constant_s:
        T = m33/d33, s.
    """

    gain_rad_s_per_nm: float
    time_constant_s: float

    def __post_init__(self) -> None:
        for name in ("gain_rad_s_per_nm", "time_constant_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Nomoto {name} must be a finite number > 0, got {v!r}")

    @classmethod
    def from_vessel(cls, vessel: VesselParams) -> "NomotoModel":
        """K = 1/d33, T = m33/d33 from the yaw inertia and damping of (3)."""
        return cls.from_inertia_damping(vessel.m33, vessel.d33)

    @classmethod
    def from_inertia_damping(cls, m33: float, d33: float) -> "NomotoModel":
        """K = 1/d33, T = m33/d33; m33 in kg m^2, d33 in kg m^2/s, both > 0."""
        if not (math.isfinite(m33) and m33 > 0 and math.isfinite(d33) and d33 > 0):
            raise ValueError(f"m33 and d33 must be finite and > 0, got m33={m33!r}, d33={d33!r}")
        return cls(gain_rad_s_per_nm=1.0 / d33, time_constant_s=m33 / d33)

    @property
    def m33(self) -> float:
        """Yaw inertia T/K, kg m^2."""
        return self.time_constant_s / self.gain_rad_s_per_nm

    @property
    def d33(self) -> float:
        """Yaw damping 1/K, kg m^2/s."""
        return 1.0 / self.gain_rad_s_per_nm

    @property
    def a(self) -> np.ndarray:
        """A of (155)."""
        return np.array([[0.0, 1.0], [0.0, -1.0 / self.time_constant_s]])

    @property
    def b(self) -> np.ndarray:
        """B of (155), 2x1: 1/m33 = K/T in the r row."""
        return np.array([[0.0], [self.gain_rad_s_per_nm / self.time_constant_s]])

    def derivatives(self, x: np.ndarray, tau_r_nm: float) -> np.ndarray:
        """[psi', r'] of (154) at x = [psi, r] under yaw moment tau_r."""
        r = float(x[1])
        return np.array([r, (self.gain_rad_s_per_nm * tau_r_nm - r) / self.time_constant_s])

    def discretize(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Exact zero-order-hold (Phi, Gamma) of (155) over ``dt_s``: x+ = Phi x + Gamma tau_r."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        return zoh(self.a, self.b, dt_s)

    def augmented(self) -> AugmentedNomoto:
        """(156) with S_x = [1, 0], and E_0 = B_a for an additive yaw-moment fault (159)."""
        a_a = np.zeros((3, 3))
        a_a[0, 1] = -1.0  # -S_x
        a_a[1:, 1:] = self.a
        b_a = np.vstack([np.zeros((1, 1)), self.b])
        g_a = np.array([[1.0], [0.0], [0.0]])
        return AugmentedNomoto(a=a_a, b=b_a, g=g_a, e0=b_a.copy())
