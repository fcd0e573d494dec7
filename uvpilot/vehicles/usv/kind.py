"""The unmanned surface vehicle (USV): thesis chapter 3 and 4.3-4.4, as a :class:`VehicleKind`.

Its parameters are a vessel file, its pipeline :class:`uvpilot.vehicles.usv.pipeline.GncPipeline` (LOS
guidance, a tracking controller by name, allocation), its plant
:class:`uvpilot.vehicles.usv.plant.SimulatedUsv`, its modes ArduPilot Rover's. A boat cannot land:
its failsafes cut the thrust when the autopilot or the navigation is lost (it drifts to a
stop) and hold at a fence.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.vehicles.los_route_kind import LosRouteKind
from uvpilot.wording import counted
from uvpilot.vehicles.failsafe_actions import Action
from uvpilot.vehicles.usv.failsafe_defaults import USV_FAILSAFE_DEFAULTS
from uvpilot.vehicles.modes import ROVER_MODES
from uvpilot.vehicles.engine import engine_of

__all__ = ["UsvKind", "USV"]


class UsvKind(LosRouteKind):
    name = "usv"
    mav_type = mavlink2.MAV_TYPE_SURFACE_BOAT
    modes = ROVER_MODES
    failsafe_defaults = USV_FAILSAFE_DEFAULTS
    can_land = False
    hovers_in_hold = False
    has_altitude = False
    default_rate_hz = 50.0
    can_follow = True
    param_groups = ("los-guidance", "boat-control")  # uvpilot.param_table.GROUPS

    def __repr__(self) -> str:
        return "UsvKind()"

    def retune(self, pipeline: Any, settings: Any) -> None:
        """The running pipeline takes ``settings``' guidance and loop numbers (uvpilot.param_table)."""
        pipeline.retune(settings.guidance, settings.control)

    def failsafe_action(self, action: Action, on_ground: bool) -> Action:
        return action  # a boat's actions are safe wherever it is

    def read_mission(self, root: Any, source: str, base_dir: Path | None) -> Any:
        from uvpilot.vehicles.usv.schema import read_usv_mission

        return read_usv_mission(root, source, base_dir, self)

    def read_config(self, root: Any, source: str, base: Path | None) -> Any:
        from uvpilot.vehicles.usv.schema import read_usv_config

        return read_usv_config(root, source, base, self)

    def load_params(self, name_or_path: str) -> Any:
        from uvpilot.loading.catalogue import load_vessel

        return load_vessel(name_or_path)

    def params_name(self, settings: Any) -> str:
        return settings.vessel

    def pipeline(self, params: Any, settings: Any, cache_dir: str | Path | None = None) -> Any:
        """The compiled pipeline where it flies ``settings``' laws, else the reference (the log says why).

        The engine is a configuration's ``loop.engine`` or a mission's ``sim.engine`` (default compiled).
        """
        from uvpilot.vehicles.usv.compiled_pipeline import make_usv_pipeline
        from uvpilot.vehicles.usv.pipeline import GncParams

        return make_usv_pipeline(GncParams(vessel=params, guidance=settings.guidance, control=settings.control),
                                 engine_of(settings))

    def pipeline_awaiting_design(self, params: Any, settings: Any) -> tuple[Any, str] | None:
        """``settings``' pipeline flying the LOS heading cascade until :meth:`adopt_design` (its estimates
        NaN meanwhile), and that law's name; None when the law is the cascade (it designs nothing)."""
        from uvpilot.control.tracking import LosHeadingController
        from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline

        if settings.control.law == "los-heading":
            return None
        fallback = LosHeadingController(params, settings.control)
        gnc = GncPipeline(GncParams(vessel=params, guidance=settings.guidance, control=settings.control), fallback)
        return gnc, "los-heading"

    def adopt_design(self, pipeline: Any, params: Any, settings: Any) -> str:
        """The designed law of ``settings`` (its design now cached) flies ``pipeline`` from the next step; its name.

        It starts as at a route start, from the present state (the FTC laws' target models at the plant,
        e(0) = 0, their estimates at zero). It is not faded in: the FTC estimators take the command they
        computed as the one applied (the 4.3 target model (161)), so a blend with the old law's demand
        would read to them as an actuator fault; a command step is what every route start has.
        """
        from uvpilot.control.tracking import make_controller

        law = make_controller(params, settings.control)
        law.reset()
        pipeline.controller = law
        return str(settings.control.law)

    def plant(self, params: Any, sim: Any) -> Any:
        """:class:`CompiledUsv` where it simulates ``sim`` and ``sim.engine`` asks for it, else :class:`SimulatedUsv`."""
        from uvpilot.vehicles.usv.compiled_plant import make_usv_plant

        return make_usv_plant(params, sim)

    def fleet_batch(self, pipelines: Any, plants: Any, slots: Any, capacity: int) -> tuple[Any, dict[int, str]]:
        """The boats of a world that one compiled call per period can step together
        (:class:`uvpilot.vehicles.usv.fleet_batch.UsvFleetBatch`: compiled route-flying pipelines on
        compiled plants), or None when there is none, and why each other boat cannot join (by its
        slot). A boat never crashes (:meth:`crashed`), so a batch has nothing of that to report."""
        from uvpilot.vehicles.usv.fleet_batch import UsvFleetBatch, batch_refusal

        take, refused = [], {}
        for pipe, plant, slot in zip(pipelines, plants, slots, strict=True):
            reason = batch_refusal(pipe, plant)
            if reason is None:
                take.append((pipe, plant, slot))
            else:
                refused[slot] = reason
        if not take:
            return None, refused
        pipes, boats, places = zip(*take)
        return UsvFleetBatch(pipes, boats, places, capacity), refused

    def max_speed_mps(self, params: Any, settings: Any) -> float:
        """Top speed over still water: full surge thrust against the linear damping, tau_u = d11 u."""
        return params.propulsion.actuator.bounds[1] / params.d11

    def speed_band_mps(self, params: Any, settings: Any) -> tuple[float, float]:
        return 0.0, self.max_speed_mps(params, settings)

    def follow_limits(self, params: Any, settings: Any) -> Any:
        """A formation may ask for any speed up to the top speed and the heading loop's largest yaw rate;
        the heading loop's bandwidth is its designed natural frequency."""
        from uvpilot.formation.member import VehicleLimits

        h = settings.control.heading
        return VehicleLimits(0.0, self.max_speed_mps(params, settings), h.max_yaw_rate_rad_s, h.omega_n_rad_s)

    def actuator_failed(self, params: Any, out: Any, failsafe: Any) -> bool:
        from uvpilot.fdd.steering_authority import steering_authority_lost

        st = params.steering
        return steering_authority_lost(out.diag, st.moment_per_unit * st.actuator.limit,
                                       failsafe.actuator_min_effectiveness, failsafe.actuator_max_fault_fraction)

    def trace_columns(self) -> tuple[tuple[str, str], ...]:
        from uvpilot.sitl.trace import TRACE_COLUMNS

        return TRACE_COLUMNS

    def trace_row(self, plant: Any, out: Any) -> dict[str, float]:
        from uvpilot.sitl.trace import decision_columns

        return {**plant.truth().columns(), **decision_columns(out.command, out.guidance, out.tau_r_nm)}

    def crashed(self, plant: Any) -> bool:
        return False

    def summarise(self, trace: Any, plant: Any, *, completed: bool, reached: int, total: int,
                  wall_time_s: float) -> Any:
        from uvpilot.sitl.summary import summarise

        return summarise(trace, completed=completed, reached=reached, total=total, dt_s=plant.dt_s,
                         wall_time_s=wall_time_s)

    def describe_run(self, source: str, summary: Any) -> str:
        s = summary
        return (f"{source}: {'completed' if s.completed else 'NOT completed'}: "
                f"{s.waypoints_reached}/{s.waypoints_total} waypoints in {s.sim_time_s:.1f} s simulated "
                f"({s.wall_time_s:.2f} s wall, x{s.real_time_factor:.0f} real time); "
                f"cross-track RMS {s.xtrack_rms_m:.3f} m, max {s.xtrack_max_m:.3f} m; "
                f"rudder saturated {s.rudder_saturated_s:.1f} s; final sideslip estimate "
                f"{s.sideslip_est_final_rad:.4f} rad")

    def describe_mission(self, source: str, mission: Any) -> str:
        m = mission
        return (f"{source}: ok: {self.name} {m.vessel}, {counted(len(m.waypoints), 'waypoint')} ({m.frame} frame), "
                f"{m.guidance.law} on a {m.guidance.path} path at {m.speed_mps:g} m/s"
                + (f", sim {m.sim.duration_s:g} s" if m.sim else ""))

    def plot_run(self, trace: Any, mission: Any, out_png: str | Path) -> Path:
        from uvpilot.plotting import plot_run, sample_path

        route = mission.route()
        start = (mission.sim.start.north_m, mission.sim.start.east_m) if mission.sim is not None else None
        path = sample_path(mission.guidance.path, route.waypoints_ne, start)
        return plot_run(trace, out_png, path_ne=path, waypoints_ne=route.waypoints_ne,
                        title=f"{Path(mission.source).name}: {mission.guidance.law}")



USV = UsvKind()
