"""The quadrotor (the UQH of thesis 4.1): a :class:`VehicleKind`.

Its parameters are an airframe file, its pipeline :class:`uvpilot.vehicles.quadrotor.pipeline.QuadGncPipeline`
(a carrot reference and an inner controller by name), its plant
:class:`uvpilot.vehicles.quadrotor.plant.SimulatedQuadrotor`, its modes ArduCopter's. A quadrotor
never cuts its thrust in the air: it lands where it is when it cannot be flown safely
(links, navigation, motors), hovers at a fence and in HOLD, and flies home to land on a
low battery, as ArduCopter does.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.wording import counted
from uvpilot.vehicles.failsafe_actions import Action, Cause
from uvpilot.vehicles.modes import Mode, ModeTable
from uvpilot.vehicles.engine import engine_of

__all__ = ["QuadrotorKind", "QUADROTOR"]

#: ArduCopter: STABILIZE 0, AUTO 3, GUIDED 4, LOITER 5, RTL 6, LAND 9
COPTER_MODES = ModeTable({Mode.MANUAL: 0, Mode.AUTO: 3, Mode.GUIDED: 4, Mode.HOLD: 5, Mode.RTL: 6, Mode.LAND: 9})


class QuadrotorKind:
    name = "quadrotor"
    mav_type = mavlink2.MAV_TYPE_QUADROTOR
    modes = COPTER_MODES
    failsafe_defaults = MappingProxyType({
        Cause.GCS_LOST: Action.CONTINUE,
        Cause.AUTOPILOT_LOST: Action.LAND,
        Cause.NAV_STALE: Action.LAND,
        Cause.GEOFENCE: Action.HOLD,
        Cause.BATTERY_LOW: Action.RETURN,
        Cause.ACTUATOR_FAULT: Action.LAND,
    })
    can_land = True
    hovers_in_hold = True
    has_altitude = True
    default_rate_hz = 100.0
    can_follow = False  # its carrot outer loop takes positions, not speed and turn-rate references
    param_groups = ("quad-guidance",)  # uvpilot.param_table.GROUPS

    def retune(self, pipeline: Any, settings: Any) -> None:
        """The running carrot reference takes ``settings.reference`` (read at every step; uvpilot.param_table)."""
        pipeline.reference.params = settings.reference

    def __repr__(self) -> str:
        return "QuadrotorKind()"

    def failsafe_action(self, action: Action, on_ground: bool) -> Action:
        """STOP_THRUST in the air is LAND: idle motors in the air are a fall; on the ground they are safe."""
        if action == Action.STOP_THRUST and not on_ground:
            return Action.LAND
        return action

    def read_mission(self, root: Any, source: str, base_dir: Path | None) -> Any:
        from uvpilot.vehicles.quadrotor.schema import read_quad_mission

        return read_quad_mission(root, source, base_dir, self)

    def read_config(self, root: Any, source: str, base: Path | None) -> Any:
        from uvpilot.vehicles.quadrotor.schema import read_quad_config

        return read_quad_config(root, source, base, self)

    def load_params(self, name_or_path: str) -> Any:
        from uvpilot.loading.catalogue import load_airframe

        return load_airframe(name_or_path)

    def params_name(self, settings: Any) -> str:
        return settings.airframe

    def pipeline(self, params: Any, settings: Any, cache_dir: str | Path | None = None) -> Any:
        """The carrot pipeline with the inner law compiled where it has a twin and the engine
        (``loop.engine`` of a configuration, ``sim.engine`` of a mission; default compiled) asks for it."""
        from uvpilot.vehicles.quadrotor.compiled_control import make_inner_controller
        from uvpilot.vehicles.quadrotor.compiled_pipeline import CompiledQuadGncPipeline
        from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline

        assert settings.reference is not None
        gnc = QuadGncParams(params, settings.quad_law, settings.reference, cache_dir, settings.quad_schedule,
                            settings.control.resynthesis)
        ctl = make_inner_controller(gnc.law, params, cache_dir, gnc.schedule, engine_of(settings))
        if getattr(ctl, "engine", None) == "compiled":
            return CompiledQuadGncPipeline(gnc, ctl)
        return QuadGncPipeline(gnc, ctl)

    def pipeline_awaiting_design(self, params: Any, settings: Any) -> tuple[Any, str] | None:
        """``settings``' pipeline flying quad-baseline (Theorem 5 by its Riccati form: tens of milliseconds,
        solved here if need be) until :meth:`adopt_design`; None for the laws that fly that design themselves."""
        from uvpilot.control.quad_tracking import DEFAULT_QUAD_LAW, make_quad_controller
        from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline

        if settings.quad_law in (DEFAULT_QUAD_LAW, "quad-fuzzy"):  # quad-fuzzy's K_min is quad-baseline's design
            return None
        assert settings.reference is not None
        fallback = make_quad_controller(DEFAULT_QUAD_LAW, params)
        gnc = QuadGncPipeline(QuadGncParams(params, settings.quad_law, settings.reference, None,
                                            settings.quad_schedule, settings.control.resynthesis), fallback)
        return gnc, DEFAULT_QUAD_LAW

    def adopt_design(self, pipeline: Any, params: Any, settings: Any) -> str:
        """The designed law takes over at the next step, reset at the vehicle's state and last PWM
        (the inner controllers' own bumpless start); its name."""
        from uvpilot.vehicles.quadrotor.compiled_control import make_inner_controller

        ctl = make_inner_controller(settings.quad_law, params, None, settings.quad_schedule, engine_of(settings))
        pipeline.swap_controller(ctl)
        return str(settings.quad_law)

    def plant(self, params: Any, sim: Any) -> Any:
        """:class:`CompiledQuadrotor` where it simulates ``sim`` and ``sim.engine`` asks for it, else
        :class:`SimulatedQuadrotor` (the log says why)."""
        from uvpilot.vehicles.quadrotor.compiled_plant import make_quad_plant

        return make_quad_plant(params, sim)

    def with_guidance(self, mission: Any, guidance: Any | None, law: str | None) -> Any:
        """A quadrotor flies its carrot reference: no LOS guidance to replace."""
        if guidance is not None or law is not None:
            from uvpilot.errors import MissionError

            raise MissionError("--guidance chooses a USV guidance law; a quadrotor flies its carrot reference",
                               file=mission.source, field="--guidance")
        return mission

    def mission_route(self, mission: Any) -> Any:
        return mission.quad_route()

    def items_route(self, items: Sequence[Any], origin_lat_deg: float, origin_lon_deg: float,
                    default_speed_mps: float, *, home_ne: tuple[float, float], first_seq: int,
                    home_item: bool) -> Any:
        from uvpilot.mavlink.mission_items import items_to_quad_route

        return items_to_quad_route(list(items), origin_lat_deg, origin_lon_deg, default_speed_mps,
                                   home_ne=home_ne, first_seq=first_seq, home_item=home_item)

    def accept_item(self) -> Callable[[Any], int] | None:
        from uvpilot.mavlink.mission_items import accept_quad_item

        return accept_quad_item

    def follow_limits(self, params: Any, settings: Any) -> Any:
        raise ValueError("a quadrotor cannot fly a formation (can_follow is False)")

    def max_speed_mps(self, params: Any, settings: Any) -> float:
        assert settings.reference is not None
        return settings.reference.max_speed_mps  # the outer loop's limit

    def speed_band_mps(self, params: Any, settings: Any) -> tuple[float, float]:
        return 0.0, self.max_speed_mps(params, settings)

    def actuator_failed(self, params: Any, out: Any, failsafe: Any) -> bool:
        """Only quad-aftc estimates its motors' losses; other laws report no evidence."""
        from uvpilot.fdd.motor_authority import hover_authority_lost
        from uvpilot.models.quadrotor import MOTOR_NAMES

        if "f_hat_front" not in out.diag:
            return False
        f_hat = [out.diag[f"f_hat_{m}"] for m in MOTOR_NAMES]
        return hover_authority_lost(params, f_hat, out.pwm, failsafe.actuator_min_effectiveness)

    def trace_columns(self) -> tuple[tuple[str, str], ...]:
        from uvpilot.sitl.trace import QUAD_TRACE_COLUMNS

        return QUAD_TRACE_COLUMNS

    def trace_row(self, plant: Any, out: Any) -> dict[str, float]:
        from uvpilot.sitl.trace import quad_decision_columns

        return {**plant.truth().columns(), **quad_decision_columns(out)}

    def crashed(self, plant: Any) -> bool:
        return bool(plant.crashed())

    def summarise(self, trace: Any, plant: Any, *, completed: bool, reached: int, total: int,
                  wall_time_s: float) -> Any:
        from uvpilot.sitl.summary import summarise_quad

        return summarise_quad(trace, completed=completed, reached=reached, total=total, dt_s=plant.dt_s,
                              wall_time_s=wall_time_s, crash_t_s=plant.crash_t_s)

    def describe_run(self, source: str, summary: Any) -> str:
        s = summary
        return (f"{source}: {'completed' if s.completed else 'NOT completed'}"
                + (f" ({s.failure})" if s.failure else "") + ": "
                f"{s.waypoints_reached}/{s.waypoints_total} points in {s.sim_time_s:.1f} s simulated "
                f"({s.wall_time_s:.2f} s wall, x{s.real_time_factor:.0f} real time); "
                f"cross-track RMS {s.xtrack_rms_m:.3f} m, max {s.xtrack_max_m:.3f} m; "
                f"altitude error RMS {s.alt_error_rms_m:.3f} m, max {s.alt_error_max_m:.3f} m; "
                f"motors saturated {s.motor_saturated_s:.1f} s")

    def describe_mission(self, source: str, mission: Any) -> str:
        m = mission
        return (f"{source}: ok: {self.name} {m.airframe}, {counted(len(m.waypoints), 'waypoint')} ({m.frame} frame)"
                + (f", take-off to {m.takeoff_alt_m:g} m" if m.takeoff_alt_m is not None else "")
                + f", {m.quad_law} at {m.speed_mps:g} m/s" + (f", sim {m.sim.duration_s:g} s" if m.sim else ""))

    def plot_run(self, trace: Any, mission: Any, out_png: str | Path) -> Path:
        import numpy as np

        from uvpilot.plotting import plot_quad_run

        pts = mission.quad_route().points_neu
        return plot_quad_run(trace, out_png, points_neu=pts[np.all(np.isfinite(pts), axis=1)],
                             title=f"{Path(mission.source).name}: {mission.quad_law}")



QUADROTOR = QuadrotorKind()
