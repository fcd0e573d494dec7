"""Position reference for a quadrotor: a carrot moving along a 3-D route (the outer loop).

The inner controllers (:class:`uvpilot.control.quad_baseline.QuadBaseline` and its
siblings) track a reference ``[x, y, z, psi]``. This module turns a route of
north/east/up points into that reference over time:

- The route starts where the vehicle is. Leg ``i`` runs from the end of leg
  ``i - 1`` (the start position for the first) to point ``i``.
- A take-off point climbs vertically above where the vehicle is to its altitude
  (at ``vertical_speed_mps``); a return-to-launch point flies to the launch
  north/east at the altitude of the point before it.
- The carrot moves along the leg at the leg speed, but never further than
  ``lookahead_m`` (3-D) from the vehicle: with ``w = x - a`` the vehicle relative
  to the leg start, ``p = u . w`` its projection on the leg direction ``u`` and
  ``h^2 = |w|^2 - p^2`` its squared distance from the line, the carrot at arc
  length ``s`` is within the lookahead while ``s <= p + sqrt(L^2 - h^2)``. The
  carrot never moves back; when the vehicle is more than ``L`` from the line the
  carrot waits. A saturated or faulty vehicle is therefore never handed a step
  larger than ``L``.
- A point is reached when the carrot has arrived at it and the vehicle is within
  the acceptance radius (3-D distance). With a hover time the carrot stays there
  until the vehicle has spent that long inside the radius (time outside does not
  count), then the next leg begins.
- A land point descends vertically where the vehicle is at ``vertical_speed_mps``
  to ``land_target_m`` below the ground (so the vehicle meets the ground at a finite,
  small speed rather than approaching it for ever); it is reached once the vehicle
  has been within the acceptance radius horizontally and at most ``landed_altitude_m``
  high for ``landed_s`` (time outside does not count; the SITL's ground contact holds
  it at 0, and the wait rides out measurement noise near the ground).
- After the last point the carrot stays there (a quadrotor keeps hovering; it
  cannot stop its thrust in the air).

The heading reference is the yaw the vehicle had when the route started.
Pure: time comes in as ``dt_s``; positions are NED north/east with ``up = -down``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.guidance.follower import GuidanceOutput
from uvpilot.guidance.route import Route

__all__ = ["POINT_KINDS", "QuadReferenceParams", "QuadRoute", "QuadGuidance", "QuadReference", "CarrotState"]

#: what a route point is: a take-off (climb where the vehicle is), a waypoint, a return to launch
POINT_KINDS = ("takeoff", "waypoint", "rtl", "land")
_MIN_LEG_M = 1e-9


@dataclass(frozen=True)
class QuadReferenceParams:
    """Outer-loop settings.

    Parameters
    ----------
    lookahead_m:
        The most the carrot leads the vehicle (3-D distance), m.
    acceptance_radius_m:
        Default acceptance radius of a point (3-D), m.
    vertical_speed_mps:
        Climb speed of a take-off leg, m/s.
    max_speed_mps:
        The highest leg speed a ground station may command (DO_CHANGE_SPEED), m/s.
    land_target_m:
        How far below the ground the carrot of a landing goes, m.
    landed_altitude_m, landed_s:
        A landing is done after ``landed_s`` at or below ``landed_altitude_m``, m and s.
    """

    lookahead_m: float = 2.0
    acceptance_radius_m: float = 0.5
    vertical_speed_mps: float = 0.5
    max_speed_mps: float = 3.0
    land_target_m: float = 0.1
    landed_altitude_m: float = 0.03
    landed_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("lookahead_m", "acceptance_radius_m", "vertical_speed_mps", "max_speed_mps",
                     "land_target_m", "landed_altitude_m", "landed_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")


@dataclass(frozen=True, eq=False)
class QuadRoute:
    """The points a quadrotor flies, in local NED about home with altitude up.

    ``points_neu`` (N, 3) north, east, up in m. A ``takeoff`` point's north/east,
    a ``rtl`` point's up and all of a ``land`` point are NaN: they are resolved
    when the route starts (see :meth:`resolve`). ``speeds_mps[i]`` is the speed of the leg ending at point i
    (a take-off leg climbs at the reference's ``vertical_speed_mps`` instead),
    ``acceptance_radii_m[i]`` its radius (None: the default), ``mission_seq[i]``
    its MAVLink item seq, ``hover_s[i]`` how long to hover there (empty: none).
    ``hold_at_end`` is True when the route ends with a return to launch.
    """

    points_neu: np.ndarray
    kinds: tuple[str, ...]
    speeds_mps: tuple[float, ...]
    acceptance_radii_m: tuple[float | None, ...]
    mission_seq: tuple[int, ...]
    hover_s: tuple[float, ...] = ()
    hold_at_end: bool = False

    def __post_init__(self) -> None:
        pts = np.array(self.points_neu, dtype=float, ndmin=2)
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1:
            raise ValueError(f"points_neu must have shape (N, 3) with N >= 1, got {pts.shape}")
        n = pts.shape[0]
        for name in ("kinds", "speeds_mps", "acceptance_radii_m", "mission_seq"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"{name} needs one entry per point ({n})")
        if self.hover_s and len(self.hover_s) != n:
            raise ValueError("hover_s needs one entry per point (or none)")
        for i, kind in enumerate(self.kinds):
            if kind not in POINT_KINDS:
                raise ValueError(f"point {i}: kind must be one of {POINT_KINDS}, got {kind!r}")
            finite = np.isfinite(pts[i])
            want = {"takeoff": (False, False, True), "waypoint": (True, True, True), "rtl": (True, True, False),
                    "land": (False, False, False)}[kind]
            if tuple(bool(f) for f in finite) != want:
                raise ValueError(f"point {i} ({kind}): expected finite north/east/up {want}, got {pts[i]}")
        if not all(math.isfinite(v) and v > 0 for v in self.speeds_mps):
            raise ValueError("every leg speed must be a finite number > 0 m/s")
        if not all(r is None or (math.isfinite(r) and r > 0) for r in self.acceptance_radii_m):
            raise ValueError("every acceptance radius must be None or a finite number > 0 m")
        if not all(math.isfinite(t) and t >= 0 for t in self.hover_s):
            raise ValueError("every hover time must be a finite number >= 0 s")
        pts.setflags(write=False)
        object.__setattr__(self, "points_neu", pts)

    def __len__(self) -> int:
        return int(self.points_neu.shape[0])

    def hover_at(self, i: int) -> float:
        return self.hover_s[i] if self.hover_s else 0.0

    @property
    def lands(self) -> bool:
        """True when the route ends with a landing."""
        return self.kinds[-1] == "land"

    def resolve(self, start_neu: np.ndarray, land_up_m: float = 0.0) -> np.ndarray:
        """The points with take-off and landing north/east, return-to-launch altitude and the landing's
        altitude (``land_up_m``) filled in, from ``start_neu``."""
        out = np.array(self.points_neu, dtype=float)
        prev = np.asarray(start_neu, dtype=float)
        for i, kind in enumerate(self.kinds):
            if kind == "land":
                out[i] = (prev[0], prev[1], land_up_m)
            elif kind == "takeoff":
                out[i, 0:2] = prev[0:2]
            elif kind == "rtl":
                out[i, 2] = prev[2]
            prev = out[i]
        return out

    @staticmethod
    def from_route(route: Route, up_m: float) -> "QuadRoute":
        """A 2-D route (a GUIDED target, a return to launch) flown at altitude ``up_m``."""
        n = len(route)
        pts = np.column_stack((route.waypoints_ne, np.full(n, float(up_m))))
        return QuadRoute(pts, ("waypoint",) * n, route.speeds_mps, route.acceptance_radii_m, route.mission_seq,
                         tuple(route.loiter_at(i) for i in range(n)) if route.loiter_s else (), route.hold_at_end)

    @staticmethod
    def hold(position_neu: np.ndarray, speed_mps: float = 1.0) -> "QuadRoute":
        """A route of one point: hover at ``position_neu``."""
        return QuadRoute(np.asarray(position_neu, dtype=float).reshape(1, 3), ("waypoint",), (speed_mps,), (None,),
                         (0,))


@dataclass(frozen=True)
class QuadGuidance:
    """One outer-loop step: the reference for the inner controller and the guidance signals.

    ``reference_neu`` is the carrot (north, east, up, m); ``yaw_rad`` the heading
    reference (NED, from north clockwise); ``vertical_error_m`` the vehicle's up
    minus the leg's at the vehicle's projection on it.
    """

    reference_neu: np.ndarray
    yaw_rad: float
    vertical_error_m: float
    guidance: GuidanceOutput


@dataclass(frozen=True)
class CarrotState:
    """What a :class:`QuadReference` carries from step to step along its route: the index of the point flown
    to, the carrot's distance ``s`` along the leg from ``leg_start_neu``, whether the point was reached
    (``arrived``) and for how long it has been held (``hover_clock_s``), whether the route is finished, the
    carrot and the heading held."""

    target: int
    s_m: float
    arrived: bool
    hover_clock_s: float
    finished: bool
    leg_start_neu: np.ndarray
    carrot_neu: np.ndarray
    yaw_rad: float


class QuadReference:
    """The carrot of the module docstring; ``reset(route, position, yaw)`` then ``step`` per period."""

    def __init__(self, params: QuadReferenceParams = QuadReferenceParams()) -> None:
        self.params = params
        self._route: QuadRoute | None = None
        self._speed_override: float | None = None

    @property
    def speed_override_mps(self) -> float | None:
        return self._speed_override

    def set_speed(self, speed_mps: float | None) -> None:
        """Fly every leg but a take-off at ``speed_mps`` from now on (None: the route's speeds)."""
        if speed_mps is not None and not (math.isfinite(speed_mps) and speed_mps > 0):
            raise ValueError(f"speed_mps must be a finite number > 0 or None, got {speed_mps!r}")
        self._speed_override = speed_mps

    @property
    def route(self) -> QuadRoute | None:
        return self._route

    @property
    def points_neu(self) -> np.ndarray:
        """The resolved points of the route being flown."""
        return self._points.copy()

    @property
    def carrot_neu(self) -> np.ndarray:
        return self._carrot.copy()

    def state(self) -> CarrotState:
        """Where the carrot is along the route (copies); only after :meth:`reset`."""
        return CarrotState(target=self._target, s_m=self._s, arrived=self._arrived, hover_clock_s=self._hover_clock,
                           finished=self._finished, leg_start_neu=self._leg_start.copy(),
                           carrot_neu=self._carrot.copy(), yaw_rad=self._yaw)

    def restore(self, state: CarrotState) -> None:
        """Carry on along the route being flown from ``state`` (a compiled twin's, or one :meth:`state` returned)."""
        if self._route is None or not 0 <= state.target < len(self._route):
            raise ValueError(f"no route point {state.target} to restore the carrot to")
        self._target, self._s = int(state.target), float(state.s_m)
        self._arrived, self._finished = bool(state.arrived), bool(state.finished)
        self._hover_clock = float(state.hover_clock_s)
        self._leg_start = np.array(state.leg_start_neu, dtype=float)
        self._carrot = np.array(state.carrot_neu, dtype=float)
        self._yaw = float(state.yaw_rad)

    def reset(self, route: QuadRoute, position_neu: np.ndarray, yaw_rad: float = 0.0) -> None:
        """Fly ``route`` from ``position_neu``; hold heading ``yaw_rad``."""
        x = np.asarray(position_neu, dtype=float)
        if x.shape != (3,) or not np.isfinite(x).all():
            raise ValueError(f"position_neu must be a finite (3,) vector, got {position_neu!r}")
        self._route = route
        self._points = route.resolve(x, -self.params.land_target_m)
        self._yaw = float(yaw_rad)
        self._target = 0
        self._leg_start = x.copy()
        self._s = 0.0
        self._arrived = False
        self._hover_clock = 0.0
        self._finished = False
        self._carrot = x.copy()

    def _radius(self, i: int) -> float:
        assert self._route is not None
        r = self._route.acceptance_radii_m[i]
        return self.params.acceptance_radius_m if r is None else float(r)

    def _speed(self, i: int) -> float:
        assert self._route is not None
        if self._route.kinds[i] in ("takeoff", "land"):
            return self.params.vertical_speed_mps
        return self._route.speeds_mps[i] if self._speed_override is None else self._speed_override

    def lead_limited_s(self, a: np.ndarray, u: np.ndarray, s: float, s_new: float, x: np.ndarray) -> float:
        """The carrot's next arc length: the largest s' in [s, s_new] within the lookahead of ``x``, else s."""
        w = x - a
        p = float(u @ w)
        h2 = max(0.0, float(w @ w) - p * p)
        lead2 = self.params.lookahead_m ** 2
        if h2 > lead2:
            return s  # the vehicle is off the line by more than the lookahead: wait for it
        s_max = p + math.sqrt(lead2 - h2)
        if s_max <= s:
            return s
        return min(s_new, s_max)

    def step(self, dt_s: float, position_neu: np.ndarray) -> QuadGuidance:
        """Advance the carrot one period; ``position_neu`` is the vehicle's north, east, up now."""
        if self._route is None:
            raise RuntimeError("QuadReference.step before reset")
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        x = np.asarray(position_neu, dtype=float)
        route = self._route
        n = len(route)
        reached: list[int] = []
        i = self._target
        b = self._points[i]
        a = self._leg_start
        leg = b - a
        length = float(np.linalg.norm(leg))
        u = leg / length if length > _MIN_LEG_M else np.zeros(3)
        if not self._finished and self._s < length:
            self._s = self.lead_limited_s(a, u, self._s, min(length, self._s + self._speed(i) * dt_s), x)
            if length - self._s < 1e-12:
                self._s = length
        self._carrot = b.copy() if self._s >= length else a + u * self._s
        if not self._finished and self._s >= length and route.kinds[i] == "land":
            if (math.hypot(float(x[0] - b[0]), float(x[1] - b[1])) <= self._radius(i)
                    and float(x[2]) <= self.params.landed_altitude_m):
                self._hover_clock += dt_s
            if self._hover_clock >= self.params.landed_s - 1e-9:
                self._arrived = self._finished = True
                reached.append(i)
        elif not self._finished and self._s >= length:
            inside = float(np.linalg.norm(x - b)) <= self._radius(i)
            if not self._arrived and inside:
                self._arrived = True
                reached.append(i)
            elif self._arrived and inside:
                self._hover_clock += dt_s
            if self._arrived and self._hover_clock >= route.hover_at(i) - 1e-9:
                if i + 1 >= n:
                    self._finished = True
                else:
                    self._target = i + 1
                    self._leg_start = b.copy()
                    self._s = 0.0
                    self._arrived = False
                    self._hover_clock = 0.0
        return self._output(x, tuple(reached))

    def _output(self, x: np.ndarray, reached: tuple[int, ...]) -> QuadGuidance:
        """Guidance signals about the leg being flown now (the next one when a point was just left)."""
        i = self._target
        b = self._points[i]
        a = self._leg_start
        length = float(np.linalg.norm(b - a))
        u = (b - a) / length if length > _MIN_LEG_M else np.zeros(3)
        w = x - a
        proj = min(length, max(0.0, float(u @ w))) if length > _MIN_LEG_M else 0.0
        closest = a + u * proj
        d = x - closest
        horiz = math.hypot(float(u[0]), float(u[1]))
        if horiz > 1e-9:
            chi = math.atan2(float(u[1]), float(u[0]))
            xtrack = -math.sin(chi) * float(w[0]) + math.cos(chi) * float(w[1])  # (15), > 0 right of the leg
        else:
            chi = 0.0
            xtrack = math.hypot(float(d[0]), float(d[1]))  # a vertical leg: distance from the line
        hovering = self._finished or (self._arrived and self._s >= length)
        lead = float(np.linalg.norm(self._carrot - x))
        g = GuidanceOutput(
            heading_cmd_rad=self._yaw, xtrack_m=xtrack, path_angle_rad=chi, lookahead_m=lead,
            sideslip_est_rad=0.0, target_index=i, reached=reached, finished=self._finished,
            speed_cmd_mps=0.0 if hovering else self._speed(i), wp_dist_m=float(np.linalg.norm(x - b)),
            along_track_remaining_m=length - float(u @ w) if length > _MIN_LEG_M else float(b[2] - x[2]),
            curvature_per_m=0.0, diag={"carrot_s_m": self._s, "leg_length_m": length,
                                       "hover_clock_s": self._hover_clock},
            keeping_station=hovering, thrust_off=False,
        )
        return QuadGuidance(self._carrot.copy(), self._yaw, float(d[2]), g)
