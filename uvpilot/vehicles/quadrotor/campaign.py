"""The quadrotor's fault-campaign axes (:mod:`uvpilot.vehicles.campaign_case`): motor faults, its
inner laws, its start state and its noise seed. Its world has no current and no waves."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from uvpilot.control.quad_laws import QUAD_CONTROL_LAWS
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import MOTOR_NAMES
from uvpilot.vehicles.campaign_case import CaseSettings
from uvpilot.vehicles.quadrotor.schema import SIM_START, MotorFault

__all__ = ["QuadrotorAxes", "QUADROTOR_AXES"]


class QuadrotorAxes:
    fault_target_key = "motor"
    fault_targets = MOTOR_NAMES
    laws = QUAD_CONTROL_LAWS
    current = None
    waves = None
    start = SIM_START

    def __repr__(self) -> str:
        return "QuadrotorAxes()"

    def law_problem(self, mission: Any, law: str) -> str | None:
        if law not in QUAD_CONTROL_LAWS:
            return f"expected one of {', '.join(QUAD_CONTROL_LAWS)}; got {law!r}"
        return None

    def stuck_bounds(self, mission: Any, target: str) -> tuple[float | None, float | None]:
        """A motor sticks at a thrust in [0, its thrust limit], N (the motor actuator's unit)."""
        q = mission.kind.load_params(mission.kind.params_name(mission))
        return 0.0, float(q.thrust_limit_n)

    def apply(self, mission: Any, settings: CaseSettings) -> Any:
        sim = mission.sim
        changes: dict[str, Any] = {}
        f = settings.fault
        changes["faults"] = () if f is None else (MotorFault(f.target, FaultSpec(
            actuator="thrust", kind=f.kind, start_s=f.start_s, end_s=f.end_s, value=f.value)),)
        if settings.drop_disturbances:
            changes["disturbances"] = ()
        if settings.seed is not None:
            changes["seed"] = settings.seed
            if sim.noise is not None and sim.noise.seed is not None:
                changes["noise"] = replace(sim.noise, seed=settings.seed)  # the noise's own seed is the case's too
        if settings.duration_s is not None:
            changes["duration_s"] = settings.duration_s
        if settings.start is not None:
            changes["start"] = settings.start
        return replace(mission, quad_law=settings.law, sim=replace(sim, **changes))

    def estimate_key(self, mission: Any, law: str, target: str) -> str | None:
        """quad-aftc estimates each motor's fault in PWM units, (144)."""
        return f"f_hat_{target}" if law == "quad-aftc" else None

    def true_fault(self, plant: Any, target: str) -> float:
        """The motor's lost thrust in PWM units, f = f_F / K_m (the unit of quad-aftc's (144))."""
        lost = plant.lost_thrust_n()[MOTOR_NAMES.index(target)]
        return float(lost) / plant.params.motor_gain_n

    def rate_limited(self, plant: Any) -> bool | None:
        return None  # a motor's rate limit is in motor_saturated already

    def saturated_s(self, summary: Any) -> float:
        return float(summary.motor_saturated_s)


QUADROTOR_AXES = QuadrotorAxes()
