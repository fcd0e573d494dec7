"""A fixed-wing run's trace columns and figures (the ``--json`` fields of ``uvpilot sim``)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from uvpilot.models.fixedwing import SURFACE_NAMES

__all__ = ["FIXEDWING_TRACE_COLUMNS", "decision_columns", "FixedWingRunSummary", "summarise_fixedwing"]

FIXEDWING_TRACE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "time since boot, s"),
    ("north_m", "true north position, m"),
    ("east_m", "true east position, m"),
    ("up_m", "true altitude above home, m"),
    ("airspeed_mps", "true airspeed V_trim + v, m/s"),
    ("course_rad", "true course chi = psi + beta, rad"),
    ("alpha_rad", "angle of attack (perturbation), rad"),
    ("q_rad_s", "pitch rate, rad/s"),
    ("theta_rad", "pitch angle (perturbation), rad"),
    ("beta_rad", "sideslip, rad"),
    ("p_rad_s", "roll rate, rad/s"),
    ("r_rad_s", "yaw rate, rad/s"),
    ("phi_rad", "bank angle, rad"),
    ("psi_rad", "heading, rad"),
    *((f"{n}_rad", f"delivered {n} deflection about trim, rad") for n in SURFACE_NAMES),
    ("surface_saturated", "1 when an input is at its limit (surfaces +-25 deg, the throttle its range)"),
    ("speed_cmd_mps", "airspeed command, m/s"),
    ("course_cmd_rad", "course command chi_d, rad"),
    ("xtrack_m", "cross-track error (15), m"),
    ("target_index", "route index of the waypoint being flown to"),
    *((f"cmd_{n}", f"normalised {n} demand") for n in SURFACE_NAMES),
)


def decision_columns(out: Any) -> dict[str, float]:
    """The pipeline's side of a row (a :class:`uvpilot.vehicles.fixedwing.pipeline.FixedWingGncOutput`)."""
    g = out.guidance
    c = out.command
    return {"speed_cmd_mps": out.speed_cmd_mps, "course_cmd_rad": out.course_cmd_rad,
            "xtrack_m": g.xtrack_m if g is not None else math.nan,
            "target_index": float(g.target_index) if g is not None else math.nan,
            "cmd_elevator": c.elevator, "cmd_throttle": c.throttle, "cmd_aileron": c.aileron, "cmd_rudder": c.rudder}


@dataclass(frozen=True)
class FixedWingRunSummary:
    """A fixed-wing run's figures; ``failure`` is "" or why the run ended early (a departure, a crash)."""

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
    altitude_error_max_m: float
    bank_max_deg: float
    surface_saturated_s: float
    real_time_factor: float

    def as_dict(self) -> dict[str, float | int | bool | str | None]:
        return asdict(self)


def summarise_fixedwing(trace: Any, *, completed: bool, reached: int, total: int, dt_s: float,
                        wall_time_s: float, altitude_m: float, crash_t_s: float | None = None,
                        failure: str = "") -> FixedWingRunSummary:
    x, t, up, phi = (trace.reduction(c) for c in ("xtrack_m", "t_s", "up_m", "phi_rad"))
    sim_time = float(t.last) if t.rows else 0.0
    # max |up - altitude| is at the highest or the lowest row (the difference is monotone in up), NaN with a NaN
    alt_error = math.nan if math.isnan(up.max) else max(abs(up.max - altitude_m), abs(up.min - altitude_m))
    return FixedWingRunSummary(
        completed=completed, crashed=crash_t_s is not None, crash_t_s=crash_t_s,
        failure=f"{failure} at t = {crash_t_s:.2f} s" if crash_t_s is not None else "",
        waypoints_reached=reached, waypoints_total=total, sim_time_s=sim_time,
        wall_time_s=wall_time_s,
        xtrack_rms_m=x.finite_rms,
        xtrack_max_m=x.finite_abs_max,
        altitude_error_max_m=alt_error if up.rows else math.nan,
        bank_max_deg=float(np.degrees(phi.abs_max)) if phi.rows else math.nan,
        surface_saturated_s=float(trace.reduction("surface_saturated").nansum * dt_s),
        real_time_factor=sim_time / wall_time_s if wall_time_s > 0 else math.inf,
    )
