"""Thesis 5.3, the single-UAV case: the rudder stuck at -10 deg at 10 s, flown with each inner law.

The shipped mission ``thesis/fixedwing-rudder-stuck`` (a straight leg at the trim speed) is
flown in its ``sim:`` world by :func:`uvpilot.sitl.inprocess.run_mission` with the law
replaced by each of ``fw-mrac`` (mu-modification), ``fw-mrac-classic`` (the classic direct
adaptive FTC the thesis compares against) and ``fw-lqr`` (the fixed gain K_s0), and each run
is reduced to the figures the thesis's Fig. 5.13 is read for: whether the aircraft stays
controlled, the peak deflection of each surface, the time each spends at its +-25 deg
limit (238) and beyond the virtual bound v_max of (246), and the course and speed errors.
``stuck_deg`` changes the stuck value (the same mission otherwise), for a sensitivity run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from uvpilot.control.angles import wrap_pi
from uvpilot.loading.missions import load_mission
from uvpilot.shipped import mission_file
from uvpilot.sitl.inprocess import run_mission

__all__ = ["MISSION", "LAWS", "RudderCaseResult", "fly_rudder_case"]

MISSION = "thesis/fixedwing-rudder-stuck"
LAWS = ("fw-mrac", "fw-mrac-classic", "fw-lqr")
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


def fly_rudder_case(law: str, stuck_deg: float = -10.0, v_max_deg: float = 22.5,
                    limit_deg: float = 25.0) -> RudderCaseResult:
    """Fly the case with ``law`` (the rudder stuck at ``stuck_deg``); see the module docstring."""
    mission = load_mission(str(mission_file(MISSION)))
    sim = mission.sim
    fault = replace(sim.faults[0], value=math.radians(stuck_deg))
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
