"""The boat's fault-campaign axes (:mod:`uvpilot.vehicles.campaign_case`): rudder and thrust faults,
its tracking laws, the sea current, the waves and the start state of its ``sim:`` world."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np

from uvpilot.control.params import CONTROL_LAWS, LPV_CONTROL_LAWS, SF_CONTROL_LAWS
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import ACTUATOR_NAMES, FaultSpec
from uvpilot.vehicles.campaign_case import CaseSettings
from uvpilot.vehicles.usv.schema import CURRENT, SIM_START, WAVES

__all__ = ["UsvAxes", "USV_AXES"]


class UsvAxes:
    fault_target_key = "actuator"
    fault_targets = ACTUATOR_NAMES
    laws = CONTROL_LAWS
    current = CURRENT
    waves = WAVES
    start = SIM_START

    def __repr__(self) -> str:
        return "UsvAxes()"

    @staticmethod
    def _vessel(mission: Any) -> Any:
        return mission.kind.load_params(mission.kind.params_name(mission))

    def law_problem(self, mission: Any, law: str) -> str | None:
        """The rule of :func:`uvpilot.param_sections.read_vessel_control`: a law the vessel can steer with."""
        if law not in CONTROL_LAWS:
            return f"expected one of {', '.join(CONTROL_LAWS)}; got {law!r}"
        params = self._vessel(mission)
        if law in SF_CONTROL_LAWS and params.steering.kind != "rudder":
            return (f"control law {law} steers with a rudder (Serret-Frenet model (40)-(43)); "
                    f"vessel {mission.vessel} steers with {params.steering.kind}")
        if law in LPV_CONTROL_LAWS and params.lpv is None:
            return f"control law {law} is designed on the vessel's LPV model (178); vessel {mission.vessel} has none"
        return None

    def stuck_bounds(self, mission: Any, target: str) -> tuple[float | None, float | None]:
        params = self._vessel(mission)
        act = params.steering.actuator if target == "rudder" else params.propulsion.actuator
        lo, hi = act.bounds
        return float(lo), float(hi)

    def apply(self, mission: Any, settings: CaseSettings) -> Any:
        sim = mission.sim
        changes: dict[str, Any] = {}
        f = settings.fault
        changes["faults"] = () if f is None else (
            FaultSpec(actuator=f.target, kind=f.kind, start_s=f.start_s, end_s=f.end_s, value=f.value),)
        if settings.drop_disturbances:
            changes["disturbances"] = ()
        if settings.seed is not None:
            changes["seed"] = settings.seed
        if settings.duration_s is not None:
            changes["duration_s"] = settings.duration_s
        if settings.current_speed_mps is not None or settings.current_direction_rad is not None:
            c: CurrentParams = sim.current
            changes["current"] = replace(
                c, speed_mps=c.speed_mps if settings.current_speed_mps is None else settings.current_speed_mps,
                direction_rad=c.direction_rad if settings.current_direction_rad is None
                else settings.current_direction_rad)
        if settings.calm:
            changes["waves"] = None
        elif settings.waves is not None:
            changes["waves"] = settings.waves
        if settings.start is not None:
            changes["start"] = settings.start
        control = replace(mission.control, law=settings.law)
        return replace(mission, control=control, sim=replace(sim, **changes))

    def estimate_key(self, mission: Any, law: str, target: str) -> str | None:
        """adaptive-ftc estimates the additive yaw-moment fault f of (159), N m: a steering fault."""
        return "f_hat_nm" if law == "adaptive-ftc" and target == "rudder" else None

    def true_fault(self, plant: Any, target: str) -> float:
        """The yaw moment the rudder's faults add, N m: moment_per_unit (faulty output - healthy position),
        the f of (159) that the law's compensation -B_a^+ E_0 f_hat cancels."""
        act = plant.rudder
        return plant.vessel.steering.moment_per_unit * (act.output - act.position)

    def rate_limited(self, plant: Any) -> bool | None:
        return bool(plant.rudder.rate_saturated)

    def true_fault_column(self, plant: Any, target: str, columns: Mapping[str, np.ndarray]) -> np.ndarray:
        """:meth:`true_fault` at every step of a run, from its ``rudder_output`` and ``rudder_position`` columns."""
        k_per = plant.vessel.steering.moment_per_unit
        return k_per * (np.asarray(columns["rudder_output"]) - np.asarray(columns["rudder_position"]))

    def rate_limited_column(self, columns: Mapping[str, np.ndarray]) -> np.ndarray | None:
        """:meth:`rate_limited` at every step of a run, from its ``rudder_rate_saturated`` column."""
        return np.asarray(columns["rudder_rate_saturated"]) != 0.0

    def saturated_s(self, summary: Any) -> float:
        return float(summary.rudder_saturated_s)


USV_AXES = UsvAxes()
