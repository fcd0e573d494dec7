"""The reference-twin test: every shipped USV mission flies the same trajectory on both engines (every
trace column within 1e-12; in practice to the bit), whether the compiled engine has both its parts
(one kernel call for the whole run) or only one (a compiled plant under a reference pipeline, or a
compiled pipeline over a reference plant, step by step); the part it does not compile is listed here
with its reason and flown on the reference.

Also the compiled pipeline's fall-backs inside a run (a route that keeps station) and its run-time
interface (a speed override, a retune) against the reference pipeline, step for step.
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import uvpilot
import uvpilot.shipped
from uvpilot.errors import MissionError
from uvpilot.control.params import ControlParams, HeadingControlParams
from uvpilot.guidance.params import AlosParams
from uvpilot.guidance.route import Route
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.usv.compiled_pipeline import (CompiledGncPipeline, compiled_pipeline_refusal,
                                                    make_usv_pipeline)
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv, compiled_plant_refusal
from uvpilot.vehicles.usv.kind import USV
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline
from uvpilot.vehicles.usv.plant import SimulatedUsv

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"

#: shipped USV missions the compiled engine does not wholly fly, and why (the plant's reason, the
#: pipeline's; None: that part is compiled): none since the 3dof plant takes the disturbances (the 4.3 and 3.2
#: missions' yaw moments and sway forces, constant and sine, now flown by the whole-run kernel)
NOT_COMPILED: dict[str, tuple[str | None, str | None]] = {}
#: made-up variants of shipped missions the compiled engine refuses: (mission, what is changed, the plant's reason)
REFUSED = [("thesis/lpv-scenario1.yaml", "a yaw disturbance on the LPV model", "disturbances (sim.disturbances) on "
            "dynamics lpv-178")]


def _usv_missions() -> list[str]:
    names = []
    for path in sorted(MISSIONS.glob("*.yaml")) + sorted(MISSIONS.glob("thesis/*.yaml")) + \
            sorted(MISSIONS.glob("campaigns/*.yaml")):
        try:
            mission = load_mission(path)
        except MissionError as exc:
            # fleets fly in the world (tests/test_fleet.py), on the kinds' default engines
            assert "fleet file" in str(exc)
            continue
        if mission.kind is USV:
            names.append(path.relative_to(MISSIONS).as_posix())
    return names


#: shipped missions that by design do not complete: at the thesis's amplitude the 3.2 vessel cannot hold the
#: line on the physical model (docs/thesis-deviations.md item 35, missions/thesis/sf-scenario1.yaml)
UNFINISHED = {"thesis/sf-scenario1.yaml", "thesis/sf-scenario2.yaml", "thesis/sf-scenario3.yaml"}

USV_MISSIONS = _usv_missions()
COMPILED = [m for m in USV_MISSIONS if m not in NOT_COMPILED]
#: missions with one compiled part, flown step by step beside its reference twin
HALF_COMPILED = sorted(m for m, why in NOT_COMPILED.items() if None in why)


def _engine(mission, engine: str):
    return replace(mission, sim=replace(mission.sim, engine=engine))


def test_the_lists_cover_every_shipped_usv_mission() -> None:
    assert set(NOT_COMPILED) <= set(USV_MISSIONS) and {name for name, _, _ in REFUSED} <= set(USV_MISSIONS)
    assert {"thesis/aftc-scenario2.yaml", "thesis/sf-scenario2.yaml"} <= set(COMPILED)  # disturbances: sines
    assert "thesis/alos-scenario1.yaml" in COMPILED and "lake-survey.yaml" in COMPILED
    assert "campaigns/usv-rudder.yaml" in COMPILED  # lpv-178 and adaptive-ftc: the rudder campaign's base
    assert {"thesis/lpv-scenario1.yaml", "thesis/lpv-scenario2-lqr.yaml"} <= set(COMPILED)  # the 4.4 laws


@pytest.mark.parametrize("name", COMPILED + HALF_COMPILED)
def test_compiled_and_reference_fly_the_same_trajectory(name: str) -> None:
    mission = load_mission(MISSIONS / name)
    params = USV.load_params(USV.params_name(mission))
    plant_why, pipeline_why = NOT_COMPILED.get(name, (None, None))
    assert isinstance(USV.plant(params, mission.sim), CompiledUsv) == (plant_why is None)
    assert isinstance(USV.pipeline(params, mission), CompiledGncPipeline) == (pipeline_why is None)
    ref = run_mission(_engine(mission, "reference"))
    com = run_mission(mission)  # compiled is the default
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace) > 1000
    for column in ref.trace.names:
        a, b = ref.trace.column(column), com.trace.column(column)
        assert np.array_equal(np.isnan(a), np.isnan(b)), column
        both = ~np.isnan(a)
        assert np.max(np.abs(a[both] - b[both]), initial=0.0) <= 1e-12, column
    assert ref.reached_at_s == com.reached_at_s
    untimed = {"wall_time_s": 0.0, "real_time_factor": 0.0}
    assert replace(ref.summary, **untimed) == replace(com.summary, **untimed)
    assert com.summary.completed == (name not in UNFINISHED)


@pytest.mark.parametrize("name, change, plant_why", REFUSED)
def test_what_the_compiled_engine_refuses_flies_on_the_reference(name: str, change: str, plant_why: str,
                                                                 caplog) -> None:
    from uvpilot.models.disturbance import DisturbanceSpec

    mission = load_mission(MISSIONS / name)
    mission = replace(mission, sim=replace(mission.sim, disturbances=(DisturbanceSpec("yaw", "constant", 0.1),)))
    params = USV.load_params(USV.params_name(mission))
    gnc = GncParams(vessel=params, guidance=mission.guidance, control=mission.control)
    assert compiled_pipeline_refusal(gnc) is None
    assert plant_why in compiled_plant_refusal(mission.sim), change
    with caplog.at_level("WARNING"):
        plant = USV.plant(params, mission.sim)
    assert type(plant) is SimulatedUsv and "reference engine" in caplog.text and plant_why in caplog.text
    with pytest.raises(ValueError, match="no compiled USV plant"):
        CompiledUsv(params, mission.sim)


def test_the_reference_engine_is_used_when_asked_for() -> None:
    mission = _engine(load_mission(MISSIONS / "thesis/alos-scenario1.yaml"), "reference")
    params = USV.load_params(USV.params_name(mission))
    assert type(USV.plant(params, mission.sim)) is SimulatedUsv
    assert type(USV.pipeline(params, mission)) is GncPipeline


def _fly(pipeline, plant, route, steps: int, events=None) -> list[tuple]:
    """Step a pipeline and a plant; each row what a log would keep of the step."""
    rows = []
    nav = plant.nav()
    pipeline.start(route, nav)
    for i in range(steps):
        if events and i in events:
            events[i](pipeline)
        out = pipeline.step(nav, plant.dt_s)
        g = out.guidance
        rows.append((out.command.steering, out.command.throttle, out.tau_r_nm, out.tau_u_n,
                     tuple(sorted(out.diag.items())),
                     None if g is None else (g.heading_cmd_rad, g.xtrack_m, g.reached, g.finished, g.target_index,
                                             g.keeping_station, g.wp_dist_m, g.along_track_remaining_m,
                                             tuple(sorted(g.diag.items())))))
        plant.step(out.command)
        nav = plant.nav()
    return rows


@pytest.fixture(scope="module")
def alos_mission():
    return load_mission(MISSIONS / "thesis/alos-scenario1.yaml")


def _pair(mission):
    vessel = load_vessel(mission.vessel)
    gnc = GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)
    return ((GncPipeline(gnc), SimulatedUsv(vessel, mission.sim)),
            (CompiledGncPipeline(gnc), CompiledUsv(vessel, mission.sim)))


def test_speed_override_and_retune_step_for_step(alos_mission) -> None:
    m = alos_mission
    route = USV.mission_route(m)
    retuned_g = replace(m.guidance, alos=AlosParams(k_o=50.0, kappa=1.0))
    retuned_c = replace(m.control, heading=replace(m.control.heading, omega_n_rad_s=0.9))
    events = {200: lambda p: p.set_speed(1.0), 900: lambda p: p.retune(retuned_g, retuned_c),
              1500: lambda p: p.set_speed(None), 2000: lambda p: p.resume_controllers()}
    (ref_p, ref_v), (com_p, com_v) = _pair(m)
    ref = _fly(ref_p, ref_v, route, 2600, events)
    com = _fly(com_p, com_v, route, 2600, events)
    assert ref == com
    assert com_p.speed_cmd_mps == ref_p.speed_cmd_mps == 1.5
    assert com_p.follower.law.params.k_o == 50.0  # the parameters live in the reference inside


def test_station_keeping_is_compiled_step_for_step(alos_mission) -> None:
    m = alos_mission
    base = USV.mission_route(m)
    route = replace(base, loiter_s=(20.0, 0.0, 0.0, 0.0), hold_at_end=True)  # WP1 is reached after ~35 s
    (ref_p, ref_v), (com_p, com_v) = _pair(m)
    com = _fly(com_p, com_v, route, 3000)
    assert com_p.reference_note is None  # flown on the kernels
    assert _fly(ref_p, ref_v, route, 3000) == com
    kept = [row[5] for row in com if row[5] is not None and row[5][5]]
    assert kept and any(g[3] is False for g in kept)  # it kept station at WP1, then went on


def _lockstep_both(mission, route, n_steps: int):
    from uvpilot.sitl.inprocess import _lockstep
    from uvpilot.sitl.trace import Trace

    runs = []
    for (pipeline, plant) in _pair(mission):
        trace = Trace(n_steps + 1, USV.trace_columns())
        completed, reached, _ = _lockstep(plant, pipeline, route, trace, n_steps,
                                          lambda out, v=plant: USV.trace_row(v, out), crashed=lambda: False)
        runs.append((completed, reached, trace))
    return runs


def test_a_whole_compiled_run_with_loiters_and_a_held_end_is_the_reference_run(alos_mission) -> None:
    # the start is WP0 itself with a loiter (kept from the first step), a loiter at WP2, a held end
    route = Route(np.array([[0.0, 0.0], [40.0, 24.0], [30.0, 90.0], [80.0, 100.0], [80.0, 170.0]]),
                  speeds_mps=(1.5,) * 5, acceptance_radii_m=(None, None, 4.0, None, None), mission_seq=tuple(range(5)),
                  loiter_s=(5.0, 0.0, 10.0, 0.0, 0.0), hold_at_end=True)
    (ref_done, ref_reached, ref_trace), (com_done, com_reached, com_trace) = _lockstep_both(alos_mission, route, 20000)
    assert ref_done and com_done and ref_reached == com_reached and [i for i, _ in com_reached] == [0, 1, 2, 3, 4]
    assert ref_reached[0][1] == 0.0  # the start's waypoint: reached on the first step
    assert len(ref_trace) == len(com_trace)
    for column in ref_trace.names:
        assert np.array_equal(ref_trace.column(column), com_trace.column(column), equal_nan=True), column


def test_a_non_finite_navigation_state_holds_the_last_command(alos_mission) -> None:
    (ref_p, ref_v), (com_p, com_v) = _pair(alos_mission)
    route = USV.mission_route(alos_mission)
    for p, v in ((ref_p, ref_v), (com_p, com_v)):
        _fly(p, v, route, 50)
    bad = replace(com_v.nav(), north_m=math.nan)
    a, b = ref_p.step(bad, 0.02), com_p.step(bad, 0.02)
    assert (a.command, a.nav_valid, a.diag) == (b.command, b.nav_valid, b.diag) and not b.nav_valid


def test_every_usv_control_law_has_a_compiled_twin() -> None:
    from uvpilot.control.tracking import CONTROLLERS

    vessel = load_vessel("thesis-3.2")
    for law in CONTROLLERS:
        gnc = GncParams(vessel=vessel, control=ControlParams(law=law, heading=HeadingControlParams()))
        assert compiled_pipeline_refusal(gnc) is None, law
    gnc = GncParams(vessel=vessel, control=ControlParams(law="sf-controller-3", heading=HeadingControlParams()))
    assert type(make_usv_pipeline(gnc)) is CompiledGncPipeline
    assert type(make_usv_pipeline(gnc, "reference")) is GncPipeline


def test_the_per_step_twin_flies_a_whole_mission_as_the_reference(alos_mission) -> None:
    # uvpilot sim flies the compiled pair in one kernel call; the daemon and the world step them one at a time
    (ref_p, ref_v), (com_p, com_v) = _pair(alos_mission)
    route = USV.mission_route(alos_mission)
    com = _fly(com_p, com_v, route, 8000)
    assert not com_p.active and any(row[5] is not None and row[5][3] for row in com)  # finished within 160 s
    assert _fly(ref_p, ref_v, route, 8000) == com


def test_a_compiled_pipeline_flies_a_reference_plant_step_by_step(alos_mission) -> None:
    from uvpilot.models.waves import WaveParams

    waves = WaveParams(gain=0.5, omega0_rad_s=0.8, zeta=0.1, noise_std=1.0, surge_n=0.2, sway_n=0.3, yaw_nm=0.01)
    mission = replace(alos_mission, sim=replace(alos_mission.sim, waves=waves, duration_s=60.0))
    params = USV.load_params(USV.params_name(mission))
    assert type(USV.plant(params, mission.sim)) is SimulatedUsv
    assert type(USV.pipeline(params, mission)) is CompiledGncPipeline
    ref = run_mission(_engine(mission, "reference"))
    com = run_mission(mission)
    assert len(ref.trace) == len(com.trace) == 3000
    for column in ref.trace.names:
        assert np.array_equal(ref.trace.column(column), com.trace.column(column), equal_nan=True), column


def test_the_kernel_cache_is_the_user_cache_directory(monkeypatch, tmp_path) -> None:
    import uvpilot.kernels.jit  # noqa: F401 - what puts the locator in place (a process that steps only kernels
    # built ahead of time never imports it, and this test may be its worker's first to touch the kernels)
    from uvpilot.kernels.cache import kernel_cache_dir, kernel_sources_digest
    from uvpilot.kernels.cache_locator import KernelCacheLocator

    digest = kernel_sources_digest()
    # this session's: under the cache tests/conftest.py set (which its children inherit), never the source tree
    here = Path(KernelCacheLocator.directory)
    assert here == kernel_cache_dir() and here.is_relative_to(Path(os.environ["XDG_CACHE_HOME"]))
    assert Path(uvpilot.__file__).parent not in here.parents
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert kernel_cache_dir() == tmp_path / "uvpilot" / "kernels" / digest
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/dir")  # ignored, as the XDG specification says
    assert kernel_cache_dir() == Path.home() / ".cache" / "uvpilot" / "kernels" / digest
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))  # numba's own variable wins
    assert kernel_cache_dir() == tmp_path / "numba" / "uvpilot" / "kernels" / digest


def test_a_kernel_is_filed_in_the_kernel_cache_directory_wherever_its_source_lives(tmp_path) -> None:
    # numba's own locator would file it under a hash of the source directory's path: a wheel or another
    # clone of the same sources would compile everything again
    from uvpilot.kernels import scalar
    from uvpilot.kernels.cache_locator import KernelCacheLocator

    here = KernelCacheLocator.from_function(scalar.clip.py_func, scalar.__file__)
    assert here is not None and here.get_cache_path() == KernelCacheLocator.directory
    copy = tmp_path / "uvpilot" / "kernels" / "scalar.py"
    copy.parent.mkdir(parents=True)
    copy.write_bytes(Path(scalar.__file__).read_bytes())
    # a copy elsewhere is not one of this installation's kernels: numba's own locators take it
    assert KernelCacheLocator.from_function(scalar.clip.py_func, str(copy)) is None
    assert type(scalar.clip._cache._impl.locator) is KernelCacheLocator  # the one numba chose at decoration
    assert here.get_source_stamp() == scalar.clip._cache._impl.locator.get_source_stamp()


def test_the_kernel_cache_directory_changes_with_any_kernel_source(tmp_path, monkeypatch) -> None:
    # a caller's cached code has its callees of other modules compiled in: an edit of any kernel module
    # must move the cache (numba itself would only see the caller's own file unchanged)
    import shutil

    from uvpilot.kernels import cache

    kernels = Path(cache.__file__).parent
    installed = cache.kernel_sources_digest()
    copy = tmp_path / "kernels"
    shutil.copytree(kernels, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(cache, "__file__", str(copy / "cache.py"))
    same = cache.kernel_sources_digest()
    assert same == installed and len(same) == 16  # the same sources anywhere: the same directory
    (copy / "lpv_ftc.py").write_text((copy / "lpv_ftc.py").read_text() + "\n# an edit\n")
    assert cache.kernel_sources_digest() != same
    (copy / "lpv_ftc.py").write_text((kernels / "lpv_ftc.py").read_text())
    assert cache.kernel_sources_digest() == same


def test_a_route_with_no_leg_flies_on_the_reference_inside(alos_mission, caplog) -> None:
    # every waypoint on the start: done at once, holding the heading (PathFollower._no_path_output)
    route = Route(np.array([[0.0, 0.0]]), speeds_mps=(1.5,), acceptance_radii_m=(None,), mission_seq=(0,))
    (ref_p, ref_v), (com_p, com_v) = _pair(alos_mission)
    with caplog.at_level("INFO"):
        com = _fly(com_p, com_v, route, 5)
    assert "no leg" in com_p.reference_note and "reference pipeline" in caplog.text
    assert _fly(ref_p, ref_v, route, 5) == com and com[0][5][3]  # finished on the first step


def test_a_cold_or_stale_kernel_cache_is_seen_and_announced(monkeypatch, tmp_path, caplog) -> None:
    import uvpilot.kernels.warm as warm
    from uvpilot.kernels import cache
    from uvpilot.kernels.cache_locator import KernelCacheLocator
    from uvpilot.vehicles import kernel_warmup
    from uvpilot.vehicles.kernel_warmup import WARM_PARTS, warm_announced

    assert set(WARM_PARTS) == {*warm.PART_NAMES, "all"}  # the names a caller checks without numba
    assert "fleet" not in warm.AHEAD_OF_TIME  # a part warmed only: its mark alone says it is cached
    monkeypatch.setattr(KernelCacheLocator, "directory", str(tmp_path))
    warmed: list[str] = []  # the warm-ups themselves are not run here (they would compile into tmp_path)
    monkeypatch.setattr(warm, "_PARTS", {name: lambda name=name: warmed.append(name) for name in warm.PART_NAMES})
    assert not warm.kernels_cached() and not warm.part_cached("gnc")  # empty
    warm.warm_part("fleet")
    assert warmed == ["fleet"]
    assert warm.part_cached("fleet") and not warm.part_cached("gnc") and not warm.kernels_cached()
    for part in warm.PART_NAMES:
        warm.warm_part(part)
    assert warm.kernels_cached()
    monkeypatch.setattr(cache, "kernel_sources_digest", lambda: "0123456789abcdef")  # the sources changed
    monkeypatch.setattr(warm, "kernel_sources_digest", cache.kernel_sources_digest)
    assert not warm.part_cached("fleet") and not warm.kernels_cached()
    with pytest.raises(ValueError, match="kernel part must be one of gnc, plant"):
        warm.warm_part("gcn")
    monkeypatch.setattr(kernel_warmup, "_loaded", lambda part: False)  # as in a process that loaded none yet
    with caplog.at_level("WARNING"):
        warm_announced(logging.getLogger("test"), "fleet")
    assert "compiling the GNC kernels" in caplog.text and "ready in" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING"):
        warm_announced(logging.getLogger("test"), "fleet")  # marked by the call before: no compile said
    assert "compiling" not in caplog.text


def test_the_compiled_actuators_tell_what_the_reference_ones_do() -> None:
    """``plant.rudder`` / ``plant.thruster`` (position, output, saturated, rate-saturated), which the campaign
    metrics read, step for step through the lake survey's rudder fault (60-200 s) under a square-wave demand."""
    from uvpilot.models.signals import ActuatorCommand

    mission = load_mission(MISSIONS / "lake-survey.yaml")
    params = USV.load_params(USV.params_name(mission))
    ref, com = SimulatedUsv(params, mission.sim), CompiledUsv(params, mission.sim)
    seen_rate_limit = seen_fault = False
    for k in range(4000):  # 80 s: past the fault's onset at 60 s
        # full steering one way and the other every 2 s: a step the 30 N/s rate limit holds back
        cmd = ActuatorCommand(steering=1.0 if (k // 100) % 2 else -1.0, throttle=0.6 + 0.4 * math.sin(0.01 * k))
        ref.step(cmd)
        com.step(cmd)
        for a, b in ((ref.rudder, com.rudder), (ref.thruster, com.thruster)):
            assert (a.position, a.output, a.saturated, a.rate_saturated) == \
                (b.position, b.output, b.saturated, b.rate_saturated), k
        seen_rate_limit |= com.rudder.rate_saturated
        seen_fault |= com.rudder.output != com.rudder.position
    assert seen_rate_limit and seen_fault  # the comparison met both the rate limit and the fault


_WARM_THEN_FLY = """
import json, sys
from pathlib import Path
import numba
from numba.core.registry import CPUDispatcher
import uvpilot.kernels as pkg
from uvpilot.kernels.warm import warm_kernels
import importlib, pkgutil

warm_kernels()
mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
before = {k: len(v.signatures) for k, v in kernels.items()}

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
from uvpilot.vehicles.usv.pipeline import GncParams
from uvpilot.kernels import usv_plant

for name in sys.argv[1:]:
    mission = load_mission(Path(name))
    vessel = load_vessel(mission.vessel)
    pipe = CompiledGncPipeline(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
    plant = CompiledUsv(vessel, mission.sim, kernels=usv_plant)  # numba's, not those built ahead of time
    nav = plant.nav()
    pipe.start(mission.route(), nav)
    for _ in range(500):
        out = pipe.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
print(json.dumps({k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]}))
"""


def test_warming_compiles_every_signature_a_loop_stepped_from_python_calls() -> None:
    """A daemon warms the kernels before its loop (:func:`uvpilot.kernels.warm.warm_kernels`); its first GNC
    step must then find compiled code. In a fresh process: warm, then step the compiled pipeline and plant
    from Python on a straight-line and a Hermite mission and on the two 4.4 laws (scheduled, fixed gain); no
    kernel may gain a signature (a compile)."""
    import json
    import subprocess
    import sys

    missions = [str(MISSIONS / "lake-survey.yaml"), str(MISSIONS / "thesis" / "alos-scenario1.yaml"),
                str(MISSIONS / "thesis" / "lpv-scenario2.yaml"), str(MISSIONS / "thesis" / "lpv-scenario1-lqr.yaml")]
    done = subprocess.run([sys.executable, "-c", _WARM_THEN_FLY, *missions], capture_output=True, text=True,
                          timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {}


def test_the_adaptive_ftc_pipeline_steps_as_the_reference_with_its_fault_telemetry() -> None:
    """Thesis 4.3.3 scenario 1 (a 0.2 N m yaw-moment fault from 20 s to 100 s, as a disturbance: the plant
    is the reference's) step for step: the command, the moments, every diagnostic (f_hat, u_bc, u_ad, e,
    the flags) and the fault telemetry (FTC_F_YAW, DET_RUD, ISO_RUD) equal the reference pipeline's; the
    fault is detected while it acts and cleared after it."""
    mission = load_mission(MISSIONS / "thesis/aftc-scenario1.yaml")
    vessel = load_vessel(mission.vessel)
    gnc = GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)
    ref_p, com_p = GncPipeline(gnc), CompiledGncPipeline(gnc)
    ref_v, com_v = SimulatedUsv(vessel, mission.sim), SimulatedUsv(vessel, mission.sim)
    route = USV.mission_route(mission)
    assert com_p.fault_estimates().keys() == ref_p.fault_estimates().keys()
    ref_p.start(route, ref_v.nav())
    com_p.start(route, com_v.nav())
    detected_at = []
    for k in range(7500):  # 150 s
        a, b = ref_p.step(ref_v.nav(), 0.02), com_p.step(com_v.nav(), 0.02)
        assert (a.command, a.tau_r_nm, a.tau_u_n) == (b.command, b.tau_r_nm, b.tau_u_n), k
        assert a.diag == b.diag, k
        fa, fb = ref_p.fault_estimates(), com_p.fault_estimates()
        assert fa == fb, k
        detected_at.append(fb["DET_RUD"] == 1.0)
        ref_v.step(a.command)
        com_v.step(b.command)
    on = [k for k, d in enumerate(detected_at) if d]
    assert on and 20.0 < on[0] * 0.02 < 25.0 and on[-1] * 0.02 > 100.0 and not detected_at[-1]
