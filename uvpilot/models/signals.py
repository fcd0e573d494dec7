"""The values that cross the vehicle boundary.

``NavState`` is what the vehicle's sensors report to the GNC pipeline and
``ActuatorCommand`` is what the pipeline sends back. Both are rounded to the
precision of the MAVLink fields that carry them (float32), so that the same
pipeline fed in-process or over MAVLink sees bit-identical numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

__all__ = ["NavState", "ActuatorCommand", "MotorCommand", "to_f32"]


def to_f32(x: float) -> float:
    """Round a float to the nearest float32, as a MAVLink float field would."""
    return float(np.float32(x))


@dataclass(frozen=True, slots=True)
class NavState:
    """Navigation solution in local NED about the mission origin.

    Carried by LOCAL_POSITION_NED (position, ground velocity) and ATTITUDE
    (angles, rates). ``t_s`` is the autopilot's boot time, at millisecond
    resolution like ``time_boot_ms``.
    """

    t_s: float
    north_m: float
    east_m: float
    down_m: float
    vn_mps: float
    ve_mps: float
    vd_mps: float
    roll_rad: float
    pitch_rad: float
    yaw_rad: float
    roll_rate_rad_s: float
    pitch_rate_rad_s: float
    yaw_rate_rad_s: float

    def wire_rounded(self) -> "NavState":
        """The same state as it arrives after a MAVLink round trip."""
        t_ms = int(round(self.t_s * 1000.0))
        return NavState(
            t_ms / 1000.0,
            *(to_f32(getattr(self, f)) for f in _NAV_FLOAT_FIELDS),
        )

    def is_finite(self) -> bool:
        # The sum is finite only when every term is (an inf or a NaN carries through it); a sum that
        # is not finite may still be an overflow of finite terms, so that case is checked term by term.
        total = (self.t_s + self.north_m + self.east_m + self.down_m + self.vn_mps + self.ve_mps + self.vd_mps
                 + self.roll_rad + self.pitch_rad + self.yaw_rad + self.roll_rate_rad_s + self.pitch_rate_rad_s
                 + self.yaw_rate_rad_s)
        return math.isfinite(total) or all(math.isfinite(getattr(self, f)) for f in ("t_s",) + _NAV_FLOAT_FIELDS)

    @property
    def speed_over_ground_mps(self) -> float:
        return math.hypot(self.vn_mps, self.ve_mps)

    @property
    def surge_mps(self) -> float:
        """Ground velocity along the body x axis (rotation (1) inverted)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return c * self.vn_mps + s * self.ve_mps

    @property
    def sway_mps(self) -> float:
        """Ground velocity along the body y axis (starboard)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return -s * self.vn_mps + c * self.ve_mps


_NAV_FLOAT_FIELDS = (
    "north_m", "east_m", "down_m", "vn_mps", "ve_mps", "vd_mps",
    "roll_rad", "pitch_rad", "yaw_rad",
    "roll_rate_rad_s", "pitch_rate_rad_s", "yaw_rate_rad_s",
)


@dataclass(frozen=True, slots=True)
class ActuatorCommand:
    """Normalised actuator demand, each in [-1, 1].

    ``steering`` +1 is the full positive yaw moment (turn to starboard, heading
    increasing clockwise in NED); ``throttle`` +1 is full forward thrust. The
    vehicle scales them by its own limits. Carried by SET_ACTUATOR_CONTROL_TARGET
    (group 0: controls[2] yaw/steering, controls[3] throttle).
    """

    steering: float = 0.0
    throttle: float = 0.0

    def clamped(self) -> "ActuatorCommand":
        """Setters clamp: NaN becomes 0 (no demand), the rest is limited to [-1, 1]."""
        def c(v: float) -> float:
            return 0.0 if not math.isfinite(v) else min(1.0, max(-1.0, v))
        return ActuatorCommand(c(self.steering), c(self.throttle))

    def wire_rounded(self) -> "ActuatorCommand":
        return replace(self, steering=to_f32(self.steering), throttle=to_f32(self.throttle))

    @staticmethod
    def neutral() -> "ActuatorCommand":
        return ActuatorCommand(0.0, 0.0)


@dataclass(frozen=True, slots=True)
class MotorCommand:
    """A quadrotor's four motor demands, each normalised to [0, 1] over [pwm_min, pwm_max].

    Order front, rear, left, right (:data:`uvpilot.models.quadrotor.MOTOR_NAMES`).
    Carried by SET_ACTUATOR_CONTROL_TARGET (group 0: controls[0..3] in that order),
    so like :class:`ActuatorCommand` it is rounded to float32 before it leaves the
    pipeline; the vehicle maps ``c`` back to ``pwm_min + c (pwm_max - pwm_min)``.
    """

    front: float = 0.0
    rear: float = 0.0
    left: float = 0.0
    right: float = 0.0

    @staticmethod
    def from_pwm(pwm: "np.ndarray | tuple[float, ...]", pwm_min: float, pwm_max: float) -> "MotorCommand":
        """Normalise four PWM values (front, rear, left, right) over [pwm_min, pwm_max]."""
        span = pwm_max - pwm_min
        if not span > 0:
            raise ValueError(f"need pwm_min < pwm_max, got {pwm_min!r}, {pwm_max!r}")
        v = [(float(x) - pwm_min) / span for x in pwm]
        if len(v) != 4:
            raise ValueError(f"need 4 PWM values, got {len(v)}")
        return MotorCommand(*v)

    def values(self) -> tuple[float, float, float, float]:
        return (self.front, self.rear, self.left, self.right)

    def to_pwm(self, pwm_min: float, pwm_max: float) -> np.ndarray:
        """The PWM values the vehicle applies: ``pwm_min + c (pwm_max - pwm_min)`` of the clamped demand."""
        c = np.array(self.clamped().values())
        return pwm_min + c * (pwm_max - pwm_min)

    def clamped(self) -> "MotorCommand":
        """NaN becomes 0 (motor stopped), the rest is limited to [0, 1]."""
        def c(v: float) -> float:
            return 0.0 if not math.isfinite(v) else min(1.0, max(0.0, v))
        return MotorCommand(*(c(v) for v in self.values()))

    def wire_rounded(self) -> "MotorCommand":
        return MotorCommand(*(to_f32(v) for v in self.values()))

    @staticmethod
    def idle() -> "MotorCommand":
        """All motors at pwm_min."""
        return MotorCommand(0.0, 0.0, 0.0, 0.0)
