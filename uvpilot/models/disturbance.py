"""Time-windowed generalised-force disturbances of a simulated USV (``sim: {disturbances: ...}``).

A disturbance is an acceleration a(t) on one body axis that acts on [start_s, end_s):
``constant`` a(t) = a, or ``sine`` a(t) = A sin(omega t) with t the simulation time (so
0.4 sin(0.1 t) from 60 s is the thesis's scenario 2 of 3.2.5.1, not a sine restarted at
60 s). It enters model (3) as the generalised force of an acceleration of the rigid body
with its added mass: tau_u = m11 a (surge), tau_v = m22 a (sway, the tau_vE of 3.2.5),
tau_r = m33 a (yaw, a in rad/s^2).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from uvpilot.models.vessel import VesselParams

__all__ = ["DISTURBANCE_AXES", "DISTURBANCE_KINDS", "DisturbanceSpec", "total_force"]

#: body axes a disturbance can act on, in the order of the force vector [tau_u, tau_v, tau_r]
DISTURBANCE_AXES = ("surge", "sway", "yaw")
DISTURBANCE_KINDS = ("constant", "sine")


@dataclass(frozen=True)
class DisturbanceSpec:
    """One disturbance.

    Attributes
    ----------
    axis:
        ``surge``, ``sway`` or ``yaw``.
    kind:
        ``constant`` or ``sine``.
    amplitude:
        a (constant) or A (sine), m/s^2 for surge and sway, rad/s^2 for yaw.
    omega_rad_s:
        omega of the sine (> 0); 0 for a constant.
    start_s, end_s:
        The window [start_s, end_s) in simulation time; end_s may be inf.
    """

    axis: str
    kind: str
    amplitude: float
    start_s: float = 0.0
    end_s: float = math.inf
    omega_rad_s: float = 0.0

    def __post_init__(self) -> None:
        if self.axis not in DISTURBANCE_AXES:
            raise ValueError(f"disturbance axis must be one of {', '.join(DISTURBANCE_AXES)}, got {self.axis!r}")
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"disturbance kind must be one of {', '.join(DISTURBANCE_KINDS)}, got {self.kind!r}")
        if not math.isfinite(self.amplitude):
            raise ValueError(f"disturbance amplitude must be finite, got {self.amplitude!r}")
        if not (math.isfinite(self.start_s) and self.start_s >= 0):
            raise ValueError(f"disturbance start_s must be a finite number >= 0, got {self.start_s!r}")
        if math.isnan(self.end_s) or not self.end_s > self.start_s:
            raise ValueError(f"disturbance end_s must be > start_s = {self.start_s:g}, got {self.end_s!r}")
        if self.kind == "sine" and not (math.isfinite(self.omega_rad_s) and self.omega_rad_s > 0):
            raise ValueError(f"a sine disturbance needs a finite omega_rad_s > 0, got {self.omega_rad_s!r}")
        if self.kind == "constant" and self.omega_rad_s != 0.0:
            raise ValueError("a constant disturbance takes no omega_rad_s")

    def acceleration(self, t_s: float) -> float:
        """a(t): m/s^2 (surge, sway) or rad/s^2 (yaw); 0 outside [start_s, end_s)."""
        if not self.start_s <= t_s < self.end_s:
            return 0.0
        if self.kind == "constant":
            return self.amplitude
        return self.amplitude * math.sin(self.omega_rad_s * t_s)

    def force(self, t_s: float, vessel: VesselParams) -> np.ndarray:
        """The generalised force [tau_u N, tau_v N, tau_r N m] of a(t) on ``vessel``."""
        tau = np.zeros(3)
        i = DISTURBANCE_AXES.index(self.axis)
        mass = (vessel.m11, vessel.m22, vessel.m33)[i]
        tau[i] = mass * self.acceleration(t_s)
        return tau


def total_force(specs: Sequence[DisturbanceSpec], t_s: float, vessel: VesselParams) -> np.ndarray:
    """Sum of the forces of ``specs`` at ``t_s`` (zeros for none)."""
    tau = np.zeros(3)
    for s in specs:
        tau += s.force(t_s, vessel)
    return tau
