"""3-DOF surface vessel: kinematics (1) and kinetics (3) in the velocity relative to the water.

State ``[north_m, east_m, psi_rad, u, v, r]``: position in local NED, heading from
north clockwise (not wrapped, so it stays continuous through full turns), and the
ground velocity ``nu = [u, v, r]`` in body axes (m/s, m/s, rad/s).

The water moves with an irrotational current ``v_c`` that is constant in NED. The
hydrodynamic forces depend on the relative velocity ``nu_r = nu - nu_c`` with
``nu_c = [R(psi)^T v_c, 0]``, so a current makes the vessel crab (Fossen 2011,
chs. 8 and 10): with rigid-body and added-mass Coriolis written in nu_r,

    m11 u_r' = m22 v_r r - d11 u_r + tau_u
    m22 v_r' = -m11 u_r r - d22 v_r + tau_v
    m33 r'   = (m11 - m22) u_r v_r - d33 r + tau_r

and ``nu' = nu_r' + nu_c'`` with ``nu_c' = [r v_c, -r u_c, 0]`` (the body axes turn
under a fixed current).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.models.integrators import rk4_step
from uvpilot.models.vessel import VesselParams

__all__ = ["UsvModel", "body_to_ned", "ned_to_body", "STATE_NAMES"]

#: Order of the entries of the USV state vector.
STATE_NAMES = ("north_m", "east_m", "psi_rad", "u_mps", "v_mps", "r_rad_s")


def body_to_ned(psi_rad: float, u: float, v: float) -> tuple[float, float]:
    """Rotate a body-axes planar vector into NED, the first two rows of (1).

    Returns
    -------
    (north, east):
        ``(u cos psi - v sin psi, u sin psi + v cos psi)``.
    """
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    return c * u - s * v, s * u + c * v


def ned_to_body(psi_rad: float, north: float, east: float) -> tuple[float, float]:
    """Rotate an NED planar vector into body axes (the transpose of (1)).

    For a current this is (13): ``u_c = V cos(gamma_c - psi)``, ``v_c = V sin(gamma_c - psi)``.
    """
    c, s = math.cos(psi_rad), math.sin(psi_rad)
    return c * north + s * east, -s * north + c * east


def _vector(value: ArrayLike, size: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
    return arr


class UsvModel:
    """Planar USV of kinematics (1) and kinetics (3), with current entering through nu_r.

    Parameters
    ----------
    params:
        Inertia (with added mass) and linear damping; the actuator parts of
        ``params`` are not used here (see :class:`uvpilot.models.actuator.Actuator`).

    References
    ----------
    T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
    Wiley, 2011, ch. 8 (irrotational ocean current, relative velocity) and
    ch. 10 (the 3-DOF surface vessel models).
    """

    def __init__(self, params: VesselParams) -> None:
        self._params = params
        p = params
        self._m11, self._m22, self._m33 = p.m11, p.m22, p.m33
        self._d11, self._d22, self._d33 = p.d11, p.d22, p.d33

    @property
    def params(self) -> VesselParams:
        return self._params

    @property
    def mass_matrix(self) -> np.ndarray:
        """M = diag(m11, m22, m33) of (2) under the symmetry assumptions of (3)."""
        return np.diag([self._m11, self._m22, self._m33])

    @property
    def damping_matrix(self) -> np.ndarray:
        """D = diag(d11, d22, d33), linear damping of (3)."""
        return np.diag([self._d11, self._d22, self._d33])

    def derivatives(
        self,
        state: ArrayLike,
        tau: ArrayLike,
        current_ne: ArrayLike | None = None,
    ) -> np.ndarray:
        """Time derivative of the state.

        Parameters
        ----------
        state:
            ``[north_m, east_m, psi_rad, u, v, r]``, (u, v) ground velocity in body axes.
        tau:
            ``[tau_u N, tau_v N, tau_r N m]``: control plus environment, already summed.
        current_ne:
            ``[V_n, V_e]`` m/s, the velocity the water flows with (towards), in NED.
            None means still water.

        Returns
        -------
        numpy.ndarray
            ``[north', east', psi', u', v', r']``.
        """
        x = _vector(state, 6, "state")
        t = _vector(tau, 3, "tau")
        vn, ve = (0.0, 0.0) if current_ne is None else _vector(current_ne, 2, "current_ne")
        psi, u, v, r = float(x[2]), float(x[3]), float(x[4]), float(x[5])
        tau_u, tau_v, tau_r = float(t[0]), float(t[1]), float(t[2])
        m11, m22, m33 = self._m11, self._m22, self._m33

        # (13): the current seen in body axes
        u_c, v_c = ned_to_body(psi, float(vn), float(ve))
        u_r, v_r = u - u_c, v - v_c

        # (3) written in the relative velocity
        du_r = (m22 * v_r * r - self._d11 * u_r + tau_u) / m11
        dv_r = (-m11 * u_r * r - self._d22 * v_r + tau_v) / m22
        dr = ((m11 - m22) * u_r * v_r - self._d33 * r + tau_r) / m33

        # a current fixed in NED rotates in body axes as the hull turns
        du = du_r + r * v_c
        dv = dv_r - r * u_c

        # (1) kinematics with the ground velocity
        dn, de = body_to_ned(psi, u, v)
        return np.array([dn, de, r, du, dv, dr])

    def step(
        self,
        state: ArrayLike,
        tau: ArrayLike,
        current_ne: ArrayLike | None,
        dt_s: float,
    ) -> np.ndarray:
        """One RK4 step of :meth:`derivatives` with ``tau`` and the current held over ``dt_s``."""
        t = _vector(tau, 3, "tau")
        c = None if current_ne is None else _vector(current_ne, 2, "current_ne")
        return rk4_step(lambda x: self.derivatives(x, t, c), _vector(state, 6, "state"), dt_s)

    def kinetic_energy(self, state: ArrayLike) -> float:
        """1/2 nu^T M nu of the ground velocity in J (the storage function of passivity)."""
        x = _vector(state, 6, "state")
        u, v, r = float(x[3]), float(x[4]), float(x[5])
        return 0.5 * (self._m11 * u * u + self._m22 * v * v + self._m33 * r * r)
