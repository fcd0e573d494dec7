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

from uvpilot.guidance.params import GuidanceParams
from uvpilot.mission import Mission
from uvpilot.models.signals import NavState
from uvpilot.sitl.summary import QuadRunSummary, RunSummary
from uvpilot.sitl.trace import Trace
from uvpilot.vehicles.kind import Pipeline, Plant

__all__ = ["SimRun", "Observer", "run_mission"]


@dataclass
class SimRun:
    summary: RunSummary | QuadRunSummary
    trace: Trace
    reached_at_s: list[tuple[int, float]]


#: called once per step after the pipeline's step, before the vehicle's: (plant, pipeline, output)
Observer = Callable[[Plant, Pipeline, Any], None]


def _lockstep(vehicle: Plant, gnc: Pipeline, route: Any, trace: Trace, n_steps: int,
              row: Callable[[Any], dict[str, float]], *, crashed: Callable[[], bool],
              observe: Observer | None = None,
              ) -> tuple[bool, list[tuple[int, float]], float]:
    """Step ``gnc`` and ``vehicle`` in turn for at most ``n_steps``, a row into ``trace`` per step.

    Stops when the guidance finishes or ``crashed()`` turns true (then the truth at the
    crash is a last row). ``observe`` sees each step's plant, pipeline and output (it reads,
    never steers). Returns (completed, the (waypoint, t_s) reached, wall time s).
    """
    reached: list[tuple[int, float]] = []
    wall0 = time.perf_counter()
    # a compiled pipeline flies a whole run in one call, to the same rows; an observer needs every step,
    # unless it reads columns after the run (take_columns) and the pipeline can record them (fly_observed)
    if observe is None:
        fly = getattr(gnc, "fly", None)
        flown = fly(vehicle, route, trace, n_steps) if fly is not None else None
    else:
        fly = getattr(gnc, "fly_observed", None) if hasattr(observe, "take_columns") else None
        flown = fly(vehicle, route, trace, n_steps, observe) if fly is not None else None
    if flown is not None:
        return flown[0], flown[1], time.perf_counter() - wall0
    nav: NavState = vehicle.nav()
    gnc.start(route, nav)
    completed = False
    for _ in range(n_steps):
        out = gnc.step(nav, vehicle.dt_s)
        g = out.guidance
        if g is not None:
            reached.extend((i, nav.t_s) for i in g.reached)
        trace.append(row(out))
        if observe is not None:
            observe(vehicle, gnc, out)
        if g is not None and g.finished:
            completed = True
            break
        vehicle.step(out.command)
        if crashed():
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
    cache_dir: str | Path | None = None,
    observe: Observer | None = None,
    params: Any | None = None,
) -> SimRun:
    """Fly ``mission`` in its ``sim:`` world until the last waypoint, a crash or ``duration_s``.

    ``guidance`` replaces the mission's guidance parameters, ``law`` only its guidance
    law (a vehicle kind without LOS guidance refuses either); ``cache_dir`` is where an
    inner controller's LMI result is cached (default: the user's cache directory,
    :func:`uvpilot.control.synthesis_cache.default_cache_dir`). A
    crash ends the run: the summary says ``crashed at t = ...`` and the mission is not
    completed. ``observe(plant, pipeline, output)`` is called after every pipeline step (the
    campaign metrics read the law's estimates and the actuators' state there). ``params`` are the
    vehicle's parameters when the caller has them (``kind.load_params(kind.params_name(mission))``:
    a campaign worker loads its vessel once, not once a case).
    """
    if mission.sim is None:
        raise ValueError(f"{mission.source}: the mission has no sim: section to simulate")
    kind = mission.kind
    mission = kind.with_guidance(mission, guidance, law)
    sim = mission.sim if seed is None else replace(mission.sim, seed=seed)
    if params is None:
        params = kind.load_params(kind.params_name(mission))
    vehicle = kind.plant(params, sim)
    gnc = kind.pipeline(params, mission, cache_dir)
    route = kind.mission_route(mission)
    n_steps = int(math.floor(sim.duration_s * 1000.0 / vehicle.dt_ms + 1e-9))
    trace = Trace(n_steps + 1, kind.trace_columns())
    completed, reached, wall = _lockstep(vehicle, gnc, route, trace, n_steps,
                                         lambda out: kind.trace_row(vehicle, out),
                                         crashed=lambda: kind.crashed(vehicle), observe=observe)
    summary = kind.summarise(trace, vehicle, completed=completed, reached=len(reached), total=len(route),
                             wall_time_s=wall)
    return SimRun(summary=summary, trace=trace, reached_at_s=reached)
