"""The fixed-wing UAV (thesis chapter 5): a :class:`VehicleKind`.

Its parameters are a fixed-wing airframe file (the linear model (232) about its trim), its
pipeline :class:`uvpilot.vehicles.fixedwing.pipeline.FixedWingGncPipeline` (LOS waypoint
guidance and an inner law by name), its plant
:class:`uvpilot.vehicles.fixedwing.plant.SimulatedFixedWing`, its modes ArduPlane's. An
aircraft never stops its thrust in the air and cannot land here: a lost autopilot link or
stale navigation has it loiter, a fence, a low battery or an actuator beyond compensation
sends it home (where it loiters), and a lost ground station lets the mission fly on
(ArduPlane's GCS failsafe is off by default).
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.vehicles.los_route_kind import LosRouteKind
from uvpilot.wording import counted
from uvpilot.vehicles.failsafe_actions import Action, Cause
from uvpilot.vehicles.modes import Mode, ModeTable
from uvpilot.vehicles.engine import engine_of

__all__ = ["FixedWingKind", "FIXEDWING", "PLANE_MODES"]

#: ArduPlane (ArduPlane/mode.h): MANUAL 0, AUTO 10, RTL 11, LOITER 12, GUIDED 15; it has no FOLLOW, which is
#: asked for in PX4's form (AUTO.FOLLOW_TARGET) and shown as GUIDED (uvpilot.vehicles.modes)
PLANE_MODES = ModeTable({Mode.MANUAL: 0, Mode.AUTO: 10, Mode.RTL: 11, Mode.HOLD: 12, Mode.GUIDED: 15},
                        px4_only={Mode.FOLLOW: 15})


class FixedWingKind(LosRouteKind):
    name = "fixedwing"
    mav_type = mavlink2.MAV_TYPE_FIXED_WING
    modes = PLANE_MODES
    failsafe_defaults = MappingProxyType({
        Cause.GCS_LOST: Action.CONTINUE,  # ArduPlane's FS_GCS_ENABL is 0 by default: a mission flies on
        Cause.AUTOPILOT_LOST: Action.HOLD,
        Cause.NAV_STALE: Action.HOLD,
        Cause.GEOFENCE: Action.RETURN,
        Cause.BATTERY_LOW: Action.RETURN,
        Cause.ACTUATOR_FAULT: Action.RETURN,
    })
    can_land = False
    hovers_in_hold = True  # HOLD is flown (a loiter), never thrust off
    has_altitude = True
    default_rate_hz = 50.0
    # It flies formation references (pipeline.follow) at the altitude it holds (the inner laws track h)
    can_follow = True
    param_groups = ("los-guidance",)  # uvpilot.param_table.GROUPS; its inner law's weights are an LQR design

    def __repr__(self) -> str:
        return "FixedWingKind()"

    def retune(self, pipeline: Any, settings: Any) -> None:
        """The running path follower takes ``settings.guidance``' numbers (uvpilot.param_table)."""
        pipeline.follower.retune(settings.guidance)

    def failsafe_action(self, action: Action, on_ground: bool) -> Action:
        """STOP_THRUST (or LAND) in the air is HOLD, a loiter: an aircraft without thrust glides down."""
        if action in (Action.STOP_THRUST, Action.LAND) and not on_ground:
            return Action.HOLD
        if action == Action.LAND:
            return Action.STOP_THRUST
        return action

    def read_mission(self, root: Any, source: str, base_dir: Path | None) -> Any:
        from uvpilot.vehicles.fixedwing.schema import read_fixedwing_mission

        return read_fixedwing_mission(root, source, base_dir, self)

    def read_config(self, root: Any, source: str, base: Path | None) -> Any:
        from uvpilot.vehicles.fixedwing.schema import read_fixedwing_config

        return read_fixedwing_config(root, source, base, self)

    def mission_yaml(self, mission: Any) -> list[str]:
        """The lines of ``mission`` as YAML (:func:`uvpilot.mission_formats.yaml_writer.dump_yaml` asks for them)."""
        from uvpilot.vehicles.fixedwing.mission_yaml import fixedwing_mission_yaml

        return fixedwing_mission_yaml(mission)

    def load_params(self, name_or_path: str) -> Any:
        from uvpilot.loading.catalogue import load_fixedwing_airframe

        return load_fixedwing_airframe(name_or_path)

    def params_name(self, settings: Any) -> str:
        return settings.airframe

    def pipeline(self, params: Any, settings: Any, cache_dir: str | Path | None = None) -> Any:
        """The compiled pipeline where it flies ``settings``' inner law, else the reference (the log says why).

        The engine is a configuration's ``loop.engine`` or a mission's ``sim.engine`` (default compiled).
        """
        from uvpilot.vehicles.fixedwing.compiled_pipeline import make_fixedwing_pipeline
        from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams

        return make_fixedwing_pipeline(FixedWingGncParams(params, settings.guidance, settings.kind_settings.law),
                                       engine_of(settings))

    def pipeline_awaiting_design(self, params: Any, settings: Any) -> tuple[Any, str] | None:
        return None  # the fixed-wing laws solve no LMI: a start solves before it flies

    def adopt_design(self, pipeline: Any, params: Any, settings: Any) -> str:
        # pipeline_awaiting_design is None: nothing of a fixed-wing waits for a design to hand over to
        raise ValueError("a fixed-wing flies no LMI-designed law: none of its pipelines awaits a design")

    def plant(self, params: Any, sim: Any) -> Any:
        """:class:`CompiledFixedWing` where it simulates ``sim`` and ``sim.engine`` asks for it, else the reference."""
        from uvpilot.vehicles.fixedwing.compiled_plant import make_fixedwing_plant

        return make_fixedwing_plant(params, sim)

    def follow_limits(self, params: Any, settings: Any) -> Any:
        """The speed band of the linear model; the turn rate of a coordinated turn at the bank the inner
        loop's weights allow (30 deg), g tan(phi) / V; and as the heading loop's bandwidth the slowest
        closed-loop pole of fw-lqr (the course and speed loops are no faster than it)."""
        import math

        import numpy as np

        from uvpilot.control.fixedwing_lqr import FwLqrParams, FwLqrServo
        from uvpilot.formation.member import VehicleLimits

        bank_rad = FwLqrParams().state_max[7]
        dt_s = 1.0 / self.default_rate_hz
        z = FwLqrServo(params, dt_s).closed_loop_eigenvalues().astype(complex)
        slowest = float(np.min(np.abs(np.log(z) / dt_s)))
        return VehicleLimits(params.speed_min_mps, params.speed_max_mps,
                             params.gravity_mps2 * math.tan(bank_rad) / params.trim_speed_mps, slowest)

    def max_speed_mps(self, params: Any, settings: Any) -> float:
        """The top of the airframe's speed band (where its linear model is used)."""
        return params.speed_max_mps

    def speed_band_mps(self, params: Any, settings: Any) -> tuple[float, float]:
        """The airframe's band (where its linear model holds): WP_SPEED below it would stall the model."""
        return params.speed_min_mps, params.speed_max_mps

    def actuator_failed(self, params: Any, out: Any, failsafe: Any) -> bool:
        """fw-lqr estimates no faults: no evidence (the adaptive law of 5.2.2 will report it)."""
        return False

    def trace_columns(self) -> tuple[tuple[str, str], ...]:
        from uvpilot.vehicles.fixedwing.run_summary import FIXEDWING_TRACE_COLUMNS

        return FIXEDWING_TRACE_COLUMNS

    def trace_row(self, plant: Any, out: Any) -> dict[str, float]:
        from uvpilot.vehicles.fixedwing.run_summary import decision_columns

        return {**plant.truth().columns(), **decision_columns(out)}

    def crashed(self, plant: Any) -> bool:
        return bool(plant.crashed())

    def summarise(self, trace: Any, plant: Any, *, completed: bool, reached: int, total: int,
                  wall_time_s: float) -> Any:
        from uvpilot.vehicles.fixedwing.run_summary import summarise_fixedwing

        return summarise_fixedwing(trace, completed=completed, reached=reached, total=total, dt_s=plant.dt_s,
                                   wall_time_s=wall_time_s, altitude_m=plant.sim.altitude_m,
                                   crash_t_s=plant.crash_t_s, failure=plant.failure)

    def describe_run(self, source: str, summary: Any) -> str:
        s = summary
        # a formation's leader given a motion flies no route: no waypoints and no cross-track error to tell
        route = (f"{s.waypoints_reached}/{s.waypoints_total} waypoints in " if s.waypoints_total else "no route, ")
        xtrack = (f"cross-track RMS {s.xtrack_rms_m:.1f} m, max {s.xtrack_max_m:.1f} m; "
                  if s.waypoints_total else "")
        return (f"{source}: {'completed' if s.completed else 'NOT completed'}"
                + (f" ({s.failure})" if s.failure else "") + ": "
                f"{route}{s.sim_time_s:.1f} s simulated "
                f"({s.wall_time_s:.2f} s wall, x{s.real_time_factor:.0f} real time); {xtrack}"
                f"bank max {s.bank_max_deg:.1f} deg; altitude error max {s.altitude_error_max_m:.2f} m; "
                f"surfaces saturated {s.surface_saturated_s:.1f} s")

    def describe_mission(self, source: str, mission: Any) -> str:
        m = mission
        return (f"{source}: ok: {self.name} {m.airframe}, {counted(len(m.waypoints), 'waypoint')} ({m.frame} frame) at "
                f"{m.kind_settings.altitude_m:g} m, {m.guidance.law} guidance, {m.kind_settings.law} at "
                f"{m.speed_mps:g} m/s" + (f", sim {m.sim.duration_s:g} s" if m.sim else ""))

    def plot_run(self, trace: Any, mission: Any, out_png: str | Path) -> Path:
        from uvpilot.vehicles.fixedwing.plot import plot_fixedwing_run

        return plot_fixedwing_run(trace, out_png, waypoints_ne=mission.route().waypoints_ne,
                                  title=f"{Path(mission.source).name}: {mission.kind_settings.law}")



FIXEDWING = FixedWingKind()
