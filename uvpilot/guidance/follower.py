"""Path following: a path, a LOS law, a lookahead law and waypoint switching, composed.

The first leg starts where the vehicle is at mission start, as ArduPilot and
PX4 do; the path then runs through the route's waypoints. Each step projects
the vehicle on the current piece, switches legs by (37)-(39) or the circle of
acceptance, and asks the LOS law for the heading (25)/(34).

Keeping station. A boat cannot hover, so "loiter" at a waypoint (and the hold
after a return-to-launch or a GUIDED target) is a dead band about the point of
radius R (the waypoint's acceptance radius, else ``StationParams.radius_m``):
inside it the thrust is neutral and the vessel coasts and drifts; once it drifts
out beyond R it steers straight at the point at ``approach_speed_mps`` until it is
within ``inner_fraction * R``, then coasts again. The waypoint counts as reached
(and its loiter clock starts) when the vessel is first within R.

References
----------
Thesis sections 2.4.1 and 3.1, equations (14)-(39).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.guidance.lookahead import Lookahead, make_lookahead
from uvpilot.guidance.los import GuidanceLaw, make_law
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.path import MIN_PIECE_LENGTH_M, Path, make_path
from uvpilot.guidance.route import Route
from uvpilot.guidance.switching import along_track_distance, should_switch

__all__ = ["FollowerLayout", "GuidanceOutput", "PathFollower", "StationParams"]


@dataclass(frozen=True)
class StationParams:
    """Station keeping about a point (see the module docstring).

    Parameters
    ----------
    radius_m:
        Dead-band radius R where the waypoint gives none, m.
    approach_speed_mps:
        Speed commanded back towards the point from outside R, m/s.
    inner_fraction:
        An approach ends inside ``inner_fraction * R`` (hysteresis, so the
        vessel is not re-engaged at every wave on the boundary).
    """

    radius_m: float = 3.0
    approach_speed_mps: float = 0.5
    inner_fraction: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise ValueError(f"radius_m must be > 0 m, got {self.radius_m!r}")
        if not (math.isfinite(self.approach_speed_mps) and self.approach_speed_mps > 0):
            raise ValueError(f"approach_speed_mps must be > 0 m/s, got {self.approach_speed_mps!r}")
        if not 0.0 < self.inner_fraction <= 1.0:
            raise ValueError(f"inner_fraction must be in (0, 1], got {self.inner_fraction!r}")


@dataclass
class _Station:
    """Station being kept at path point ``point``; ``duration_s`` is inf for a hold."""

    point: int
    duration_s: float
    arrived_t_s: float | None = None
    coasting: bool = False


@dataclass(frozen=True)
class GuidanceOutput:
    """One guidance step's result.

    Attributes
    ----------
    heading_cmd_rad:
        Desired heading psi_d, rad in [-pi, pi), from north clockwise.
    xtrack_m:
        Cross-track error (15), m, > 0 right (starboard) of the path.
    path_angle_rad:
        Path-tangential angle gamma (14) at the projection point, rad.
    lookahead_m:
        Lookahead distance Delta_d used, m.
    sideslip_est_rad:
        The law's sideslip estimate beta_hat (alos), else 0.0, rad.
    target_index:
        Index in the route of the waypoint being flown to.
    reached:
        Route indices reached during this step, in order.
    finished:
        True once the last waypoint is reached; stays True.
    speed_cmd_mps:
        ``route.speeds_mps[target_index]``, m/s.
    wp_dist_m:
        Straight-line distance to the target waypoint, m.
    along_track_remaining_m:
        R_B - R_k of (37) on the current leg, m (negative past its end).
    curvature_per_m:
        Signed path curvature at the projection point, 1/m (> 0 turning to starboard).
    diag:
        Small mapping of floats: piece index, rho, eps rate, speed used and the law's own.
    keeping_station:
        True while loitering at a waypoint or holding at the end of the route.
    thrust_off:
        True inside the station dead band: the command is neutral thrust.
    """

    heading_cmd_rad: float
    xtrack_m: float
    path_angle_rad: float
    lookahead_m: float
    sideslip_est_rad: float
    target_index: int
    reached: tuple[int, ...]
    finished: bool
    speed_cmd_mps: float
    wp_dist_m: float
    along_track_remaining_m: float
    curvature_per_m: float
    diag: dict[str, float]
    keeping_station: bool = False
    thrust_off: bool = False


@dataclass(frozen=True)
class FollowerLayout:
    """A route as the follower lays it out (:meth:`PathFollower.layout`).

    ``points_ne`` are the path points (the start first), ``route_of_point[j]`` the route indices
    point j stands for, ``radius_of_point[j]`` its acceptance radius (None: the switching's),
    ``station_need[j]`` how long station is kept there once reached (s; 0: passed, inf: held),
    ``station_radius[j]`` the dead band's radius there, ``keeps_station`` whether any point has a
    loiter or a hold, ``start_station`` the time station is kept on the start point from the first
    step (0: none), ``pending`` the indices reached on the first step (those on the start point).
    """

    points_ne: np.ndarray
    route_of_point: tuple[tuple[int, ...], ...]
    radius_of_point: tuple[float | None, ...]
    station_need: tuple[float, ...]
    station_radius: tuple[float, ...]
    keeps_station: bool
    start_station: float
    pending: tuple[int, ...]


def _as_vec(name: str, v: np.ndarray) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (2,) or not np.isfinite(a).all():
        raise ValueError(f"{name} must be a finite (2,) north/east vector, got {v!r}")
    return a


class PathFollower:
    """Follows a route with the path, law, lookahead and switching ``params`` name.

    Parameters
    ----------
    params:
        Guidance parameters; ``params.path`` picks the path kind, ``params.law``
        the LOS law, ``params.lookahead`` the lookahead law and
        ``params.switching`` the switching criterion.
    station:
        Station keeping at loiter waypoints and at a held route end.

    Notes
    -----
    Switching always uses the straight segment between consecutive path points
    (R_B of (38)), for the Hermite path too. Consecutive route waypoints closer
    than ``MIN_PIECE_LENGTH_M`` share one path point and are reached together.
    """

    def __init__(self, params: GuidanceParams, station: StationParams = StationParams()) -> None:
        self.params = params
        self.station = station
        self._station: _Station | None = None
        self.law: GuidanceLaw = make_law(params)
        self.lookahead: Lookahead = make_lookahead(params.lookahead)
        self._route: Route | None = None
        self._path: Path | None = None
        self._points = np.zeros((0, 2))
        self._route_of_point: list[tuple[int, ...]] = []
        self._piece = 0
        self._rho = 0.0
        self._finished = False
        self._pending: tuple[int, ...] = ()

    def retune(self, params: GuidanceParams) -> None:
        """New numbers for the same law, lookahead kind and switching kind, between two steps; every
        state (the law's estimates and integral, the leg being flown) is kept."""
        self.params = params
        self.law.params = getattr(params, params.law)  # type: ignore[attr-defined]
        self.lookahead.params = params.lookahead  # type: ignore[attr-defined]

    @property
    def path(self) -> Path | None:
        """The path being followed (None before ``reset`` or for a route with no leg)."""
        return self._path

    @property
    def finished(self) -> bool:
        return self._finished

    def reset(self, route: Route, start_ne: np.ndarray) -> None:
        """Begin ``route`` from ``start_ne`` (the vehicle's position at mission start, m)."""
        start = _as_vec("start_ne", start_ne)
        for i, r in enumerate(route.acceptance_radii_m):
            if r is not None and not (math.isfinite(r) and r > 0):
                raise ValueError(f"route.acceptance_radii_m[{i}] must be None or > 0 m, got {r!r}")
        points: list[np.ndarray] = [start]
        owners: list[list[int]] = [[]]
        for i, wp in enumerate(route.waypoints_ne):
            if math.hypot(*(wp - points[-1])) <= MIN_PIECE_LENGTH_M:
                if len(points) == 1 and not owners[0]:
                    # a start on the first waypoint: the route's point is the path's
                    points[0] = np.array(wp, dtype=float)
                owners[-1].append(i)
            else:
                points.append(np.array(wp, dtype=float))
                owners.append([i])
        self._route = route
        self._points = np.array(points)
        self._route_of_point = [tuple(o) for o in owners]
        # waypoints on the start point are reached on the first step
        self._pending = self._route_of_point[0]
        self._path = make_path(self.params.path, self._points) if len(points) >= 2 else None
        self._piece = 0
        self._rho = 0.0
        self._finished = self._path is None
        self._station = None
        need = self._station_need(0)
        if need > 0 and (self._path is None or self._loiter_of(0) > 0):
            # a loiter or hold on the start point: reached there, on the first step
            self._station = _Station(0, need)
            self._pending = ()
            self._finished = False
        self.law.reset()
        self.lookahead.reset()

    def layout(self) -> FollowerLayout:
        """The route begun by :meth:`reset` as a compiled twin reads it (:mod:`uvpilot.kernels.follower`)."""
        if self._route is None:
            raise RuntimeError("PathFollower.layout called before reset(route, start_ne)")
        n = len(self._points)
        need = tuple(self._station_need(j) for j in range(n))
        return FollowerLayout(
            points_ne=self._points.copy(),
            route_of_point=tuple(self._route_of_point),
            radius_of_point=tuple(self._radius_for_point(j) for j in range(n)),
            station_need=need,
            station_radius=tuple(self._station_radius(j) for j in range(n)),
            keeps_station=any(v > 0 for v in need) or self._station is not None,
            start_station=0.0 if self._station is None else self._station.duration_s,
            pending=self._pending,
        )

    def _loiter_of(self, j: int) -> float:
        assert self._route is not None
        return max((self._route.loiter_at(i) for i in self._route_of_point[j]), default=0.0)

    def _station_need(self, j: int) -> float:
        """How long to keep station at path point j once reached, s (inf: hold; 0: pass)."""
        assert self._route is not None
        if j == len(self._points) - 1 and self._route.hold_at_end:
            return math.inf
        return self._loiter_of(j)

    def _station_radius(self, j: int) -> float:
        r = self._radius_for_point(j)
        return self.station.radius_m if r is None else r

    def _radius_for_point(self, j: int) -> float | None:
        """The acceptance radius of the last route waypoint on path point j, if it has one."""
        assert self._route is not None
        radii = [self._route.acceptance_radii_m[i] for i in self._route_of_point[j]]
        given = [r for r in radii if r is not None]
        return given[-1] if given else None

    def _target_route_index(self) -> int:
        assert self._route is not None
        if self._path is None:
            return len(self._route) - 1
        return self._route_of_point[self._piece + 1][0]

    def step(
        self, t_s: float, dt_s: float, pos_ne: np.ndarray, vel_ne: np.ndarray, heading_rad: float
    ) -> GuidanceOutput:
        """One guidance step at time ``t_s`` after ``dt_s`` s, from ground position and velocity.

        Parameters
        ----------
        t_s, dt_s:
            Time of this sample and time since the previous one, s.
        pos_ne:
            Position (north, east), m.
        vel_ne:
            Velocity over ground (north, east), m/s.
        heading_rad:
            Heading, rad (used for diagnostics and when the route has no leg).
        """
        if self._route is None:
            raise RuntimeError("PathFollower.step called before reset(route, start_ne)")
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        pos = _as_vec("pos_ne", pos_ne)
        vel = _as_vec("vel_ne", vel_ne)
        reached = list(self._pending)
        self._pending = ()
        if self._station is not None:
            return self._station_step(t_s, dt_s, pos, vel, heading_rad, reached)
        if self._path is None:
            return self._no_path_output(pos, heading_rad, tuple(reached))
        if self._finished:
            return self._finished_output(pos, tuple(reached))
        return self._follow(t_s, dt_s, pos, vel, heading_rad, reached)

    def _follow(self, t_s: float, dt_s: float, pos: np.ndarray, vel: np.ndarray, heading_rad: float,
                reached: list[int]) -> GuidanceOutput:
        """Path following on the current piece (the step with no station being kept)."""
        assert self._path is not None
        path = self._path
        rho = path.project(self._piece, pos, self._rho)
        eps_before = path.cross_track(self._piece, pos, rho)
        switched = False
        while True:
            j = self._piece + 1
            passed = should_switch(self.params.switching, pos, self._points[self._piece], self._points[j],
                                   self._radius_for_point(j))
            need = self._station_need(j)
            if need > 0:
                inside = math.hypot(*(pos - self._points[j])) <= self._station_radius(j)
                if inside or passed:
                    # a loiter point counts as reached only inside its radius: go and keep station there
                    self._station = _Station(j, need)
                    return self._station_step(t_s, dt_s, pos, vel, heading_rad, reached)
                break
            if not passed:
                break
            reached.extend(self._route_of_point[j])
            if self._piece + 1 == path.n_pieces:
                self._finished = True
                return self._finished_output(pos, tuple(reached))
            self._piece += 1
            # the projection restarts at the beginning of the new piece
            rho = path.project(self._piece, pos, 0.0)
            switched = True
        self._rho = rho
        k = self._piece
        eps = path.cross_track(k, pos, rho)
        if switched:
            self.law.shift_path(eps - eps_before)
        gamma = path.gamma(k, rho)
        # (19): rate of (15) at the projection point
        eps_dot = -vel[0] * math.sin(gamma) + vel[1] * math.cos(gamma)
        speed = max(math.hypot(vel[0], vel[1]), self.params.min_speed_mps)
        delta = self.lookahead.step(eps, eps_dot)
        psi_d, law_diag = self.law.step(t_s, dt_s, eps, speed, delta, gamma)
        target = self._target_route_index()
        assert self._route is not None
        wp = self._points[k + 1]
        diag = {
            "piece": float(k),
            "rho": rho,
            "eps_dot_mps": eps_dot,
            "speed_used_mps": speed,
            "heading_error_rad": wrap_pi(psi_d - heading_rad),
            **law_diag,
        }
        return GuidanceOutput(
            heading_cmd_rad=psi_d,
            xtrack_m=eps,
            path_angle_rad=wrap_pi(gamma),
            lookahead_m=delta,
            sideslip_est_rad=float(law_diag.get("beta_hat_rad", 0.0)),
            target_index=target,
            reached=tuple(reached),
            finished=False,
            speed_cmd_mps=self._route.speeds_mps[target],
            wp_dist_m=math.hypot(pos[0] - wp[0], pos[1] - wp[1]),
            along_track_remaining_m=self._remaining(pos, k),
            curvature_per_m=path.curvature(k, rho),
            diag=diag,
        )

    def _station_step(self, t_s: float, dt_s: float, pos: np.ndarray, vel: np.ndarray, heading_rad: float,
                      reached: list[int]) -> GuidanceOutput:
        """Keep station at the current station point; leave it when its loiter time is over."""
        st = self._station
        assert st is not None and self._route is not None
        point = self._points[st.point]
        radius = self._station_radius(st.point)
        d = math.hypot(point[0] - pos[0], point[1] - pos[1])
        if st.arrived_t_s is None and d <= radius:
            st.arrived_t_s = t_s
            st.coasting = True
            reached.extend(self._route_of_point[st.point])
        if st.arrived_t_s is not None and t_s - st.arrived_t_s >= st.duration_s:
            self._station = None
            if st.point == len(self._points) - 1:
                self._finished = True
                if self._path is None:
                    return self._no_path_output(pos, heading_rad, tuple(reached))
                return self._finished_output(pos, tuple(reached))
            self._piece = st.point
            self._rho = 0.0
            self.law.reset()  # a fresh leg from the station point
            self.lookahead.reset()
            return self._follow(t_s, dt_s, pos, vel, heading_rad, reached)
        if st.coasting and d > radius:
            st.coasting = False
        elif not st.coasting and d <= self.station.inner_fraction * radius:
            st.coasting = True
        target = self._route_of_point[st.point][-1]
        last = st.point == len(self._points) - 1
        finished = last and st.arrived_t_s is not None and math.isinf(st.duration_s)
        if finished:
            self._finished = True
        heading = wrap_pi(heading_rad) if st.coasting else math.atan2(point[1] - pos[1], point[0] - pos[0])
        speed = 0.0 if st.coasting else min(self.station.approach_speed_mps, self._route.speeds_mps[target])
        left = math.inf if st.arrived_t_s is None else st.duration_s - (t_s - st.arrived_t_s)
        return GuidanceOutput(
            heading_cmd_rad=heading,
            xtrack_m=0.0,
            path_angle_rad=heading,
            lookahead_m=0.0,
            sideslip_est_rad=0.0,
            target_index=target,
            reached=tuple(reached),
            finished=finished,
            speed_cmd_mps=speed,
            wp_dist_m=d,
            along_track_remaining_m=d,
            curvature_per_m=0.0,
            diag={"station_point": float(st.point), "station_radius_m": radius, "loiter_left_s": left},
            keeping_station=True,
            thrust_off=st.coasting,
        )

    def _remaining(self, pos: np.ndarray, k: int) -> float:
        a, b = self._points[k], self._points[k + 1]
        return math.hypot(b[0] - a[0], b[1] - a[1]) - along_track_distance(pos, a, b)

    def _finished_output(self, pos: np.ndarray, reached: tuple[int, ...]) -> GuidanceOutput:
        """After the last waypoint: hold the path angle at the end of the last piece."""
        assert self._path is not None and self._route is not None
        path = self._path
        k = path.n_pieces - 1
        rho = path.project(k, pos, 1.0)
        gamma_end = wrap_pi(path.gamma(k, 1.0))
        target = len(self._route) - 1
        wp = self._points[-1]
        return GuidanceOutput(
            heading_cmd_rad=gamma_end,
            xtrack_m=path.cross_track(k, pos, rho),
            path_angle_rad=gamma_end,
            lookahead_m=self.lookahead.step(0.0, 0.0),
            sideslip_est_rad=0.0,
            target_index=target,
            reached=reached,
            finished=True,
            speed_cmd_mps=self._route.speeds_mps[target],
            wp_dist_m=math.hypot(pos[0] - wp[0], pos[1] - wp[1]),
            along_track_remaining_m=self._remaining(pos, k),
            curvature_per_m=path.curvature(k, 1.0),
            diag={"piece": float(k), "rho": rho},
        )

    def _no_path_output(self, pos: np.ndarray, heading_rad: float, reached: tuple[int, ...]) -> GuidanceOutput:
        """Every waypoint lies on the start: done at once, holding the current heading."""
        assert self._route is not None
        target = len(self._route) - 1
        wp = self._route.waypoints_ne[-1]
        heading = wrap_pi(heading_rad)
        return GuidanceOutput(
            heading_cmd_rad=heading,
            xtrack_m=0.0,
            path_angle_rad=heading,
            lookahead_m=self.lookahead.step(0.0, 0.0),
            sideslip_est_rad=0.0,
            target_index=target,
            reached=reached,
            finished=True,
            speed_cmd_mps=self._route.speeds_mps[target],
            wp_dist_m=math.hypot(pos[0] - wp[0], pos[1] - wp[1]),
            along_track_remaining_m=0.0,
            curvature_per_m=0.0,
            diag={},
        )
