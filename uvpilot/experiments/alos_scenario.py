"""The scenarios of thesis 3.1.4: LOS, ILOS and ALOS path following, flown through the pipeline.

Each scenario file names a shipped mission (``missions/thesis/alos-scenario1.yaml``: the
Table 3.1 USV through WP1-WP4 at 1.5 m/s against a 0.3 m/s current towards 30 deg) and the
guidance laws compared; the runner flies the mission with each law in-process
(:func:`uvpilot.sitl.inprocess.run_mission`, exactly what ``uvpilot sim --guidance LAW``
flies) and reports the cross-track statistics of the run summary. ``alos-constant-lookahead``
is ALOS with the time-varying lookahead (35) replaced by a constant one, the comparison of
3.1.4.2.

The thesis shows 3.1.4 as figures only (3.5-3.11), so its column holds its claims in words.
The steady part of a run is the last ``steady_fraction`` of every leg after the first (the
approach from the start): with the thesis's gains the sideslip estimate of (29)-(30)
converges with a time constant of about 21 s, longer than the thesis route's legs, so a
scenario may also fly the route scaled (``route_scale``, the duration with it) on straight
legs to see the steady state (README, "Results against the thesis (section 3.1.4)").

References
----------
Thesis section 3.1.4, equations (21), (28)-(30), (35).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

from uvpilot.guidance.params import LookaheadParams
from uvpilot.loading.missions import load_mission
from uvpilot.mission import Mission
from uvpilot.sitl.inprocess import SimRun, run_mission

if TYPE_CHECKING:  # the loader builds this module's AlosScenario; importing it here would be a cycle
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["CONTROLLERS", "THESIS_KEYS", "AlosScenario", "fly", "steady_mask", "run_metrics", "report_rows"]

#: the guidance laws a 3.1.4 scenario compares (the report's controller column)
CONTROLLERS = ("los", "ilos", "alos", "alos-constant-lookahead")

#: metric key -> the report's metric label
_METRICS = (
    ("xtrack_rms_m", "cross-track RMS, m"),
    ("xtrack_max_m", "max cross-track error, m"),
    ("steady_xtrack_rms_m", "cross-track RMS over the last 40 % of each leg, m"),
    ("steady_sideslip_error_deg", "median |sideslip estimate - tan(crab)| over the last 40 % of each leg, deg"),
    ("waypoints_reached", "waypoints reached"),
)
#: the metrics a 3.1.4 scenario file's ``thesis:`` may state
THESIS_KEYS = tuple(key for key, _ in _METRICS)


@dataclass(frozen=True)
class AlosScenario:
    """How a 3.1.4 scenario flies its mission.

    Attributes
    ----------
    route_scale:
        Every waypoint's coordinates, and the sim duration, times this (1: the mission as it is).
    straight_legs:
        Fly straight legs instead of the mission's path (the Hermite route of 3.1.4.1).
    constant_lookahead_m:
        The lookahead of ``alos-constant-lookahead``.
    steady_fraction:
        The part of each leg, from its end, over which the steady metrics are taken.
    """

    route_scale: float = 1.0
    straight_legs: bool = False
    constant_lookahead_m: float = 4.0
    steady_fraction: float = 0.4

    def __post_init__(self) -> None:
        if not self.route_scale > 0.0:
            raise ValueError(f"route_scale must be > 0, got {self.route_scale}")
        if not self.constant_lookahead_m > 0.0:
            raise ValueError(f"constant_lookahead_m must be > 0, got {self.constant_lookahead_m}")
        if not 0.0 < self.steady_fraction <= 1.0:
            raise ValueError(f"steady_fraction must be in (0, 1], got {self.steady_fraction}")


def _scaled(m: Mission, factor: float) -> Mission:
    wps = tuple(dataclasses.replace(w, a=w.a * factor, b=w.b * factor) for w in m.waypoints)
    if m.sim is None:
        raise ValueError(f"{m.source}: the mission has no sim: section to simulate")
    return dataclasses.replace(m, waypoints=wps, sim=dataclasses.replace(m.sim, duration_s=m.sim.duration_s * factor))


def fly(mission: Mission, scn: AlosScenario, controller: str) -> SimRun:
    """``mission`` (scaled and straightened as ``scn`` says) flown with the guidance law ``controller``."""
    if controller not in CONTROLLERS:
        raise ValueError(f"unknown 3.1.4 controller {controller!r}; known: {', '.join(CONTROLLERS)}")
    m = _scaled(mission, scn.route_scale) if scn.route_scale != 1.0 else mission
    g = m.guidance
    if scn.straight_legs:
        g = dataclasses.replace(g, path="straight")
    if controller == "alos-constant-lookahead":
        g = dataclasses.replace(g, law="alos", lookahead=LookaheadParams(delta_m=scn.constant_lookahead_m))
    else:
        g = dataclasses.replace(g, law=controller)
    return run_mission(m, guidance=g)


def steady_mask(run: SimRun, steady_fraction: float) -> np.ndarray:
    """The last ``steady_fraction`` of every leg after the first (the approach from the start)."""
    ti = run.trace.column("target_index")
    mask = np.zeros(len(ti), dtype=bool)
    for k in np.unique(ti[np.isfinite(ti)]):
        if k == 0:
            continue
        idx = np.flatnonzero(ti == k)
        mask[idx[int(len(idx) * (1.0 - steady_fraction)):]] = True
    return mask


def run_metrics(run: SimRun, scn: AlosScenario) -> dict[str, float]:
    """The metrics of one run; the sideslip error is over the steady part, |beta_hat - tan(crab)| as on (21)."""
    mask = steady_mask(run, scn.steady_fraction)
    x = run.trace.column("xtrack_m")[mask]
    x = x[np.isfinite(x)]
    err = np.abs(run.trace.column("beta_hat_rad")[mask] - np.tan(run.trace.column("crab_rad")[mask]))
    err = err[np.isfinite(err)]
    return {
        "xtrack_rms_m": run.summary.xtrack_rms_m,
        "xtrack_max_m": run.summary.xtrack_max_m,
        "steady_xtrack_rms_m": float(np.sqrt(np.mean(x * x))) if x.size else math.nan,
        "steady_sideslip_error_deg": math.degrees(float(np.median(err))) if err.size else math.nan,
        "waypoints_reached": float(run.summary.waypoints_reached),
    }


def report_rows(scenarios: Sequence[ScenarioFile]) -> list[dict[str, object]]:
    """One row per (scenario, law, metric): {section: "3.1.4", scenario, metric, controller, thesis, ours}.

    The sideslip row is given for the ALOS laws only (LOS and ILOS estimate no sideslip).
    """
    rows: list[dict[str, object]] = []
    for f in scenarios:
        if f.mission is None:
            raise ValueError(f"{f.source}: a 3.1.4 scenario names the mission it flies")
        mission = load_mission(f.mission)
        scn: AlosScenario = f.params
        for c in f.controllers:
            run = fly(mission, scn, c)
            mets = run_metrics(run, scn)
            for key, label in _METRICS:
                if key == "steady_sideslip_error_deg" and not c.startswith("alos"):
                    continue
                ours: object = (f"{int(mets[key])} of {run.summary.waypoints_total}" if key == "waypoints_reached"
                                else round(mets[key], 4))
                rows.append({"section": "3.1.4", "scenario": f.row_label, "metric": label, "controller": c,
                             "thesis": f.claim(key, c), "ours": ours, "claim": f.checkable(key, c)})
    return rows
