"""Figures of merit of a mission run, computed from a Trace (the ``--json`` fields)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from uvpilot.sitl.trace import Trace

__all__ = ["RunSummary", "summarise"]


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
    """Cross-track statistics over the steps the route was being flown (xtrack defined)."""
    x = trace.column("xtrack_m")
    x = x[np.isfinite(x)]
    sat = trace.column("rudder_saturated")
    beta = trace.column("beta_hat_rad")
    beta = beta[np.isfinite(beta)]
    sim_time = float(trace.column("t_s")[-1]) if len(trace) else 0.0
    return RunSummary(
        completed=completed,
        waypoints_reached=reached,
        waypoints_total=total,
        sim_time_s=sim_time,
        wall_time_s=wall_time_s,
        xtrack_rms_m=float(np.sqrt(np.mean(x * x))) if x.size else math.nan,
        xtrack_max_m=float(np.max(np.abs(x))) if x.size else math.nan,
        rudder_saturated_s=float(np.nansum(sat) * dt_s),
        sideslip_est_final_rad=float(beta[-1]) if beta.size else 0.0,
        real_time_factor=sim_time / wall_time_s if wall_time_s > 0 else math.inf,
    )
