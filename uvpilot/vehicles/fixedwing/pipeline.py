"""One GNC step for a fixed-wing UAV: navigation -> LOS waypoint guidance -> the inner loop (233) by name.

The guidance is the boats' path follower (:class:`uvpilot.guidance.follower.PathFollower`:
straight legs, a LOS law, waypoint switching), its heading command taken as the course
command chi_d; the speed command is the leg's. The inner loop (``fw-lqr`` by default)
makes y = [v, chi, h] follow [v_d, chi_d, h_d] (:mod:`uvpilot.control.fixedwing_lqr`). The
states it needs are what an autopilot reports (:meth:`state_from_nav`): airspeed from the
ground velocity (no wind), the course from its direction, beta = chi - psi,
gamma = asin(-v_d / V), alpha = theta - gamma, h = -down.

The altitude is one for the whole flight (section 5.1.1 flies the formation in a plane): the
pipeline holds the altitude the aircraft has at its first step (the mission's: the aircraft
starts trimmed at ``altitude_m``; with a real autopilot, where uvpilot took over, as
ArduPlane's GUIDED holds its altitude), through routes, loiters and formation flight alike.

An aircraft cannot stop: where a boat keeps station (a held route end, a GUIDED target, a
waypoint's ``loiter_s``), after the last waypoint (about it) and after ``stop()`` (about where
it is), it circles the point clockwise at ``loiter_radius_m`` and the speed of the leg it came on (the course command
turns it onto the circle: chi_d = bearing from the centre + 90 deg + atan((d - R) / R)). A
point held is reached within ``loiter_radius_m`` when its waypoint gives no acceptance radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.control.fixedwing_lqr import (DEFAULT_FIXEDWING_LAW, FIXEDWING_LAWS, FixedWingLaw, FwLqrParams,
                                           make_fixedwing_law)
from uvpilot.guidance.follower import PathFollower, StationParams
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.guidance.turn_rate_heading import TurnRateHeading
from uvpilot.models.fixedwing import N_TRACKED_STATES, FixedWingParams
from uvpilot.models.signals import NavState
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.schema import DEFAULT_GUIDANCE
from uvpilot.vehicles.fault_report import Estimate, FaultReport
from uvpilot.vehicles.kind import PipelineOutput

__all__ = ["FixedWingGncParams", "FixedWingGncOutput", "FixedWingGncPipeline", "state_from_nav", "fault_report"]


@dataclass(frozen=True)
class FixedWingGncParams:
    airframe: FixedWingParams
    guidance: GuidanceParams = DEFAULT_GUIDANCE
    law: str = DEFAULT_FIXEDWING_LAW
    loiter_radius_m: float = 4000.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.loiter_radius_m) and self.loiter_radius_m > 0):
            raise ValueError(f"loiter_radius_m must be a finite number > 0, got {self.loiter_radius_m!r}")


@dataclass(frozen=True)
class FixedWingGncOutput(PipelineOutput):
    """A step's decision (:class:`PipelineOutput`; ``command`` a :class:`SurfaceCommand`) with the
    inner loop's reference [v_d m/s, chi_d rad, h_d m] and its demand in rad."""

    speed_cmd_mps: float
    course_cmd_rad: float
    u_rad: np.ndarray
    altitude_cmd_m: float = math.nan
    tau_u_n: float = math.nan  # a boat's, kept so logs and the daemon read every output
    tau_r_nm: float = math.nan


def state_from_nav(nav: NavState, trim_speed_mps: float) -> np.ndarray:
    """The ten tracked states (the nine of (232) and h) from what an autopilot reports (module docstring)."""
    v = math.sqrt(nav.vn_mps ** 2 + nav.ve_mps ** 2 + nav.vd_mps ** 2)
    chi = math.atan2(nav.ve_mps, nav.vn_mps)
    gamma = math.asin(max(-1.0, min(1.0, -nav.vd_mps / v))) if v > 0 else 0.0
    x = np.zeros(N_TRACKED_STATES)
    x[:] = (v - trim_speed_mps, nav.pitch_rad - gamma, nav.pitch_rate_rad_s, nav.pitch_rad,
            wrap_pi(chi - nav.yaw_rad), nav.roll_rate_rad_s, nav.yaw_rate_rad_s, nav.roll_rad, nav.yaw_rad,
            -nav.down_m)
    return x


