"""Thesis 5.3, the single-UAV case: the rudder stuck at -10 deg at 10 s, flown with each inner law.

The shipped mission ``thesis/fixedwing-rudder-stuck`` (a straight leg at the trim speed) is
flown in its ``sim:`` world by :func:`uvpilot.sitl.inprocess.run_mission` with the law
replaced by each of ``fw-mrac`` (mu-modification), ``fw-mrac-classic`` (the classic direct
adaptive FTC the thesis compares against) and ``fw-lqr`` (the fixed gain K_s0), and each run
is reduced to the figures the thesis's Fig. 5.13 is read for: whether the aircraft stays
controlled, the peak deflection of each surface, the time each spends at its +-25 deg
limit (238) and beyond the virtual bound v_max of (246), and the course and speed errors.
``stuck_deg`` changes the stuck value (the same mission otherwise), for a sensitivity run.
The scenario file ``5.3-single-uav`` (:mod:`uvpilot.loading.scenarios`) reports the case
through :func:`report_rows` (``uvpilot thesis-report --section 5.3``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.loading.missions import load_mission
from uvpilot.shipped import mission_file
from uvpilot.sitl.inprocess import run_mission

if TYPE_CHECKING:
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["MISSION", "LAWS", "CONTROLLERS", "StuckSurfaceCase", "RudderCaseResult", "fly_rudder_case",
           "report_rows"]

MISSION = "thesis/fixedwing-rudder-stuck"
LAWS = ("fw-mrac", "fw-mrac-classic", "fw-lqr")
CONTROLLERS = LAWS


@dataclass(frozen=True)
class StuckSurfaceCase:
    """A scenario file's params: the rudder stuck at ``stuck_deg`` from ``start_s`` (replacing the mission's)."""

    stuck_deg: float = -10.0
    start_s: float = 10.0
_SURFACES = ("elevator", "aileron", "rudder")


@dataclass(frozen=True)
class RudderCaseResult:
    """One law's run. Deflections in deg (delivered, about trim); times in s; errors after the fault."""

    law: str
    stuck_deg: float
    controlled: bool
    end_t_s: float
    failure: str
    peak_deg: dict[str, float]
    at_limit_s: dict[str, float]
    demand_beyond_v_max_s: dict[str, float]
    course_error_max_deg: float
    course_error_rms_deg: float
    speed_error_max_mps: float
    speed_error_rms_mps: float


def fly_rudder_case(law: str, stuck_deg: float = -10.0, v_max_deg: float = 22.5, limit_deg: float = 25.0,
                    mission_path: str | Path | None = None, start_s: float | None = None) -> RudderCaseResult:
    """Fly the case with ``law`` (the rudder stuck at ``stuck_deg``); see the module docstring."""
    mission = load_mission(str(mission_path if mission_path is not None else mission_file(MISSION)))
    sim = mission.sim
    fault = replace(sim.faults[0], value=math.radians(stuck_deg),
                    start_s=sim.faults[0].start_s if start_s is None else start_s)
    mission = replace(mission, sim=replace(sim, faults=(fault,)),
                      kind_settings=replace(mission.kind_settings, law=law))
    run = run_mission(mission)
    tr = run.trace
    t = tr.column("t_s")
    dt = sim.dt_s
    after = t >= fault.start_s
    peak, at_limit, beyond = {}, {}, {}
    for n in _SURFACES:
        d = np.degrees(np.abs(tr.column(f"{n}_rad")))
        demand = np.abs(tr.column(f"cmd_{n}")) * limit_deg
        peak[n] = float(d.max())
        at_limit[n] = float(np.count_nonzero(d >= limit_deg - 1e-6) * dt)
        beyond[n] = float(np.count_nonzero(demand > v_max_deg + 1e-6) * dt)
    ok = after & np.isfinite(tr.column("course_cmd_rad"))  # a departed step's row holds no decision
    e_chi = np.degrees(np.abs([wrap_pi(c - x) for c, x in zip(tr.column("course_cmd_rad")[ok],
                                                                 tr.column("course_rad")[ok])]))
    e_v = np.abs(tr.column("speed_cmd_mps")[ok] - tr.column("airspeed_mps")[ok])
    s = run.summary
    return RudderCaseResult(law=law, stuck_deg=stuck_deg, controlled=not s.crashed, end_t_s=float(t[-1]),
                            failure=s.failure, peak_deg=peak, at_limit_s=at_limit, demand_beyond_v_max_s=beyond,
                            course_error_max_deg=float(e_chi.max()) if e_chi.size else math.nan,
                            course_error_rms_deg=float(np.sqrt(np.mean(e_chi ** 2))) if e_chi.size else math.nan,
                            speed_error_max_mps=float(e_v.max()) if e_v.size else math.nan,
                            speed_error_rms_mps=float(np.sqrt(np.mean(e_v ** 2))) if e_v.size else math.nan)


_THESIS = {
    "controlled": {"fw-mrac": "yes (Fig. 5.13)", "fw-mrac-classic": "not stated (its aileron past the limit)",
                   "fw-lqr": "not flown in this case"},
    "aileron": {"fw-mrac": "within +-25 deg (Fig. 5.13)", "fw-mrac-classic": "violates +-25 deg (Fig. 5.13)",
                "fw-lqr": "not flown in this case"},
}


def report_rows(scenarios: Sequence[ScenarioFile]) -> list[dict]:
    """One row per figure of the case and law: {section, scenario, metric, controller, thesis, ours}."""
    rows: list[dict] = []
    for f in scenarios:
        case: StuckSurfaceCase = f.params
        for law in f.controllers:
            r = fly_rudder_case(law, case.stuck_deg, mission_path=f.mission, start_s=case.start_s)
            note = "" if r.controlled else f"{r.failure}: every law departs (docs/thesis-deviations.md)"

            def row(metric: str, thesis: str, ours: object, note: str = "") -> None:
                rows.append({"section": "5.3", "scenario": f.row_label, "metric": metric, "controller": law,
                             "thesis": thesis, "ours": round(ours, 4) if isinstance(ours, float) else ours,
                             **({"note": note} if note else {})})

            row("stays controlled", _THESIS["controlled"][law], "yes" if r.controlled else "no", note)
            row("run ends, s after the fault", "not stated", r.end_t_s - case.start_s)
            row("peak |aileron|, deg", _THESIS["aileron"][law], r.peak_deg["aileron"])
            row("time with the aileron at +-25 deg, s", _THESIS["aileron"][law], r.at_limit_s["aileron"])
            row("time with the aileron demand beyond v_max = 22.5 deg, s", "not stated",
                r.demand_beyond_v_max_s["aileron"])
            row("peak |rudder|, deg", "stuck at -10 deg", r.peak_deg["rudder"])
            row("peak |elevator|, deg", "not stated", r.peak_deg["elevator"])
            row("max course error after the fault, deg", "not stated", r.course_error_max_deg)
            row("max speed error after the fault, m/s", "not stated", r.speed_error_max_mps)
    return rows
