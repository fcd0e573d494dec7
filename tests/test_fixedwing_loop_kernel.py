"""The fixed-wing whole-run kernel (:func:`uvpilot.kernels.fw_loop.fly`, through
``CompiledFixedWingPipeline.fly``) against the reference step loop, where the shipped missions do not go.

Every shipped fixed-wing mission and thesis scenario already flies through ``run_mission`` on both engines
in tests/test_fixedwing_compiled_twin.py, and with the compiled default that is this kernel (the square to
its last waypoint, the stuck rudders to their departures, 80 s of adaptation to a departure). Here: a
loiter at a waypoint, the last waypoint passed (the pipeline then circles it), a held route end, each law,
a fault onset inside the run; the pipeline and the plant must stand where the step loop leaves them (the
next step after the run gives the same output on both), the adaptive laws' estimates included. What the
kernel refuses flies on the step loop: a route with no leg, the reference plant. Fixed-wing formations
(5.3) do not go through ``run_mission`` at all: their missions are fleet files, flown in the world.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from uvpilot.guidance.route import Route
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.models.fixedwing import SurfaceFault
from uvpilot.sitl.inprocess import _lockstep
from uvpilot.sitl.trace import Trace
from uvpilot.vehicles.fixedwing.compiled_pipeline import CompiledFixedWingPipeline
from uvpilot.vehicles.fixedwing.compiled_plant import CompiledFixedWing
from uvpilot.vehicles.fixedwing.kind import FIXEDWING
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline
from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing
from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec, FixedWingSimStart

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
LAWS = ("fw-lqr", "fw-mrac", "fw-mrac-classic")

#: the start (100 m N, -50 m E, course 30 deg, 300 m up) to (2698, 1450) is 2999.9 m; at 139 m/s its 600 m
#: circle is entered after (2999.9 - 600) / 139 = 17.27 s, at the step of t = 17.28 s (row 864)
AHEAD = Route(np.array([[2698.0, 1450.0]]), (139.0,), (600.0,), (0,))
#: a waypoint inside the 4 km loiter radius from the first step, kept 5 s (250 steps), then a 20 km leg
#: (flown here for 15 steps: on both engines the aircraft departs 0.42 s after a loiter ends, bank beyond 90 deg)
LOITER = Route(np.array([[2000.0, 1000.0], [22000.0, 1000.0]]), (139.0, 139.0), (None, 600.0), (0, 1),
               loiter_s=(5.0, 0.0))


@pytest.fixture(scope="module")
def airframe():
    return load_fixedwing_airframe("thesis-5.3")


def _sim(duration_s: float, faults=()) -> FixedWingSimSpec:
    return FixedWingSimSpec(FixedWingSimStart(100.0, -50.0, math.radians(30.0)), duration_s, 300.0,
                            faults=tuple(faults))


def _both(airframe, route: Route, law: str, duration_s: float, faults=()):
    """The reference step loop and the compiled pipeline's whole run, each on its engine's plant:
    [(completed, reached, trace, pipeline, plant)] for the reference then the compiled."""
    runs = []
    sim = _sim(duration_s, faults)
    for pipe_cls, plant_cls in ((FixedWingGncPipeline, SimulatedFixedWing), (CompiledFixedWingPipeline,
                                                                             CompiledFixedWing)):
        pipeline, plant = pipe_cls(FixedWingGncParams(airframe, law=law)), plant_cls(airframe, sim)
        n_steps = int(round(duration_s / plant.dt_s))
        trace = Trace(n_steps + 1, FIXEDWING.trace_columns())
        completed, reached, _ = _lockstep(plant, pipeline, route, trace, n_steps,
                                          lambda out, p=plant: FIXEDWING.trace_row(p, out),
                                          crashed=plant.crashed)
        runs.append((completed, reached, trace, pipeline, plant))
    return runs


def _assert_same(ref, com) -> None:
    """Every column bit-equal (NaN where the other's is), the same ending, the same waypoints reached; and
    the pipeline and plant where the step loop leaves them: the same truth, estimates and next output."""
    assert ref[2].names == com[2].names and len(ref[2]) == len(com[2])
    for column in ref[2].names:
        a, b = ref[2].column(column), com[2].column(column)
        assert np.array_equal(a, b, equal_nan=True), column
    assert ref[:2] == com[:2]
    (ref_pipe, ref_plant), (com_pipe, com_plant) = ref[3:], com[3:]
    assert ref_plant.truth() == com_plant.truth() and ref_plant.t_s == com_plant.t_s
    assert (ref_plant.crash_t_s, ref_plant.failure) == (com_plant.crash_t_s, com_plant.failure)
    assert ref_pipe.active == com_pipe.active
    ref_est, com_est = ref_pipe.fault_estimates(), com_pipe.fault_estimates()
    assert ref_est.keys() == com_est.keys() and all(ref_est[k] == com_est[k] for k in ref_est), (ref_est, com_est)
    if not ref_plant.crashed():
        nav = ref_plant.nav()
        assert nav == com_plant.nav()
        a, b = ref_pipe.step(nav, 0.02), com_pipe.step(nav, 0.02)
        assert (a.command, a.speed_cmd_mps, a.course_cmd_rad, a.altitude_cmd_m) == (
            b.command, b.speed_cmd_mps, b.course_cmd_rad, b.altitude_cmd_m)
        assert a.diag == b.diag


@pytest.mark.parametrize("law", LAWS)
def test_the_last_waypoint_passed_ends_the_run_where_the_step_loop_does(airframe, law: str) -> None:
    ref, com = _both(airframe, AHEAD, law, 30.0)
    _assert_same(ref, com)
    completed, reached, trace = com[:3]
    assert completed and reached == [(0, 17.28)] and len(trace) == 865
    # the finishing row: the route's last target, the cross-track of the last leg's end, the loiter circle's course
    assert trace.column("target_index")[-1] == 0.0 and np.isfinite(trace.column("xtrack_m")[-1])
    assert not com[3].follower.kernel_route()  # the follower knows the route is finished


@pytest.mark.parametrize("law", ["fw-lqr", "fw-mrac"])
def test_a_loiter_is_circled_then_the_next_leg_flown_as_the_step_loop_does(airframe, law: str) -> None:
    ref, com = _both(airframe, LOITER, law, 5.3)
    _assert_same(ref, com)
    completed, reached, trace = com[:3]
    assert not completed and not com[4].crashed() and reached == [(0, 0.0)] and len(trace) == 265
    # 5 s of station kept at the loiter circle (no cross-track: 0 m), then the leg to waypoint 1
    xtrack = trace.column("xtrack_m")
    assert np.all(xtrack[:250] == 0.0) and np.all(trace.column("target_index")[250:] == 1.0)


def test_a_held_route_end_completes_the_run_on_its_first_step_inside(airframe) -> None:
    held = Route(AHEAD.waypoints_ne, AHEAD.speeds_mps, AHEAD.acceptance_radii_m, AHEAD.mission_seq, hold_at_end=True)
    ref, com = _both(airframe, held, "fw-lqr", 30.0)
    _assert_same(ref, com)
    completed, reached, trace = com[:3]
    assert completed and reached == [(0, 17.28)] and len(trace) == 865
    assert com[3].active  # the pipeline circles the point held, as the reference's does


@pytest.mark.parametrize("law", LAWS)
def test_a_fault_onset_inside_the_run_needs_no_python(airframe, law: str) -> None:
    """The rudder stuck at -10 deg from 3 s and half the aileron's effectiveness lost from 6 s (rows of the
    plant's fault table, taken at their onsets inside the kernel): the same run, to the bit."""
    faults = (SurfaceFault("rudder", "stuck", 3.0, value=math.radians(-10.0)),
              SurfaceFault("aileron", "loe", 6.0, value=0.5))
    ref, com = _both(airframe, AHEAD, law, 12.0, faults)
    _assert_same(ref, com)
    rudder = com[2].column("rudder_rad")
    assert rudder[151] == pytest.approx(math.radians(-10.0), abs=1e-15)  # the first row after 3 s


def test_a_crash_ends_the_run_with_the_plants_reason(airframe) -> None:
    """An aileron outage at 1 s with the rudder stuck hard over at 1 s: the bank diverges past 90 deg."""
    faults = (SurfaceFault("rudder", "stuck", 1.0, value=math.radians(25.0)), SurfaceFault("aileron", "outage", 1.0))
    ref, com = _both(airframe, AHEAD, "fw-lqr", 60.0, faults)
    _assert_same(ref, com)
    plant = com[4]
    assert plant.crashed() and plant.failure.startswith("departed")
    assert com[2].column("t_s")[-1] == plant.crash_t_s and math.isnan(com[2].column("cmd_rudder")[-1])


def test_what_the_kernel_refuses_flies_on_the_step_loop(airframe) -> None:
    """A route with no leg (its only waypoint the start) is the reference follower's; the reference plant
    has no kernel state. ``fly`` flies nothing (None) and ``_lockstep`` steps them, as before."""
    sim = _sim(1.0)
    pipeline = CompiledFixedWingPipeline(FixedWingGncParams(airframe))
    on_start = Route(np.array([[100.0, -50.0]]), (139.0,), (None,), (0,))
    trace = Trace(51, FIXEDWING.trace_columns())
    assert pipeline.fly(CompiledFixedWing(airframe, sim), on_start, trace, 50) is None and len(trace) == 0
    assert pipeline.fly(SimulatedFixedWing(airframe, sim), AHEAD, trace, 50) is None and len(trace) == 0
    ref, com = _both(airframe, on_start, "fw-lqr", 1.0)
    _assert_same(ref, com)
    assert com[0] and com[1] == [(0, 0.0)] and len(com[2]) == 1


_PROBE = """
import json, sys
from dataclasses import replace
from pathlib import Path
from uvpilot.loading.missions import load_mission
from uvpilot.models.fixedwing import SurfaceFault
from uvpilot.kernels.warm import warm_kernels
mission = load_mission(Path(sys.argv[2]))
kind = mission.kind
if sys.argv[1] == "pipeline":  # a daemon's part: the pipeline, never the whole run
    kind.pipeline(kind.load_params(kind.params_name(mission)), mission)
    from uvpilot.kernels import fw_loop
    print(json.dumps(len(fw_loop.fly.signatures)))
    raise SystemExit
import importlib, pkgutil
from numba.core.registry import CPUDispatcher
import uvpilot.kernels as pkg
from uvpilot.sitl.inprocess import run_mission
warm_kernels()
from uvpilot.kernels import fw_loop
assert len(fw_loop.fly.signatures) == 1, fw_loop.fly.signatures  # one for both laws
mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
before = {k: len(v.signatures) for k, v in kernels.items()}
for law in ("fw-lqr", "fw-mrac"):
    m = replace(mission, kind_settings=replace(mission.kind_settings, law=law),
                sim=replace(mission.sim, duration_s=5.0, faults=(SurfaceFault("rudder", "stuck", 1.0),)))
    run_mission(m)
print(json.dumps({k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]}))
"""


@pytest.mark.parametrize(("role", "wanted"), [("pipeline", 0), ("sim", {})])
def test_the_whole_run_kernel_is_warmed_with_its_exact_signature_and_only_for_a_run(role: str, wanted) -> None:
    """In a fresh process: a daemon's pipeline loads the step kernels but not the whole-run kernel; after
    ``warm_kernels`` (one signature for every law) a run of each law (a fault on the way) compiles or loads
    nothing more."""
    done = subprocess.run([sys.executable, "-c", _PROBE, role, str(MISSIONS / "fixedwing-square.yaml")],
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1]) == wanted
