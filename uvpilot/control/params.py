"""Parameters of the USV heading and surge-speed controllers (``control:`` in YAML)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["HeadingControlParams", "SpeedControlParams", "SfControlParams", "ControlParams", "CONTROL_LAWS",
           "LPV_CONTROL_LAWS", "SF_CONTROL_LAWS"]


@dataclass(frozen=True)
class HeadingControlParams:
    """PID heading autopilot placed on the first-order Nomoto model m33 r' + d33 r = tau_r.

    Closed-loop natural frequency ``omega_n_rad_s`` and damping ``zeta`` give
    Kp = m33 wn^2 and Kd = 2 zeta wn m33 - d33; ``integral_time_s`` is Ti of the
    integral action (inf: none). The yaw-rate feed-forward is d/dt psi_d passed
    through a first-order filter of time constant ``yaw_rate_filter_s`` (3.1.4),
    after limiting it to ``max_yaw_rate_rad_s``: a waypoint switch makes psi_d jump,
    and differentiating a jump would kick the rudder by the whole jump.
    """

    omega_n_rad_s: float = 1.0
    zeta: float = 0.9
    integral_time_s: float = math.inf
    yaw_rate_filter_s: float = 0.5
    max_yaw_rate_rad_s: float = math.radians(45.0)  # >= U / Delta_min = 1.5 / 2 rad/s of 3.1.4

    def __post_init__(self) -> None:
        if not (self.omega_n_rad_s > 0 and self.zeta > 0 and self.integral_time_s > 0
                and self.yaw_rate_filter_s > 0 and self.max_yaw_rate_rad_s > 0):
            raise ValueError("heading control omega_n, zeta, integral_time_s, yaw_rate_filter_s and "
                             "max_yaw_rate_rad_s must be > 0")


@dataclass(frozen=True)
class SpeedControlParams:
    """Surge speed PI on m11 u' + d11 u = tau_u with damping feed-forward:
    tau_u = d11 u_d + m11 w (e + (1/Ti) int e), e = u_d - u.

    ``bandwidth_rad_s`` is w, the closed-loop speed bandwidth; ``integral_time_s``
    is Ti (inf: no integral action).
    """

    bandwidth_rad_s: float = 1.0
    integral_time_s: float = 3.0

    def __post_init__(self) -> None:
        if not (self.bandwidth_rad_s > 0 and self.integral_time_s > 0):
            raise ValueError("speed control bandwidth and integral_time_s must be > 0")


@dataclass(frozen=True)
class SfControlParams:
    """The Serret-Frenet controllers of 3.2 (``control: {sf: ...}``).

    ``design_speed_mps`` is the surge speed u the model (40)-(41) is linearised at and
    the gains are designed for (3.2.5 flies at 0.1 m/s).
    """

    design_speed_mps: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.design_speed_mps) and self.design_speed_mps > 0):
            raise ValueError(f"sf design_speed_mps must be a finite number > 0, got {self.design_speed_mps!r}")


#: the five controllers of Table 3.3; they steer with a rudder
SF_CONTROL_LAWS = tuple(f"sf-controller-{i}" for i in range(1, 6))
#: tracking controllers known by name (uvpilot.control.tracking registers their factories)
#: the 4.4 laws, designed on the vessel's LPV model (178)
LPV_CONTROL_LAWS = ("lpv-ftc", "lpv-lqr")
CONTROL_LAWS = ("los-heading", "adaptive-ftc") + LPV_CONTROL_LAWS + SF_CONTROL_LAWS


@dataclass(frozen=True)
class ControlParams:
    """``law`` names the tracking controller; ``heading`` and ``speed`` parametrise the default one,
    ``speed`` also the surge loop of the others, ``sf`` the Serret-Frenet controllers."""

    heading: HeadingControlParams = field(default_factory=HeadingControlParams)
    speed: SpeedControlParams = field(default_factory=SpeedControlParams)
    law: str = "los-heading"
    sf: SfControlParams = field(default_factory=SfControlParams)

    def __post_init__(self) -> None:
        if self.law not in CONTROL_LAWS:
            raise ValueError(f"control law must be one of {CONTROL_LAWS}, got {self.law!r}")
