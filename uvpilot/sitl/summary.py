"""Figures of merit of a mission run, computed from a Trace (the ``--json`` fields)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from uvpilot.sitl.trace import Trace

__all__ = ["RunSummary", "summarise", "QuadRunSummary", "summarise_quad"]


@dataclass(frozen=True)
class RunSummary:
    completed: bool
    waypoints_reached: int
    waypoints_total: int
    sim_time_s: float
    wall_time_s: float
    xtrack_rms_m: float
    xtrack_max_m: float
    rudder_saturated_s: float
    sideslip_est_final_rad: float
    real_time_factor: float

    def as_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


def summarise(trace: Trace, *, completed: bool, reached: int, total: int, dt_s: float, wall_time_s: float) -> RunSummary:
    """Cross-track statistics over the steps the route was being flown (xtrack defined), over every row the
    run recorded (a :class:`~uvpilot.sitl.trace.ThinnedTrace`'s too)."""
    x = trace.reduction("xtrack_m")
    beta = trace.reduction("beta_hat_rad")
    t = trace.reduction("t_s")
    sim_time = float(t.last) if t.rows else 0.0
    return RunSummary(
        completed=completed,
        waypoints_reached=reached,
        waypoints_total=total,
        sim_time_s=sim_time,
        wall_time_s=wall_time_s,
        xtrack_rms_m=x.finite_rms,
        xtrack_max_m=x.finite_abs_max,
        rudder_saturated_s=float(trace.reduction("rudder_saturated").nansum * dt_s),
        sideslip_est_final_rad=float(beta.last_finite) if beta.finite else 0.0,
        real_time_factor=sim_time / wall_time_s if wall_time_s > 0 else math.inf,
    )


@dataclass(frozen=True)
class QuadRunSummary:
    """A quadrotor run's figures. ``failure`` is "" or why the mission failed (a crash)."""

    completed: bool
    crashed: bool
    crash_t_s: float | None
    failure: str
    waypoints_reached: int
    waypoints_total: int
    sim_time_s: float
    wall_time_s: float
    xtrack_rms_m: float
    xtrack_max_m: float
    alt_error_rms_m: float
    alt_error_max_m: float
    motor_saturated_s: float
    real_time_factor: float

    def as_dict(self) -> dict[str, float | int | bool | str | None]:
        return asdict(self)


def summarise_quad(trace: Trace, *, completed: bool, reached: int, total: int, dt_s: float, wall_time_s: float,
                   crash_t_s: float | None = None) -> QuadRunSummary:
    """Horizontal cross-track and altitude-error statistics over the steps a route was flown."""
    t = trace.reduction("t_s")
    sim_time = float(t.last) if t.rows else 0.0
    x, a = trace.reduction("xtrack_m"), trace.reduction("alt_error_m")
    x_rms, x_max, a_rms, a_max = x.finite_rms, x.finite_abs_max, a.finite_rms, a.finite_abs_max
    crashed = crash_t_s is not None
    return QuadRunSummary(
        completed=completed and not crashed, crashed=crashed, crash_t_s=crash_t_s,
        failure=f"crashed at t = {crash_t_s:.2f} s" if crashed else "",
        waypoints_reached=reached, waypoints_total=total, sim_time_s=sim_time, wall_time_s=wall_time_s,
        xtrack_rms_m=x_rms, xtrack_max_m=x_max, alt_error_rms_m=a_rms, alt_error_max_m=a_max,
        motor_saturated_s=float(trace.reduction("motor_saturated").nansum * dt_s),
        real_time_factor=sim_time / wall_time_s if wall_time_s > 0 else math.inf,
    )
