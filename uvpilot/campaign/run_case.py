"""One campaign case flown: the base mission with the case in it, in-process in lockstep, into one row.

:func:`run_case` is what a local worker process or a Dask worker calls; it takes only
picklable values (the base mission and the case) and returns a plain dict. A case that
raises (its parameters make the plant or a law refuse, say) is a row too, with its
message in ``error`` and NaN metrics: it is never lost.
"""

from __future__ import annotations

import math
from typing import Any

from uvpilot.campaign.metrics import METRIC_COLUMNS, CaseProbe
from uvpilot.campaign.spec import Case
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.campaign_axes import campaign_axes

__all__ = ["run_case", "error_metrics", "vehicle_params"]


def error_metrics(message: str) -> dict[str, Any]:
    """The metric columns of a case that raised."""
    out: dict[str, Any] = {k: math.nan for k in METRIC_COLUMNS}
    out.update(error=message, survived=False, completed=False, waypoints_reached=-1, waypoints_total=-1,
               detects=False, detected=False, false_alarm=False)
    return out


def vehicle_params(mission: Any) -> Any | None:
    """The base mission's vehicle parameters, loaded once for all its cases (a case changes no vehicle);
    None when they cannot be loaded (then each case loads them and reports why as its error row)."""
    try:
        return mission.kind.load_params(mission.kind.params_name(mission))
    except Exception:  # noqa: BLE001 - the cases' own loads say what is wrong, in their rows
        return None


def run_case(mission: Any, case: Case, params: Any | None = None) -> dict[str, Any]:
    """Fly ``case`` on ``mission`` and return its row: the case's parameters, then METRIC_COLUMNS.

    ``params``: the vehicle's parameters from :func:`vehicle_params`, or None to load them."""
    row = dict(case.params)
    try:
        axes = campaign_axes(mission.kind)
        if axes is None:
            raise ValueError(f"vehicle {mission.kind.name} has no campaign axes")
        flown = axes.apply(mission, case.settings)
        probe = CaseProbe(axes, flown, case.settings.law, case.settings.fault)
        run = run_mission(flown, observe=probe, params=params)
        if probe.plant is None:  # a loop that skips the observer would leave the metrics silently empty
            raise RuntimeError("the run gave the campaign's observer no step; its metrics cannot be read")
        s = run.summary
        crashed = bool(flown.kind.crashed(probe.plant))
        row.update(error="", survived=not crashed, completed=bool(s.completed),
                   waypoints_reached=int(s.waypoints_reached), waypoints_total=int(s.waypoints_total),
                   sim_time_s=float(s.sim_time_s), xtrack_rms_m=float(s.xtrack_rms_m),
                   xtrack_max_m=float(s.xtrack_max_m), saturated_s=axes.saturated_s(s),
                   **probe.result(flown.sim.dt_s))
    except Exception as exc:  # noqa: BLE001 - any failure of one case is that case's row, never the campaign's end
        row.update(error_metrics(f"{type(exc).__name__}: {exc}"))
    return {k: row[k] for k in (*case.params, *METRIC_COLUMNS)}
