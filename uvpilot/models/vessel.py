"""Parameters of a 3-DOF surface vessel and its actuators (Fossen notation).

The numbers come from a vessel YAML in ``uvpilot/vehicles/usv/vessels/`` (loaded by
``uvpilot.config.load_vessel``); this module only holds and checks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uvpilot.models.lpv_usv import LpvUsvParams

__all__ = ["ActuatorParams", "SteeringParams", "PropulsionParams", "VesselParams", "DYNAMICS_KINDS", "VesselDynamics"]


@dataclass(frozen=True)
class ActuatorParams:
    """First-order actuator (42)-(44): u/u_o = b/(s + a), |u| <= limit, |u_r| <= rate_limit.

    ``unit`` names what the actuator position is (``rad`` for a rudder angle,
    ``N`` for a force). ``lower``/``upper`` default to -limit/+limit and let a
    propeller be asymmetric (less thrust astern).
    """

    limit: float
    rate_limit: float
    a_per_s: float
    b_per_s: float
    unit: str
    lower: float | None = None
    upper: float | None = None

    def __post_init__(self) -> None:
        for name in ("limit", "rate_limit", "a_per_s", "b_per_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"actuator {name} must be a finite number > 0, got {v!r}")
        lo, hi = self.bounds
        if not lo < hi:
            raise ValueError(f"actuator lower bound {lo} must be below upper bound {hi}")

    @property
    def bounds(self) -> tuple[float, float]:
        lo = -self.limit if self.lower is None else self.lower
        hi = self.limit if self.upper is None else self.upper
        return lo, hi


@dataclass(frozen=True)
class SteeringParams:
    """How the steering actuator makes a yaw moment tau_r.

    ``kind`` is ``rudder`` (position in rad, tau_r = moment_per_unit * delta) or
    ``differential_thrust`` (position is the thrust difference port minus
    starboard in N, tau_r = moment_per_unit * dF with moment_per_unit the lever
    arm in m). Positive tau_r turns the vessel to starboard (clockwise in NED).
    """

    kind: str
    moment_per_unit: float
    actuator: ActuatorParams

    def __post_init__(self) -> None:
        if self.kind not in ("rudder", "differential_thrust"):
            raise ValueError(f"steering kind must be 'rudder' or 'differential_thrust', got {self.kind!r}")
        if not (math.isfinite(self.moment_per_unit) and self.moment_per_unit > 0):
            raise ValueError(f"steering moment_per_unit must be > 0, got {self.moment_per_unit!r}")


@dataclass(frozen=True)
class PropulsionParams:
    """Surge thrust actuator; position is the surge force tau_u in N."""

    actuator: ActuatorParams


@dataclass(frozen=True)
class VesselParams:
    """Inertia (with added mass) and linear damping of model (3), plus actuators.

    m11, m22, m33 in kg, kg, kg m^2; d11, d22, d33 in kg/s, kg/s, kg m^2/s. ``lpv`` is the
    vessel's mass-dependent surge-steering model (178)-(184) when its file has one
    (``dynamics: lpv-178``); the 4.4 controllers are designed on it.
    """

    name: str
    m11: float
    m22: float
    m33: float
    d11: float
    d22: float
    d33: float
    steering: SteeringParams
    propulsion: PropulsionParams
    length_m: float | None = None
    lpv: LpvUsvParams | None = None

    def __post_init__(self) -> None:
        for name in ("m11", "m22", "m33", "d11", "d22", "d33"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"vessel {name} must be a finite number > 0, got {v!r}")

    @property
    def max_yaw_moment_nm(self) -> float:
        lo, hi = self.steering.actuator.bounds
        return self.steering.moment_per_unit * min(-lo, hi)


#: vessel models the SITL can integrate: model (1)+(3), or the LPV model (178)-(184) (``dynamics:``)
DYNAMICS_KINDS = ("3dof", "lpv-178")


@dataclass(frozen=True)
class VesselDynamics:
    """Which model the SITL integrates for a vessel (the vessel file's ``dynamics`` and ``lpv``).

    Attributes
    ----------
    kind:
        ``"3dof"``: kinematics (1) and kinetics (3) with the vessel's diagonal coefficients;
        ``"lpv-178"``: the surge-steering model (178)-(184) with ``lpv``'s mass-dependent
        coefficients (Table 4.3), kinematics (1) for the position.
    lpv:
        The LPV coefficients (``lpv-178`` only).
    mass_kg:
        Mass at the start of a run (``lpv-178`` only); a mission's ``sim.payload`` changes it.
    """

    kind: str = "3dof"
    lpv: LpvUsvParams | None = None
    mass_kg: float | None = None

    def __post_init__(self) -> None:
        if self.kind not in DYNAMICS_KINDS:
            raise ValueError(f"dynamics must be one of {DYNAMICS_KINDS}, got {self.kind!r}")
        if self.kind == "lpv-178":
            if self.lpv is None or self.mass_kg is None:
                raise ValueError("lpv-178 dynamics need LPV parameters and a mass")
            if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
                raise ValueError(f"mass_kg must be a finite number > 0, got {self.mass_kg!r}")
        elif self.lpv is not None or self.mass_kg is not None:
            raise ValueError("only lpv-178 dynamics take LPV parameters and a mass")

    @property
    def mass_dependent(self) -> bool:
        """True when the model's coefficients depend on the mass (a payload can change them)."""
        return self.kind == "lpv-178"
