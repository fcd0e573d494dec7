"""Run a mission in one process, in lockstep, as fast as it can: ``uvpilot sim``.

Each step: the SITL vehicle reports its NavState (float32, as on the wire), the
GNC pipeline computes the command, the vehicle advances one period under it. This
is exactly the sequence the MAVLink lockstep runs, so both give the same trajectory.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uvpilot.config import load_vessel
from uvpilot.gnc import GncOutput, GncParams, GncPipeline
from uvpilot.guidance.params import GuidanceParams
from uvpilot.mission import Mission
from uvpilot.models.signals import NavState
from uvpilot.sitl.summary import QuadRunSummary, RunSummary, summarise, summarise_quad
from uvpilot.sitl.trace import QUAD_TRACE_COLUMNS, Trace, decision_columns, quad_decision_columns
from uvpilot.sitl.usv import SimulatedUsv, UsvTruth

__all__ = ["SimRun", "run_mission", "run_quad_mission", "trace_row"]


@dataclass
class SimRun:
    summary: RunSummary | QuadRunSummary
    trace: Trace
    reached_at_s: list[tuple[int, float]]


def trace_row(truth: UsvTruth, out: GncOutput) -> dict[str, float]:
    """One Trace row from the vehicle's truth and the GNC's decision for that step."""
    return {**truth.columns(), **decision_columns(out.command, out.guidance, out.tau_r_nm)}


def _lockstep(vehicle: Any, gnc: Any, route: Any, trace: Trace, n_steps: int,
              row: Callable[[Any], dict[str, float]], *, crashed: Callable[[], bool] | None = None,
              ) -> tuple[bool, list[tuple[int, float]], float]:
    """Step ``gnc`` and ``vehicle`` in turn for at most ``n_steps``, a row into ``trace`` per step.

    Stops when the guidance finishes or ``crashed()`` turns true (then the truth at the
    crash is a last row). Returns (completed, the (waypoint, t_s) reached, wall time s).
    """
    reached: list[tuple[int, float]] = []
    wall0 = time.perf_counter()
    nav: NavState = vehicle.nav()
    gnc.start(route, nav)
    completed = False
    for _ in range(n_steps):
        out = gnc.step(nav, vehicle.dt_s)
        g = out.guidance
        if g is not None:
            reached.extend((i, nav.t_s) for i in g.reached)
        trace.append(row(out))
        if g is not None and g.finished:
            completed = True
            break
        vehicle.step(out.command)
        if crashed is not None and crashed():
            trace.append(vehicle.truth().columns())
            break
        nav = vehicle.nav()
    return completed, reached, time.perf_counter() - wall0


def run_mission(
    mission: Mission,
    *,
    seed: int | None = None,
    guidance: GuidanceParams | None = None,
    law: str | None = None,
    substeps: int = 2,
    cache_dir: str | Path | None = None,
) -> SimRun:
    """Fly ``mission`` in its ``sim:`` world until the last waypoint or ``duration_s``.

    ``guidance`` replaces the mission's guidance parameters, ``law`` only its law.
    A quadrotor mission goes to :func:`run_quad_mission` (``guidance``, ``law`` and
    ``substeps`` are USV settings and must be left out); ``cache_dir`` is where its
    inner controller's LMI result is cached (default the user's cache directory,
    :func:`uvpilot.control.synthesis_cache.default_cache_dir`).
    """
    if mission.sim is None:
        raise ValueError(f"{mission.source}: the mission has no sim: section to simulate")
    if mission.is_quadrotor:
        if guidance is not None or law is not None:
            raise ValueError("a guidance law override applies to a USV mission, not a quadrotor's")
        return run_quad_mission(mission, seed=seed, cache_dir=cache_dir)
    sim = mission.sim if seed is None else replace(mission.sim, seed=seed)
    gparams = guidance or mission.guidance
    if law is not None:
        gparams = replace(gparams, law=law)
    vessel = load_vessel(mission.vessel)
    vehicle = SimulatedUsv(vessel, sim, substeps=substeps)
    gnc = GncPipeline(GncParams(vessel=vessel, guidance=gparams, control=mission.control))
    route = mission.route()
    n_steps = int(math.floor(sim.duration_s * 1000.0 / vehicle.dt_ms + 1e-9))
    trace = Trace(n_steps + 1)
    completed, reached, wall = _lockstep(vehicle, gnc, route, trace, n_steps,
                                         lambda out: trace_row(vehicle.truth(), out))
    summary = summarise(trace, completed=completed, reached=len(reached), total=len(route),
                        dt_s=vehicle.dt_s, wall_time_s=wall)
    return SimRun(summary=summary, trace=trace, reached_at_s=reached)


def run_quad_mission(mission: Mission, *, seed: int | None = None, law: str | None = None,
                     cache_dir: str | Path | None = None) -> SimRun:
    """Fly a quadrotor mission in its ``sim:`` world until the last point, a crash or ``duration_s``.

    ``law`` replaces the mission's inner controller. A crash ends the run: the
    summary says ``crashed at t = ...`` and the mission is not completed.
    """
    from uvpilot.mission import QuadSimSpec
    from uvpilot.models.quadrotor import load_airframe
    from uvpilot.quad_gnc import QuadGncParams, QuadGncPipeline
    from uvpilot.sitl.quadrotor import SimulatedQuadrotor

    if not isinstance(mission.sim, QuadSimSpec):
        raise ValueError(f"{mission.source}: a quadrotor mission needs a quadrotor sim: section")
    sim = mission.sim if seed is None else replace(mission.sim, seed=seed)
    airframe = load_airframe(mission.airframe)
    vehicle = SimulatedQuadrotor(airframe, sim)
    assert mission.reference is not None
    gnc = QuadGncPipeline(QuadGncParams(airframe, law or mission.quad_law, mission.reference, cache_dir,
                                        mission.quad_schedule))
    route = mission.quad_route()
    n_steps = int(math.floor(sim.duration_s * 1000.0 / vehicle.dt_ms + 1e-9))
    trace = Trace(n_steps + 1, QUAD_TRACE_COLUMNS)
    completed, reached, wall = _lockstep(
        vehicle, gnc, route, trace, n_steps,
        lambda out: {**vehicle.truth().columns(), **quad_decision_columns(out)}, crashed=vehicle.crashed)
    summary = summarise_quad(trace, completed=completed, reached=len(reached), total=len(route),
                             dt_s=vehicle.dt_s, wall_time_s=wall, crash_t_s=vehicle.crash_t_s)
    return SimRun(summary=summary, trace=trace, reached_at_s=reached)
