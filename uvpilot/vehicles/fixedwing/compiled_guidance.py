"""The fixed-wing's path follower on the compiled kernels: :class:`CompiledPathFollower`.

It has :class:`uvpilot.guidance.follower.PathFollower`'s interface as the fixed-wing pipeline uses it
(``reset``, ``step``, ``retune``, ``path``, ``params``) and its numbers: a route with a leg is packed
when it begins and each step is one call of :func:`uvpilot.kernels.fw_guidance.guidance_step` (the
USV's compiled follower: projection, switching, station keeping, the LOS law). The reference follower
inside keeps the parameters and flies what is not compiled: a route with no leg (every waypoint on
the start), and a guidance law or path kind without a twin (:func:`compiled_guidance_refusal`). Each
step's output is a :class:`CompiledGuidance`: the fields the pipeline and the trace read every step
are attributes, the whole :class:`GuidanceOutput` is built only when another field is read.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.guidance.follower import GuidanceOutput, PathFollower, StationParams
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.guidance.switching import along_track_distance
from uvpilot.kernels import follower_layout as kf
from uvpilot.kernels import los_layout as klos
from uvpilot.kernels.path_layout import PackedRoute
from uvpilot.vehicles.fixedwing.compiled_kernels import fixedwing_kernels

__all__ = ["CompiledGuidance", "CompiledPathFollower", "compiled_guidance_refusal"]

log = logging.getLogger(__name__)


def compiled_guidance_refusal(params: GuidanceParams) -> str | None:
    """Why ``params`` cannot be followed on the compiled follower, or None when it can."""
    if params.law not in klos.LAW_CODES:
        return f"guidance law {params.law} has no compiled twin"
    if params.path not in ("straight", "hermite"):
        return f"path {params.path} has no compiled twin"
    return None


class CompiledGuidance:
    """One compiled guidance step, read as a :class:`GuidanceOutput` is (the rest built when first read)."""

    __slots__ = ("heading_cmd_rad", "xtrack_m", "target_index", "reached", "finished", "speed_cmd_mps",
                 "keeping_station", "_values", "_law", "_status", "_full")

    def __init__(self, values: list[float], reached: tuple[int, ...], law: int, status: int) -> None:
        self.heading_cmd_rad = values[kf.G_PSI_D]
        self.xtrack_m = values[kf.G_EPS]
        self.target_index = int(values[kf.G_TARGET])
        self.reached = reached
        self.keeping_station = status != kf.FOLLOWING
        self.finished = self.keeping_station and values[kf.G_ST_FINISHED] != 0.0
        self.speed_cmd_mps = values[kf.G_SPEED_CMD]
        self._values = values
        self._law = law
        self._status = status
        self._full: GuidanceOutput | None = None

    def full(self) -> GuidanceOutput:
        """The step as a :class:`GuidanceOutput` (what ``PathFollower.step`` returns)."""
        if self._full is None:
            o = self._values
            if self.keeping_station:  # PathFollower._station_step's output
                self._full = GuidanceOutput(
                    heading_cmd_rad=o[kf.G_PSI_D], xtrack_m=0.0, path_angle_rad=o[kf.G_GAMMA], lookahead_m=0.0,
                    sideslip_est_rad=0.0, target_index=self.target_index, reached=self.reached,
                    finished=self.finished, speed_cmd_mps=o[kf.G_SPEED_CMD], wp_dist_m=o[kf.G_WP_DIST],
                    along_track_remaining_m=o[kf.G_REMAINING], curvature_per_m=0.0,
                    diag={"station_point": o[kf.G_ST_POINT], "station_radius_m": o[kf.G_ST_RADIUS],
                          "loiter_left_s": o[kf.G_ST_LEFT]},
                    keeping_station=True, thrust_off=self._status == kf.COASTING)
            else:
                diag = {"piece": o[kf.G_PIECE], "rho": o[kf.G_RHO], "eps_dot_mps": o[kf.G_EPS_DOT],
                        "speed_used_mps": o[kf.G_SPEED_USED], "heading_error_rad": o[kf.G_HEADING_ERROR]}
                law_o = kf.G_LAW
                diag["psi_rel_rad"] = o[law_o + klos.D_PSI_REL]
                if self._law == klos.ILOS:
                    diag.update(y_int_s=o[law_o + klos.D_Y_INT], integral_offset_m=o[law_o + klos.D_INTEGRAL_OFFSET])
                elif self._law == klos.ALOS:
                    diag.update(beta_hat_rad=o[law_o + klos.D_BETA_HAT], eps_hat_m=o[law_o + klos.D_EPS_HAT],
                                eps_tilde_m=o[law_o + klos.D_EPS_TILDE], alpha_m=o[law_o + klos.D_ALPHA],
                                omega_m=o[law_o + klos.D_OMEGA], projection_active=o[law_o + klos.D_PROJECTED])
                self._full = GuidanceOutput(
                    heading_cmd_rad=o[kf.G_PSI_D], xtrack_m=o[kf.G_EPS], path_angle_rad=o[kf.G_GAMMA],
                    lookahead_m=o[kf.G_DELTA], sideslip_est_rad=o[kf.G_BETA], target_index=self.target_index,
                    reached=self.reached, finished=False, speed_cmd_mps=o[kf.G_SPEED_CMD], wp_dist_m=o[kf.G_WP_DIST],
                    along_track_remaining_m=o[kf.G_REMAINING], curvature_per_m=o[kf.G_CURVATURE], diag=diag)
        return self._full

    def __getattr__(self, name: str) -> Any:  # only for the fields that are not attributes
        return getattr(self.full(), name)


class CompiledPathFollower:
    """:class:`PathFollower`'s interface and numbers on the compiled follower (see the module docstring)."""

    def __init__(self, params: GuidanceParams, station: StationParams = StationParams(), kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.fixedwing.compiled_kernels.fixedwing_kernels`)."""
        self._k = fixedwing_kernels() if kernels is None else kernels
        self._reference = PathFollower(params, station)
        self._refusal = compiled_guidance_refusal(params)
        self._route: PackedRoute | None = None
        self._state = np.zeros(kf.N_STATE)
        self._law_s = klos.law_state()
        self._out = np.zeros(kf.N_OUT)
        self._reached = np.zeros(1)
        self._pending: tuple[int, ...] = ()
        self._finished = False
        self._pack_params()

    def _pack_params(self) -> None:
        if self._refusal is None:
            self._params = kf.follower_params(self._reference.params, self._reference.station)
            self._law = self._params[1]

    @property
    def params(self) -> GuidanceParams:
        return self._reference.params

    @property
    def station(self) -> StationParams:
        return self._reference.station

    @property
    def path(self) -> Any:
        return self._reference.path

    @property
    def law(self) -> Any:
        """The reference's LOS law object: its ``params`` are the ones packed (its state is the kernels')."""
        return self._reference.law

    @property
    def lookahead(self) -> Any:
        """The reference's lookahead object: its ``params`` are the ones packed (it is memoryless)."""
        return self._reference.lookahead

    @property
    def finished(self) -> bool:
        return self._reference.finished if self._route is None else self._finished

    def retune(self, params: GuidanceParams) -> None:
        """New numbers for the same law, lookahead and switching kinds; every state kept (:meth:`PathFollower.retune`)."""
        self._reference.retune(params)
        self._pack_params()

    def reset(self, route: Route, start_ne: np.ndarray) -> None:
        """Begin ``route`` from ``start_ne``: packed for the kernels when it has a leg and the law compiles."""
        self._reference.reset(route, start_ne)
        self._finished = False
        if self._refusal is not None or self._reference.path is None:
            why = self._refusal or "the route has no leg (every waypoint on the start)"
            log.info("fixed-wing guidance on the reference follower: %s", why)
            self._route = None
            return
        r = self._route = PackedRoute(route, self._reference)
        self._reached = np.zeros(len(r.route_of_point) + 1)
        self._pending = r.pending
        kf.start_route(self._state, r.start_station)
        self._k.law_reset(self._params[2], self._law_s)

    def kernel_route(self) -> tuple[PackedRoute, tuple, np.ndarray, np.ndarray] | None:
        """What a whole-run kernel steps in place of :meth:`step`: (the packed route, the packed parameters
        (station, law code, law, lookahead, switching, minimum speed), the follower state, the law state),
        the states advanced in place; None when the route is flown on the reference or is finished."""
        if self._route is None or self._finished:
            return None
        return self._route, self._params, self._state, self._law_s

    def take_pending(self) -> tuple[int, ...]:
        """The route indices reached before the first step (waypoints on the start), which :meth:`step`
        reports with its next output; the caller that steps in its place takes them."""
        pending, self._pending = self._pending, ()
        return pending

    def kernel_finished(self) -> None:
        """A whole-run kernel passed the last point: later steps give the finished output, as :meth:`step`'s do."""
        self._finished = True

    def step(self, t_s: float, dt_s: float, pos_ne: np.ndarray, vel_ne: np.ndarray,
             heading_rad: float) -> GuidanceOutput | CompiledGuidance:
        """One step (:meth:`PathFollower.step`); the compiled kernel takes the heading as the velocity's
        direction, which is what the fixed-wing pipeline passes."""
        r = self._route
        if r is None:
            return self._reference.step(t_s, dt_s, pos_ne, vel_ne, heading_rad)
        if not (math.isfinite(dt_s) and dt_s >= 0.0):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        north_m, east_m = float(pos_ne[0]), float(pos_ne[1])
        reached = self._pending
        self._pending = ()
        if self._finished:
            return self._finished_output(north_m, east_m, reached)
        station_p, law, law_p, look_p, switch_p, min_speed = self._params
        status = self._k.guidance_step(r.kind, *r.path_arrays, *r.tables, station_p, law, law_p, look_p, switch_p,
                                       min_speed, self._state, self._law_s, t_s, dt_s, north_m, east_m,
                                       float(vel_ne[0]), float(vel_ne[1]), self._out, self._reached)
        values = self._out.tolist()
        n_reached = int(values[kf.G_N_REACHED])
        if n_reached:
            for j in self._reached[:n_reached].tolist():
                reached += r.route_of_point[int(j)]
        if status == kf.FINISHED:
            self._finished = True
            return self._finished_output(north_m, east_m, reached)
        return CompiledGuidance(values, reached, law, status)

    def _finished_output(self, north_m: float, east_m: float, reached: tuple[int, ...]) -> GuidanceOutput:
        """``PathFollower._finished_output``: after the last waypoint, the path angle at the end of the last piece."""
        r = self._route
        assert r is not None
        path, route = r.path, r.route
        pos = np.array([north_m, east_m])
        k = path.n_pieces - 1
        rho = path.project(k, pos, 1.0)
        gamma_end = wrap_pi(path.gamma(k, 1.0))
        target = len(route) - 1
        pts = r.pts
        wp = pts[-1]
        a, b = pts[k], pts[k + 1]
        remaining = math.hypot(b[0] - a[0], b[1] - a[1]) - along_track_distance(pos, a, b)
        return GuidanceOutput(
            heading_cmd_rad=gamma_end, xtrack_m=path.cross_track(k, pos, rho), path_angle_rad=gamma_end,
            lookahead_m=self._reference.lookahead.step(0.0, 0.0), sideslip_est_rad=0.0, target_index=target,
            reached=reached, finished=True, speed_cmd_mps=route.speeds_mps[target],
            wp_dist_m=math.hypot(pos[0] - wp[0], pos[1] - wp[1]), along_track_remaining_m=remaining,
            curvature_per_m=path.curvature(k, 1.0), diag={"piece": float(k), "rho": rho})
