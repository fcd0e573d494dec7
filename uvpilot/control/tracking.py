"""Tracking controllers for a USV, chosen by name (``control: {law: ...}`` in YAML).

Every controller takes the navigation state and the guidance's reference for this step
and returns the surge force and yaw moment it wants; ``uvpilot.gnc`` allocates them to
the actuators. New controllers (the fault-tolerant laws of chapter 4, the Serret-Frenet
controllers of 3.2) register here, so the vehicle swaps laws without other changes.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Mapping, Protocol

from uvpilot.control.heading import HeadingController
from uvpilot.control.params import ControlParams
from uvpilot.control.speed import SpeedController
from uvpilot.models.signals import NavState
from uvpilot.models.vessel import VesselParams

__all__ = ["TrackingReference", "TrackingController", "LosHeadingController", "CONTROLLERS", "make_controller"]


@dataclass(frozen=True)
class TrackingReference:
    """What the guidance asks of the controller at one step."""

    heading_cmd_rad: float
    speed_cmd_mps: float
    xtrack_m: float
    path_angle_rad: float
    curvature_per_m: float


class TrackingController(Protocol):
    def reset(self) -> None: ...

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        """Returns (tau_u in N, tau_r in N m, diagnostics)."""
        ...


class LosHeadingController:
    """The default: the heading cascade of ``uvpilot.control.heading`` and the surge PI."""

    def __init__(self, vessel: VesselParams, control: ControlParams) -> None:
        self.heading = HeadingController(control.heading, vessel.m33, vessel.d33, vessel.max_yaw_moment_nm)
        lo, hi = vessel.propulsion.actuator.bounds
        self.speed = SpeedController(control.speed, vessel.m11, vessel.d11, lo, hi)

    def reset(self) -> None:
        self.heading.reset()
        self.speed.reset()

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        tau_r, hdiag = self.heading.step(dt_s, ref.heading_cmd_rad, nav.yaw_rad, nav.yaw_rate_rad_s)
        tau_u, sdiag = self.speed.step(dt_s, ref.speed_cmd_mps, nav.surge_mps)
        return tau_u, tau_r, {**hdiag, **sdiag}


class AdaptiveFtcTracking:
    """Thesis 4.3: the adaptive fault-tolerant heading law (157)-(177) with the surge PI.

    Gains come from LMI synthesis at construction (configuration) time, cached on disk
    in ``.uvpilot-cache/synthesis`` keyed by the model and weights, so a second start
    does not solve again.
    """

    def __init__(self, vessel: VesselParams, control: ControlParams) -> None:
        from uvpilot.control.adaptive_ftc import (AdaptiveFtcController, AdaptiveFtcParams, AftcDesign,
                                                  design_gains)
        from uvpilot.control.nomoto import NomotoModel
        from uvpilot.control.synthesis_cache import SynthesisCache
        from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimatorParams

        model = NomotoModel.from_vessel(vessel)
        u_max = vessel.max_yaw_moment_nm
        design = AftcDesign()
        gains = design_gains(model, u_max, design, cache=SynthesisCache())
        est = AdaptiveFaultEstimatorParams(k_p=design.k_p, k_d=design.k_d, lower=-u_max, upper=u_max)
        self.heading = AdaptiveFtcController(AdaptiveFtcParams(max_moment_nm=u_max, estimator=est), model, gains)
        lo, hi = vessel.propulsion.actuator.bounds
        self.speed = SpeedController(control.speed, vessel.m11, vessel.d11, lo, hi)

    def reset(self) -> None:
        self.heading.reset()
        self.speed.reset()

    def step(self, dt_s: float, nav: NavState, ref: TrackingReference) -> tuple[float, float, dict[str, float]]:
        tau_r, hdiag = self.heading.step(dt_s, ref.heading_cmd_rad, nav.yaw_rad, nav.yaw_rate_rad_s)
        tau_u, sdiag = self.speed.step(dt_s, ref.speed_cmd_mps, nav.surge_mps)
        return tau_u, tau_r, {**{k: float(v) for k, v in hdiag.items()}, **sdiag}


ControllerFactory = Callable[[VesselParams, ControlParams], TrackingController]

CONTROLLERS: Mapping[str, ControllerFactory] = MappingProxyType({
    "los-heading": LosHeadingController,
    "adaptive-ftc": AdaptiveFtcTracking,
})


def make_controller(vessel: VesselParams, control: ControlParams) -> TrackingController:
    try:
        factory = CONTROLLERS[control.law]
    except KeyError:
        raise ValueError(f"unknown controller {control.law!r}; known: {', '.join(sorted(CONTROLLERS))}") from None
    return factory(vessel, control)
