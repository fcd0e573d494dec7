"""One GNC step for a USV: navigation -> guidance -> control.

The same ``GncPipeline`` runs in-process (``uvpilot sim``), behind the daemon with
the built-in SITL over MAVLink, and with a real autopilot. It is pure: time and
measurements come in as arguments, commands and diagnostics go out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from uvpilot.control.allocation import allocate
from uvpilot.control.heading import HeadingController
from uvpilot.control.params import LPV_CONTROL_LAWS, SF_CONTROL_LAWS, ControlParams
from uvpilot.control.speed import SpeedController
from uvpilot.control.tracking import CONTROLLERS, TrackingController, TrackingReference, make_controller
from uvpilot.guidance.follower import PathFollower, StationParams
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.guidance.turn_rate_heading import TurnRateHeading
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.fdd.fault_decision import FaultChannel
from uvpilot.models.vessel import VesselParams
from uvpilot.vehicles.fault_report import Estimate, FaultReport
from uvpilot.vehicles.kind import PipelineOutput
from uvpilot.vehicles.resynthesis import ResynthesisRequest, ResynthesisTrigger

__all__ = ["GncParams", "GncOutput", "GncPipeline", "fault_report"]


@dataclass(frozen=True)
class GncParams:
    vessel: VesselParams
    guidance: GuidanceParams = field(default_factory=GuidanceParams)
    control: ControlParams = field(default_factory=ControlParams)
    station: StationParams = field(default_factory=StationParams)


@dataclass(frozen=True)
class GncOutput(PipelineOutput):
    """What one step decided (:class:`PipelineOutput`), with the surge force and yaw moment demanded.

    ``command`` is an :class:`ActuatorCommand`, ``guidance`` a :class:`GuidanceOutput` or
    None while no route is being flown.
    """

    tau_u_n: float
    tau_r_nm: float


def fault_report(params: GncParams) -> FaultReport:
    """What the boat's law estimates (docs/mavlink.md "Fault telemetry"): the adaptive FTC's additive
    yaw-moment fault (4.3), the LPV observer's effectiveness of thrust and rudder and the mass estimate
    (4.4, both 4.4 laws run the estimators), the Serret-Frenet observer's yaw and sway disturbance
    of (41), N m and N (3.2); the LOS heading law estimates nothing."""
    law, st = params.control.law, params.vessel.steering
    if law == "adaptive-ftc":
        yaw_authority_nm = st.moment_per_unit * st.actuator.limit  # what steering_authority_lost compares with
        return FaultReport([Estimate("f_hat_nm", "FTC_F_YAW", FaultChannel("RUD", 0.0, yaw_authority_nm))])
    if law in LPV_CONTROL_LAWS:
        return FaultReport([Estimate("lpv_eff_thrust", "FTC_E_THR", FaultChannel("THR", 1.0, 1.0)),
                            Estimate("lpv_eff_rudder", "FTC_E_RUD", FaultChannel("RUD", 1.0, 1.0)),
                            Estimate("lpv_mass_hat_kg", "FTC_MASS")])
    if law in SF_CONTROL_LAWS:
        return FaultReport([Estimate("sf_w_hat_yaw", "DST_YAW"), Estimate("sf_w_hat_sway", "DST_SWAY")])
    return FaultReport()


class GncPipeline:
    """Guidance (LOS family) + a tracking controller chosen by name + allocation.

    ``start(route, nav)`` begins a route from the vehicle's present position;
    ``step(nav, dt_s)`` returns the command for the next period. A non-finite
    navigation state holds the last command and flags ``nav_valid = False``.

    While the follower keeps station (a loiter, a held route end) the pipeline
    stays active: neutral thrust inside the dead band, a slow approach outside.
    A route with ``hold_at_end`` therefore never ends by itself; ``stop()`` ends it.
    ``set_speed`` overrides the route's leg speeds until the route's own
    programmed speed changes (a later DO_CHANGE_SPEED item) or a new start.

    With ``control.resynthesis.enabled`` and a law that re-designs from a fault estimate, each step
    feeds the law's estimate to a :class:`~uvpilot.vehicles.resynthesis.ResynthesisTrigger`; when it
    settles, :meth:`take_resynthesis` hands out the request once, and :meth:`adopt_resynthesis`
    gives the law the solved design. The trigger is not reset by a new start: the fault is the
    vehicle's, not the route's.
    """

    def __init__(self, params: GncParams, controller: TrackingController | None = None) -> None:
        self.params = params
        self.follower = PathFollower(params.guidance, params.station)
        # a controller given here flies in place of params.control.law's until it is swapped in
        # (a start whose design is not cached yet: uvpilot.service.design_worker)
        self.controller = controller if controller is not None else make_controller(params.vessel, params.control)
        self.faults = fault_report(params)
        self._route: Route | None = None
        self._last = ActuatorCommand.neutral()
        self._finished = False
        self._speed_override_mps: float | None = None
        self._override_base_mps: float | None = None  # the programmed speed when the override was set
        self._programmed_mps: float | None = None
        self._follow: TurnRateHeading | None = None
        rs, watched = params.control.resynthesis, self._resynthesis_estimate()
        self.resynthesis = (ResynthesisTrigger(rs.settle_params(), params.control.law, *watched, delay_s=rs.delay_s)
                            if rs.enabled and watched is not None else None)
        self._resynthesis_request: ResynthesisRequest | None = None

    def _resynthesis_estimate(self) -> tuple[str, str] | None:
        """(diagnostics key, channel) the configured law re-designs from; None when it cannot."""
        return getattr(CONTROLLERS.get(self.params.control.law), "resynthesis_estimate", None)

    def take_resynthesis(self) -> ResynthesisRequest | None:
        """The re-design request of the last step (once), or None."""
        req, self._resynthesis_request = self._resynthesis_request, None
        return req

    def adopt_resynthesis(self, request: ResynthesisRequest, design: object) -> None:
        """The law flies ``design``, solved for ``request``, from the next step (bumplessly: the law's own handover).

        A pipeline flying another law meanwhile (a start's fallback while its first design is solved) refuses:
        ValueError, and nothing changes.
        """
        adopt = getattr(self.controller, "adopt_resynthesis", None)
        if adopt is None or getattr(self.controller, "law_name", None) != request.law:
            raise ValueError(f"the pipeline does not fly {request.law} now: its re-design is not used")
        adopt(design)

    def _note_resynthesis(self, dt_s: float, t_s: float, cdiag: dict[str, float]) -> None:
        solve_for = getattr(self.controller, "resynthesis_solve", None)
        if self.resynthesis is None or solve_for is None:
            return  # a fallback law flies: its diagnostics hold no estimate to re-design from
        req = self.resynthesis.step(dt_s, t_s, cdiag, solve_for)
        if req is not None:
            self._resynthesis_request = req

    @property
    def active(self) -> bool:
        return self._follow is not None or (self._route is not None and not self._finished)

    @property
    def following(self) -> bool:
        """Whether the pipeline flies speed and turn-rate references (a formation) rather than a route."""
        return self._follow is not None

    @property
    def route(self) -> Route | None:
        return self._route

    def start(self, route: Route, nav: NavState) -> None:
        """Fly ``route``; the first leg starts where the vehicle is now."""
        self._route = route
        self._follow = None
        self._finished = False
        self._speed_override_mps = self._override_base_mps = self._programmed_mps = None
        self.follower.reset(route, np.array([nav.north_m, nav.east_m]))
        self.controller.reset()
        self.faults.reset()

    def retune(self, guidance: GuidanceParams, control: ControlParams) -> None:
        """New guidance and loop numbers between two steps, every state kept (estimates, integrals, filters).

        The laws are those built at start (which law is fixed while running); only their numbers
        change: the heading cascade's and the surge PI's, where the controller has them.
        """
        self.params = replace(self.params, guidance=guidance, control=control)
        self.follower.retune(guidance)
        heading = getattr(self.controller, "heading", None)
        if isinstance(heading, HeadingController):
            heading.retune(control.heading)
        speed = getattr(self.controller, "speed", None)
        if isinstance(speed, SpeedController):
            speed.params = control.speed

    def set_speed(self, speed_mps: float | None) -> None:
        """Fly the route's legs at ``speed_mps`` from now (None: the programmed speeds again)."""
        if speed_mps is not None and not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"speed_mps must be a finite number > 0 m/s or None, got {speed_mps!r}")
        self._speed_override_mps = speed_mps
        self._override_base_mps = self._programmed_mps

    @property
    def speed_cmd_mps(self) -> float | None:
        """The leg speed being flown now (override or programmed), m/s; None before a step."""
        return self._speed_override_mps if self._speed_override_mps is not None else self._programmed_mps

    def stop(self) -> None:
        """Leave the route (hold): neutral actuators from the next step."""
        self._route = None
        self._follow = None
        self._finished = False
        self._last = ActuatorCommand.neutral()

    def start_follow(self, nav: NavState) -> None:
        """Fly speed and turn-rate references from now (:meth:`follow`), from the present heading."""
        self._route = None
        self._finished = False
        self._follow = TurnRateHeading()
        self._follow.reset(nav.yaw_rad)
        self.controller.reset()
        self.faults.reset()

    def follow(self, nav: NavState, dt_s: float, speed_mps: float, turn_rate_rad_s: float) -> GncOutput:
        """One step on a formation's references: the heading loop tracks the integrated turn rate."""
        if self._follow is None:
            raise RuntimeError("follow() needs start_follow() first")
        if not nav.is_finite():
            return GncOutput(self._last, None, False, {"nav_valid": 0.0}, tau_u_n=math.nan, tau_r_nm=math.nan)
        psi_d = self._follow.step(dt_s, nav.yaw_rad, turn_rate_rad_s)
        speed = max(speed_mps, self.params.guidance.min_speed_mps)
        ref = TrackingReference(psi_d, speed_mps, 0.0, psi_d, turn_rate_rad_s / speed)
        tau_u, tau_r, cdiag = self.controller.step(dt_s, nav, ref)
        cmd = allocate(self.params.vessel, tau_u, tau_r).wire_rounded()
        self._last = cmd
        self.faults.step(dt_s, cdiag)
        self._note_resynthesis(dt_s, nav.t_s, cdiag)
        diag = {"nav_valid": 1.0, "heading_ref_rad": psi_d, "speed_ref_mps": speed_mps,
                "turn_rate_ref_rad_s": turn_rate_rad_s, **cdiag}
        return GncOutput(cmd, None, True, diag, tau_u_n=tau_u, tau_r_nm=tau_r)

    def resume_controllers(self) -> None:
        """After a gap in the loop (link loss), restart filters so no stale derivative kicks."""
        self.controller.reset()

    def step(self, nav: NavState, dt_s: float) -> GncOutput:
        if not nav.is_finite():
            return GncOutput(self._last, None, False, {"nav_valid": 0.0}, tau_u_n=math.nan, tau_r_nm=math.nan)
        if self._route is None or self._finished:
            self._last = ActuatorCommand.neutral()
            return GncOutput(self._last, None, True, {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)

        pos = np.array([nav.north_m, nav.east_m])
        vel = np.array([nav.vn_mps, nav.ve_mps])
        g = self.follower.step(nav.t_s, dt_s, pos, vel, nav.yaw_rad)
        if g.keeping_station and g.thrust_off:
            self.controller.reset()  # no integrator state carried across a coast
            self._last = ActuatorCommand.neutral()
            return GncOutput(self._last, g, True, {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)
        if g.finished and not g.keeping_station:
            self._finished = True
            self._last = ActuatorCommand.neutral()
            return GncOutput(self._last, g, True, {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)

        speed_cmd = g.speed_cmd_mps
        if not g.keeping_station:
            self._update_override(g.speed_cmd_mps)
            if self._speed_override_mps is not None:
                speed_cmd = self._speed_override_mps
        ref = TrackingReference(g.heading_cmd_rad, speed_cmd, g.xtrack_m, g.path_angle_rad, g.curvature_per_m)
        tau_u, tau_r, cdiag = self.controller.step(dt_s, nav, ref)
        cmd = allocate(self.params.vessel, tau_u, tau_r).wire_rounded()
        self._last = cmd
        self.faults.step(dt_s, cdiag)
        self._note_resynthesis(dt_s, nav.t_s, cdiag)
        diag = {"nav_valid": 1.0, **cdiag}
        return GncOutput(cmd, g, True, diag, tau_u_n=tau_u, tau_r_nm=tau_r)

    def fault_estimates(self) -> dict[str, float]:
        """The law's estimates and decisions after the last step, by telemetry name (:func:`fault_report`)."""
        return self.faults.values()

    def _update_override(self, programmed_mps: float) -> None:
        """Drop a speed override once the route's programmed speed changes under it."""
        self._programmed_mps = programmed_mps
        if self._speed_override_mps is None:
            return
        if self._override_base_mps is None:
            self._override_base_mps = programmed_mps  # set before the first step of the route
        elif programmed_mps != self._override_base_mps:
            self._speed_override_mps = self._override_base_mps = None
