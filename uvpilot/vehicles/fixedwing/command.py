"""What a fixed-wing pipeline sends: the four input demands, each normalised to its limit (238)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.models.signals import to_f32

__all__ = ["SurfaceCommand"]


@dataclass(frozen=True, slots=True)
class SurfaceCommand:
    """Elevator, throttle, aileron and rudder demands in [-1, 1] (1 = each input's limit u_max of (238)).

    On the wire they are SET_ACTUATOR_CONTROL_TARGET group 0 controls 1, 3, 0 and 2 (PX4's
    roll, pitch, yaw, throttle order: aileron 0, elevator 1, rudder 2, throttle 3).
    """

    elevator: float
    throttle: float
    aileron: float
    rudder: float

    @staticmethod
    def from_rad(u_rad: np.ndarray, limits: np.ndarray) -> "SurfaceCommand":
        """From the demands in rad (the throttle in its own unit) and the four limits they are normalised by."""
        e, t, a, r = (float(v) / float(lim) for v, lim in zip(u_rad, limits))
        return SurfaceCommand(e, t, a, r).clamped()

    @staticmethod
    def neutral() -> "SurfaceCommand":
        """Every surface at trim."""
        return SurfaceCommand(0.0, 0.0, 0.0, 0.0)

    def to_rad(self, limits: np.ndarray) -> np.ndarray:
        return np.array([self.elevator, self.throttle, self.aileron, self.rudder]) * np.asarray(limits, dtype=float)

    def clamped(self) -> "SurfaceCommand":
        def c(v: float) -> float:
            return min(1.0, max(-1.0, v)) if math.isfinite(v) else 0.0

        return SurfaceCommand(c(self.elevator), c(self.throttle), c(self.aileron), c(self.rudder))

    def wire_rounded(self) -> "SurfaceCommand":
        return SurfaceCommand(to_f32(self.elevator), to_f32(self.throttle), to_f32(self.aileron), to_f32(self.rudder))

    def controls(self) -> tuple[float, ...]:
        """SET_ACTUATOR_CONTROL_TARGET group 0 controls[0:8]."""
        return (self.aileron, self.elevator, self.rudder, self.throttle, 0.0, 0.0, 0.0, 0.0)

    @staticmethod
    def from_controls(controls: "list[float] | tuple[float, ...]") -> "SurfaceCommand":
        return SurfaceCommand(float(controls[1]), float(controls[3]), float(controls[0]), float(controls[2])).clamped()
