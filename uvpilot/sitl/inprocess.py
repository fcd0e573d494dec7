"""Run a mission in one process, in lockstep, as fast as it can: ``uvpilot sim``.

Each step: the SITL vehicle reports its NavState (float32, as on the wire), the
GNC pipeline computes the command, the vehicle advances one period under it. This
is exactly the sequence the MAVLink lockstep runs, so both give the same trajectory.

Online re-synthesis (``control.resynthesis``, :mod:`uvpilot.vehicles.resynthesis`): when the pipeline
offers a re-design after a step, it is solved there and then, synchronously (the run's time does not
move meanwhile), and the pipeline gets the new design at the first step at least ``delay_s`` of
simulated time after the estimate settled (the next step when ``delay_s`` is 0), standing for a
daemon's worker; each one is a :class:`ResynthesisEvent` of the run. A daemon's worker takes the time
it takes, so a run that re-designs is not bit-equal to its MAVLink lockstep twin after the switch.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from uvpilot.guidance.params import GuidanceParams
from uvpilot.mission import Mission
from uvpilot.models.signals import NavState
from uvpilot.sitl.summary import QuadRunSummary, RunSummary
from uvpilot.sitl.trace import Trace
from uvpilot.errors import SynthesisError
from uvpilot.vehicles.kind import Pipeline, Plant
from uvpilot.vehicles.resynthesis import ResynthesisRequest, take_resynthesis

__all__ = ["SimRun", "Observer", "ResynthesisEvent", "run_mission"]

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ResynthesisEvent:
    """One re-design of an in-process run: the request, the solve's wall time, and the simulated time
    the new gain was first flown at (None: the solve failed, ``error`` says why, or the run ended first)."""

    request: ResynthesisRequest
    solve_wall_s: float
    in_use_t_s: float | None
    error: str | None = None


@dataclass
class SimRun:
    summary: RunSummary | QuadRunSummary
    trace: Trace
    reached_at_s: list[tuple[int, float]]
    resyntheses: list[ResynthesisEvent] = field(default_factory=list)


class _Resynthesis:
    """The in-process side of online re-synthesis: solve at once, hand over ``delay_s`` later (module docstring)."""

    def __init__(self) -> None:
        self.events: list[ResynthesisEvent] = []
        self._due: tuple[float, ResynthesisRequest, Any, float] | None = None  # (t_s, request, design, solve s)

    def before_step(self, gnc: Pipeline, t_s: float) -> None:
        if self._due is None or t_s < self._due[0]:
            return
        _, req, design, wall_s = self._due
        self._due = None
        try:
            gnc.adopt_resynthesis(req, design)  # type: ignore[attr-defined]
        except ValueError as exc:
            self._failed(req, wall_s, "design not usable", str(exc))
            return
        self.events.append(ResynthesisEvent(req, wall_s, t_s))
        _log.info("%s", req.in_use_text(t_s - req.t_s))

    def after_step(self, gnc: Pipeline) -> None:
        req = take_resynthesis(gnc)
        if req is not None:
            self.begin(req)

    def begin(self, req: ResynthesisRequest) -> None:
        """Solve ``req`` now; the design is handed over at its time (a design that fails: an event saying why)."""
        _log.info("%s", req.started_text())
        if self._due is not None:  # a newer level supersedes a design not yet in use
            self.events.append(ResynthesisEvent(self._due[1], self._due[3], None, "superseded"))
        t0 = time.perf_counter()
        try:
            design = req.solve()
        except (SynthesisError, ValueError, OSError) as exc:  # OSError: the cache could not be written
            self._due = None
            self._failed(req, time.perf_counter() - t0, "design failed", str(exc))
            return
        wall_s = time.perf_counter() - t0
        _log.info("re-design for %s solved in %.2f s (wall); flown from t = %.2f s", req.reason, wall_s,
                  req.t_s + req.delay_s)
        self._due = (req.t_s + req.delay_s, req, design, wall_s)

    def at_end(self) -> None:
        if self._due is not None:
            self.events.append(ResynthesisEvent(self._due[1], self._due[3], None, "the run ended first"))
            self._due = None

    def _failed(self, req: ResynthesisRequest, wall_s: float, short: str, detail: str) -> None:
        self.events.append(ResynthesisEvent(req, wall_s, None, detail))
        _log.error("%s (%s)", req.failed_text(short), detail)


#: called once per step after the pipeline's step, before the vehicle's: (plant, pipeline, output)
Observer = Callable[[Plant, Pipeline, Any], None]


def _lockstep(vehicle: Plant, gnc: Pipeline, route: Any, trace: Trace, n_steps: int,
              row: Callable[[Any], dict[str, float]], *, crashed: Callable[[], bool],
              observe: Observer | None = None, resyntheses: list[ResynthesisEvent] | None = None,
              ) -> tuple[bool, list[tuple[int, float]], float]:
    """Step ``gnc`` and ``vehicle`` in turn for at most ``n_steps``, a row into ``trace`` per step.

    Stops when the guidance finishes or ``crashed()`` turns true (then the truth at the
    crash is a last row). ``observe`` sees each step's plant, pipeline and output (it reads,
    never steers). The pipeline's re-designs are solved and handed over as the module docstring
    says, each appended to ``resyntheses`` when given. Returns (completed, the (waypoint, t_s)
    reached, wall time s).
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
    redesign = _Resynthesis()
    for _ in range(n_steps):
        redesign.before_step(gnc, nav.t_s)
        out = gnc.step(nav, vehicle.dt_s)
        redesign.after_step(gnc)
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
    redesign.at_end()
    if resyntheses is not None:
        resyntheses.extend(redesign.events)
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
    resyntheses: list[ResynthesisEvent] = []
    completed, reached, wall = _lockstep(vehicle, gnc, route, trace, n_steps,
                                         lambda out: kind.trace_row(vehicle, out),
                                         crashed=lambda: kind.crashed(vehicle), observe=observe,
                                         resyntheses=resyntheses)
    summary = kind.summarise(trace, vehicle, completed=completed, reached=len(reached), total=len(route),
                             wall_time_s=wall)
    return SimRun(summary=summary, trace=trace, reached_at_s=reached, resyntheses=resyntheses)
