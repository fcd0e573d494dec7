"""Parameters of the USV heading and surge-speed controllers (``control:`` in YAML)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from uvpilot.fdd.estimate_settle import EstimateSettleParams

__all__ = ["HeadingControlParams", "SpeedControlParams", "SfControlParams", "ResynthesisParams", "ControlParams",
           "CONTROL_LAWS", "LPV_CONTROL_LAWS", "SF_CONTROL_LAWS", "RESYNTHESIS_LAWS"]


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


@dataclass(frozen=True)
class ResynthesisParams:
    """Online re-synthesis (``control: {resynthesis: ...}``; beyond the thesis, issue 12.2).

    When ``enabled``, a law whose design takes the estimated rudder effectiveness (:data:`RESYNTHESIS_LAWS`;
    a quadrotor's quad-aftc: each motor's, ``QUAD_RESYNTHESIS_LAWS``)
    re-designs its gains for the faulty input matrix once the estimate has settled: below ``threshold``,
    its spread within ``band``, for ``settle_s`` (:class:`uvpilot.fdd.estimate_settle.EstimateSettleParams`,
    whose ``rearm_change`` says how far from the last one a newly settled level must lie to re-design
    again). The present gain flies while the design is solved. ``delay_s`` is for in-process runs only, where the design is solved
    at the settled step: the new gain is used ``delay_s`` of simulated time later, standing for a worker's
    solve time (a daemon uses the gain when its worker has solved it).
    """

    enabled: bool = False
    threshold: float = 0.7
    settle_s: float = 5.0
    band: float = 0.05
    rearm_change: float = 0.1
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0):
            raise ValueError(f"resynthesis delay_s must be a finite number >= 0 s, got {self.delay_s!r}")
        self.settle_params()  # the detector's checks

    def settle_params(self) -> EstimateSettleParams:
        """The settled-estimate detector's parameters."""
        return EstimateSettleParams(threshold=self.threshold, settle_s=self.settle_s, band=self.band,
                                    rearm_change=self.rearm_change)


#: the five controllers of Table 3.3; they steer with a rudder
SF_CONTROL_LAWS = tuple(f"sf-controller-{i}" for i in range(1, 6))
#: tracking controllers known by name (uvpilot.control.tracking registers their factories)
#: the 4.4 laws, designed on the vessel's LPV model (178)
LPV_CONTROL_LAWS = ("lpv-ftc", "lpv-lqr")
CONTROL_LAWS = ("los-heading", "adaptive-ftc") + LPV_CONTROL_LAWS + SF_CONTROL_LAWS
#: the laws whose design takes the estimated rudder effectiveness (uvpilot.control.lpv_design), so they can
#: re-design online (ResynthesisParams)
RESYNTHESIS_LAWS = LPV_CONTROL_LAWS


@dataclass(frozen=True)
class ControlParams:
    """``law`` names the tracking controller; ``heading`` and ``speed`` parametrise the default one,
    ``speed`` also the surge loop of the others, ``sf`` the Serret-Frenet controllers, ``resynthesis``
    the online re-design of the 4.4 laws."""

    heading: HeadingControlParams = field(default_factory=HeadingControlParams)
    speed: SpeedControlParams = field(default_factory=SpeedControlParams)
    law: str = "los-heading"
    sf: SfControlParams = field(default_factory=SfControlParams)
    resynthesis: ResynthesisParams = field(default_factory=ResynthesisParams)

    def __post_init__(self) -> None:
        if self.law not in CONTROL_LAWS:
            raise ValueError(f"control law must be one of {CONTROL_LAWS}, got {self.law!r}")