def fault_report(params: FixedWingGncParams) -> FaultReport:
    """The direct adaptive laws' input deficiency du = u - u_ad of (249), rad, per surface in the law's
    input order (elevator, throttle, aileron, rudder): the share of the adaptive demand the surfaces'
    limits (238) did not give, which drives the failure compensation; fw-lqr estimates nothing. No
    detection is made on it (it is not a fault estimate: docs/mavlink.md "Fault telemetry")."""
    if not params.law.startswith("fw-mrac"):
        return FaultReport()
    return FaultReport([Estimate(f"du_{i}", f"FW_DU_{s}") for i, s in enumerate(("ELE", "THR", "AIL", "RUD"))])


class FixedWingGncPipeline:
    """LOS waypoint guidance and an inner law by name (see the module docstring)."""

    def __init__(self, params: FixedWingGncParams) -> None:
        self.params = params
        # a point held is reached within the loiter radius (unless the waypoint gives its own)
        self.follower = PathFollower(params.guidance, StationParams(radius_m=params.loiter_radius_m))
        self._cruise_mps = params.airframe.trim_speed_mps  # the speed flown where the route gives none
        if params.law not in FIXEDWING_LAWS:  # an unknown name fails here, not in flight
            raise ValueError(f"unknown fixed-wing law {params.law!r}; expected one of {', '.join(FIXEDWING_LAWS)}")
        self.law: FixedWingLaw | None = None  # designed for the period of the first step (and again if it changes)
        self._law_dt_s = math.nan
        self._route: Route | None = None
        self._finished = False
        self._loiter_ne: np.ndarray | None = None
        self._speed_override_mps: float | None = None
        self._last = SurfaceCommand.neutral()
        self._follow: TurnRateHeading | None = None
        self._altitude_m: float | None = None  # held from the first step (module docstring)
        self.faults = fault_report(params)

    @property
    def active(self) -> bool:
        return (self._follow is not None or (self._route is not None and not self._finished)
                or self._loiter_ne is not None)

    @property
    def following(self) -> bool:
        """Whether the pipeline flies a formation's speed and turn-rate references rather than a route."""
        return self._follow is not None

    def start_follow(self, nav: NavState) -> None:
        """Fly speed and turn-rate references from now (:meth:`follow`), from the present course."""
        self._route = None
        self._finished = False
        self._loiter_ne = None
        # the course reference runs at most as far ahead of the course as the inner loop's error clip
        self._follow = TurnRateHeading(leash_rad=FwLqrParams().course_error_limit_rad)
        self._follow.reset(math.atan2(nav.ve_mps, nav.vn_mps))

    def follow(self, nav: NavState, dt_s: float, speed_mps: float, turn_rate_rad_s: float) -> FixedWingGncOutput:
        """One step on a formation's references: the course loop tracks the integrated turn rate (a course
        rate: (229)'s psi is the direction of flight), the speed loop the speed, within the speed band."""
        if self._follow is None:
            raise RuntimeError("follow() needs start_follow() first")
        a = self.params.airframe
        if not nav.is_finite():
            return FixedWingGncOutput(self._last, None, False, {"nav_valid": 0.0}, speed_cmd_mps=math.nan,
                                      course_cmd_rad=math.nan, u_rad=self._last.to_rad(a.input_limits))
        course = self._follow.step(dt_s, math.atan2(nav.ve_mps, nav.vn_mps), turn_rate_rad_s)
        speed = min(max(speed_mps, a.speed_min_mps), a.speed_max_mps)
        return self._fly(nav, dt_s, speed, course, None)

    @property
    def route(self) -> Route | None:
        return self._route

    def start(self, route: Route, nav: NavState) -> None:
        self._route = route
        self._follow = None
        self._finished = False
        self._loiter_ne = None
        self._speed_override_mps = None
        self.follower.reset(route, np.array([nav.north_m, nav.east_m]))

    def stop(self) -> None:
        """Leave the route: circle where the aircraft is from the next step."""
        self._route = None
        self._follow = None
        self._loiter_ne = np.array([math.nan, math.nan])  # centred at the next step's position

    def resume_controllers(self) -> None:
        """After a gap in the loop: the integrals start again from zero."""
        if self.law is not None:
            self.law.reset()
        self.faults.reset()

    def fault_estimates(self) -> dict[str, float]:
        """The law's estimates after the last step, by telemetry name (:func:`fault_report`)."""
        return self.faults.values()

    def _law_for(self, dt_s: float) -> FixedWingLaw:
        if self.law is None or dt_s != self._law_dt_s:
            self.law = make_fixedwing_law(self.params.law, self.params.airframe, dt_s)
            self._law_dt_s = dt_s
        return self.law

    def set_speed(self, speed_mps: float | None) -> None:
        """Fly at ``speed_mps`` from now (None: the route's speeds), clamped to the airframe's speed band."""
        if speed_mps is not None and not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"speed_mps must be a finite number > 0 m/s or None, got {speed_mps!r}")
        a = self.params.airframe
        self._speed_override_mps = None if speed_mps is None else min(max(speed_mps, a.speed_min_mps),
                                                                       a.speed_max_mps)

    @property
    def speed_override_mps(self) -> float | None:
        """The speed set by :meth:`set_speed` (clamped), m/s; None: the route's."""
        return self._speed_override_mps

    def _loiter_course(self, pos: np.ndarray, centre: np.ndarray) -> float:
        d_ne = pos - centre
        d = float(np.hypot(*d_ne))
        r = self.params.loiter_radius_m
        return wrap_pi(math.atan2(d_ne[1], d_ne[0]) + 0.5 * math.pi + math.atan((d - r) / r))

    def step(self, nav: NavState, dt_s: float) -> FixedWingGncOutput:
        a = self.params.airframe
        if not nav.is_finite():
            return FixedWingGncOutput(self._last, None, False, {"nav_valid": 0.0}, speed_cmd_mps=math.nan,
                                      course_cmd_rad=math.nan, u_rad=self._last.to_rad(a.input_limits))
        pos = np.array([nav.north_m, nav.east_m])
        g = None
        if self._route is not None and not self._finished:
            g = self.follower.step(nav.t_s, dt_s, pos, np.array([nav.vn_mps, nav.ve_mps]),
                                   math.atan2(nav.ve_mps, nav.vn_mps))
            if g.keeping_station:  # circle the point held (a boat would coast there), at the leg's speed
                j = min(max(g.target_index, 0), len(self._route) - 1)
                self._loiter_ne = np.array(self._route.waypoints_ne[j], dtype=float)
                self._cruise_mps = self._route.speeds_mps[j]
            else:
                self._loiter_ne = None
                self._cruise_mps = g.speed_cmd_mps
                if g.finished:  # as ArduPlane, circle the last waypoint
                    self._finished = True
                    self._loiter_ne = np.array(self._route.waypoints_ne[-1], dtype=float)
        if self._loiter_ne is not None and not np.isfinite(self._loiter_ne).all():
            self._loiter_ne = pos.copy()  # stop(): about where the aircraft is now
        if self._loiter_ne is not None:
            course = self._loiter_course(pos, self._loiter_ne)
        elif g is not None:
            course = g.heading_cmd_rad
        else:  # never started: hold the course flown
            course = math.atan2(nav.ve_mps, nav.vn_mps)
        speed = self._cruise_mps
        if self._speed_override_mps is not None:
            speed = self._speed_override_mps
        speed = min(max(speed, a.speed_min_mps), a.speed_max_mps)
        return self._fly(nav, dt_s, speed, course, g)

    def _fly(self, nav: NavState, dt_s: float, speed_mps: float, course_rad: float, g: object) -> FixedWingGncOutput:
        """The inner loop on [v_d, chi_d] for the next ``dt_s``."""
        a = self.params.airframe
        x = state_from_nav(nav, a.trim_speed_mps)
        if self._altitude_m is None:
            self._altitude_m = float(x[-1])
        reference = np.array([speed_mps - a.trim_speed_mps, course_rad, self._altitude_m])
        u, ldiag = self._law_for(dt_s).step(dt_s, x, reference)
        cmd = SurfaceCommand.from_rad(u, a.input_limits).wire_rounded()
        self._last = cmd
        self.faults.step(dt_s, ldiag)
        diag = {"nav_valid": 1.0, **ldiag}
        return FixedWingGncOutput(cmd, g, True, diag, speed_cmd_mps=speed_mps, course_cmd_rad=course_rad, u_rad=u,
                                  altitude_cmd_m=self._altitude_m)
