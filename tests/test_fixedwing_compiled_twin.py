"""The fixed-wing reference twin: every shipped fixed-wing mission flies the same trajectory on both engines
(every trace column within 1e-12; in practice to the bit), what the compiled engine does not cover is
refused with its reason and flies on the reference, and the kernels agree with the Python they repeat.

Every shipped fixed-wing mission compiles, plant and pipeline (fw-lqr, fw-mrac, fw-mrac-classic); the
one part of a fixed-wing world with no twin is sensor noise (``sim.noise``), which only the formation
fleets of 5.3.1's scenario 3 use.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

import uvpilot.shipped
from uvpilot.control.fixedwing_lqr import FwLqrServo
from uvpilot.errors import MissionError
from uvpilot.guidance.route import Route
from uvpilot.kernels import fw_lqr as kl
from uvpilot.kernels import fw_plant as kp
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.loading.missions import load_mission
from uvpilot.models.fixedwing import Surfaces, SurfaceFault
from uvpilot.models.signals import NavState
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.compiled_pipeline import (CompiledFixedWingPipeline, compiled_pipeline_refusal,
                                                          make_fixedwing_pipeline)
from uvpilot.vehicles.fixedwing.compiled_guidance import CompiledPathFollower
from uvpilot.vehicles.fixedwing.compiled_plant import CompiledFixedWing, CompiledSurfaces, compiled_plant_refusal
from uvpilot.vehicles.fixedwing.kind import FIXEDWING
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline, state_from_nav
from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing
from uvpilot.vehicles.fixedwing.schema import FixedWingNoise, FixedWingSimSpec, FixedWingSimStart

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"

#: shipped fixed-wing missions the compiled engine does not fly, and why: none (every law and world compiles)
NOT_COMPILED: dict[str, str] = {}


def _fixedwing_missions() -> list[str]:
    names = []
    for path in sorted(MISSIONS.glob("*.yaml")) + sorted(MISSIONS.glob("thesis/*.yaml")):
        try:
            mission = load_mission(path)
        except MissionError as exc:
            assert "fleet file" in str(exc)  # fleets fly in the world, on the kinds' default engines
            continue
        if mission.kind is FIXEDWING:
            names.append(path.relative_to(MISSIONS).as_posix())
    return names


FIXEDWING_MISSIONS = _fixedwing_missions()


def _engine(mission, engine: str):
    return replace(mission, sim=replace(mission.sim, engine=engine))


@pytest.fixture(scope="module")
def airframe():
    return load_fixedwing_airframe("thesis-5.3")


COMPILED = [m for m in FIXEDWING_MISSIONS if m not in NOT_COMPILED]


def test_the_list_covers_every_shipped_fixedwing_mission() -> None:
    assert set(NOT_COMPILED) <= set(FIXEDWING_MISSIONS)
    assert {"fixedwing-square.yaml", "thesis/fixedwing-rudder-stuck-lqr.yaml", "thesis/fixedwing-rudder-stuck.yaml",
            "thesis/fixedwing-rudder-stuck-classic.yaml"} <= set(COMPILED)


def _same_runs(ref, com, min_rows: int) -> None:
    """Every trace column within 1e-12 (NaN where the other's is), the same waypoints reached, the same summary."""
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace) > min_rows
    for column in ref.trace.names:
        a, b = ref.trace.column(column), com.trace.column(column)
        assert np.array_equal(np.isnan(a), np.isnan(b)), column
        both = ~np.isnan(a)
        assert np.max(np.abs(a[both] - b[both]), initial=0.0) <= 1e-12, column
    assert ref.reached_at_s == com.reached_at_s
    untimed = {"wall_time_s": 0.0, "real_time_factor": 0.0}
    assert replace(ref.summary, **untimed) == replace(com.summary, **untimed)


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_and_reference_fly_the_same_trajectory(name: str) -> None:
    mission = load_mission(MISSIONS / name)
    params = FIXEDWING.load_params(FIXEDWING.params_name(mission))
    assert isinstance(FIXEDWING.plant(params, mission.sim), CompiledFixedWing)
    pipeline = FIXEDWING.pipeline(params, mission)
    assert isinstance(pipeline, CompiledFixedWingPipeline) and isinstance(pipeline.follower, CompiledPathFollower)
    # the square flies 28,656 steps; the stuck rudder departs the aircraft 0.28 s after its onset at 10 s
    _same_runs(run_mission(_engine(mission, "reference")), run_mission(mission), 500)  # compiled is the default


@pytest.mark.parametrize("law", ["fw-mrac", "fw-mrac-classic"])
def test_the_adaptive_laws_fly_a_long_faulty_route_the_same_on_both_engines(law: str) -> None:
    """The shipped adaptive cases end 0.28 s after their fault; this flies 80 s of adaptation after half the
    aileron's effectiveness is lost at 60 s, then the square's first turn (waypoint 0 reached at 139.58 s),
    where the inputs saturate and the aircraft departs (bank beyond 90 deg at 139.96 s) on both engines."""
    mission = load_mission(MISSIONS / "fixedwing-square.yaml")
    mission = replace(mission, kind_settings=replace(mission.kind_settings, law=law),
                      sim=replace(mission.sim, duration_s=200.0,
                                  faults=(SurfaceFault("aileron", "loe", 60.0, value=0.5),)))
    ref, com = run_mission(_engine(mission, "reference")), run_mission(mission)
    _same_runs(ref, com, 6900)
    assert ref.reached_at_s == [(0, 139.58)] and "bank beyond 90 deg" in com.summary.failure


def test_a_whole_run_is_flown_by_the_compiled_pipeline_only_on_the_compiled_plant() -> None:
    """``uvpilot sim`` hands a compiled pipeline the whole run (``fly``: rows without a mapping each); with the
    reference plant it declines and the step loop flies it. The rows are the step loop's (the twin runs above)."""
    mission = load_mission(MISSIONS / "fixedwing-square.yaml")
    params = FIXEDWING.load_params(FIXEDWING.params_name(mission))
    short = replace(mission.sim, duration_s=2.0)
    pipeline = FIXEDWING.pipeline(params, mission)
    trace = Trace(101, FIXEDWING.trace_columns())
    assert pipeline.fly(SimulatedFixedWing(params, short), mission.route(), trace, 100) is None and len(trace) == 0
    completed, reached = pipeline.fly(CompiledFixedWing(params, short), mission.route(), trace, 100)
    assert (completed, reached, len(trace)) == (False, [], 100)
    assert trace.column("t_s")[-1] == pytest.approx(1.98) and np.all(np.isfinite(trace.column("cmd_aileron")))


def test_a_law_without_a_twin_is_refused(airframe) -> None:
    gnc = FixedWingGncParams(airframe, law="fw-lqr")
    assert compiled_pipeline_refusal(gnc) is None
    other = replace(gnc, law="fw-other")
    assert "fw-other has no compiled twin" in compiled_pipeline_refusal(other)
    with pytest.raises(ValueError, match="no compiled fixed-wing GNC pipeline"):
        CompiledFixedWingPipeline(other)


def test_sensor_noise_is_refused_by_the_compiled_plant(airframe, caplog) -> None:
    sim = FixedWingSimSpec(FixedWingSimStart(), 10.0, 300.0, noise=FixedWingNoise(0.05, 0.001))
    assert "noise" in compiled_plant_refusal(sim)
    with caplog.at_level("WARNING"):
        plant = FIXEDWING.plant(airframe, sim)
    assert type(plant) is SimulatedFixedWing and "reference engine" in caplog.text
    with pytest.raises(ValueError, match="no compiled fixed-wing plant"):
        CompiledFixedWing(airframe, sim)


def test_the_reference_engine_is_used_when_asked_for() -> None:
    mission = _engine(load_mission(MISSIONS / "fixedwing-square.yaml"), "reference")
    params = FIXEDWING.load_params(FIXEDWING.params_name(mission))
    assert type(FIXEDWING.plant(params, mission.sim)) is SimulatedFixedWing
    assert type(FIXEDWING.pipeline(params, mission)) is FixedWingGncPipeline
    with pytest.raises(ValueError, match="engine"):
        make_fixedwing_pipeline(FixedWingGncParams(params), "fast")


def test_a_mission_reads_and_checks_sim_engine(tmp_path) -> None:
    text = (MISSIONS / "fixedwing-square.yaml").read_text().replace("  dt_s: 0.02", "  dt_s: 0.02\n  engine: reference")
    (tmp_path / "m.yaml").write_text(text)
    assert load_mission(tmp_path / "m.yaml").sim.engine == "reference"
    (tmp_path / "bad.yaml").write_text(text.replace("engine: reference", "engine: turbo"))
    with pytest.raises(MissionError, match="engine"):
        load_mission(tmp_path / "bad.yaml")


# ---------------------------------------------------------------- the kernels against the reference

def test_surfaces_rate_and_amplitude_limits_by_hand(airframe) -> None:
    """60 deg/s on the elevator over 20 ms moves it 1.2 deg; a stuck value beyond +-25 deg is held at 25 deg."""
    s = CompiledSurfaces(airframe, [SurfaceFault("rudder", "stuck", 0.0, value=math.radians(40.0))])
    u = s.step(0.02, 0.0, np.array([1.0, 0.0, 0.0, 0.0]))
    assert u[0] == pytest.approx(math.radians(1.2), rel=1e-15)
    assert u[3] == pytest.approx(math.radians(25.0), rel=1e-15)


FAULT_CASES = [
    (),
    (SurfaceFault("aileron", "stuck", 0.3),),                      # where it is at 0.3 s
    (SurfaceFault("rudder", "stuck", 0.1, value=math.radians(-10.0)),),
    (SurfaceFault("elevator", "loe", 0.2, 0.6, value=0.4), SurfaceFault("throttle", "floating", 0.1)),
    (SurfaceFault("aileron", "outage", 0.25), SurfaceFault("aileron", "loe", 0.0, value=0.5)),
]


@pytest.mark.parametrize("faults", FAULT_CASES)
def test_the_surfaces_kernel_is_the_reference_bit_for_bit(airframe, faults) -> None:
    ref, com = Surfaces(airframe, faults), CompiledSurfaces(airframe, faults)
    rng = np.random.default_rng(3)
    for k in range(60):
        cmd = rng.uniform(-0.6, 0.6, 4)
        a, b = ref.step(0.02, k * 0.02, cmd), com.step(0.02, k * 0.02, cmd)
        assert np.array_equal(a, b) and np.array_equal(ref.position, com.position), k
        assert np.array_equal(ref.saturated(), com.saturated()) and np.array_equal(ref.powered(k * 0.02),
                                                                                     com.powered(k * 0.02))
    with pytest.raises(ValueError, match="finite"):
        com.step(0.02, 0.0, np.array([0.0, math.nan, 0.0, 0.0]))


def _plants(airframe, faults=()):
    sim = FixedWingSimSpec(FixedWingSimStart(100.0, -50.0, math.radians(30.0)), 60.0, 300.0, faults=tuple(faults))
    return SimulatedFixedWing(airframe, sim), CompiledFixedWing(airframe, sim)


def test_the_plant_steps_reports_and_injects_failures_as_the_reference(airframe) -> None:
    ref, com = _plants(airframe, [SurfaceFault("elevator", "loe", 0.5, value=0.3)])
    servo = mavlink2.FAILURE_UNIT_SYSTEM_SERVO
    events = {20: (servo, mavlink2.FAILURE_TYPE_STUCK, 1), 40: (servo, mavlink2.FAILURE_TYPE_OK, 1),
              45: (servo, mavlink2.FAILURE_TYPE_OFF, 3), 60: (mavlink2.FAILURE_UNIT_SYSTEM_MOTOR,
                                                              mavlink2.FAILURE_TYPE_STUCK, 1)}
    for k in range(120):
        if k in events:
            ref.inject_failure(events[k])
            com.inject_failure(events[k])
        cmd = SurfaceCommand(0.05 * math.sin(0.1 * k), 0.1, 0.02 * math.cos(0.07 * k), -0.03)
        ref.step(cmd)
        com.step(cmd)
        assert ref.nav() == com.nav(), k
        assert ref.truth() == com.truth() and ref.servo_output_us() == com.servo_output_us(), k
        assert ref.fault_active() == com.fault_active() and ref.position_ned_m() == com.position_ned_m()


def test_the_plant_crashes_as_the_reference_does(airframe) -> None:
    ref, com = _plants(airframe)
    full_aileron = SurfaceCommand(0.0, 0.0, 1.0, 0.0)
    for _ in range(1000):
        ref.step(full_aileron)
        com.step(full_aileron)
        if ref.crashed():
            break
    assert ref.crashed() and com.crashed() and (ref.crash_t_s, ref.failure) == (com.crash_t_s, com.failure)
    assert "bank beyond 90 deg" in com.failure
    t = com.t_s
    com.step(full_aileron)  # after a crash only the clock runs
    assert com.t_s == pytest.approx(t + 0.02) and com.truth().x == ref.truth().x


def test_the_lqr_kernel_is_the_reference_law_bit_for_bit(airframe) -> None:
    law = FwLqrServo(airframe, 0.02)
    c = law.params.clip
    neg_k = np.ascontiguousarray(-law.K)
    clip_p = kl.clip_params(c.course_error_limit_rad, c.altitude_error_limit_m, c.speed_error_limit_mps)
    z = np.zeros(3)
    xa, u, cmd, diag = np.zeros(13), np.zeros(4), np.zeros(4), np.zeros(kl.N_DIAG)
    limits = np.ascontiguousarray(airframe.input_limits)
    rng = np.random.default_rng(5)
    for k in range(200):  # small and large errors: the clips and the saturation both engaged and not
        scale = 0.02 if k % 2 else 0.5
        nav = NavState(k * 0.02, 0.0, 0.0, -300.0 + 30 * scale * rng.normal(), 139.0 + 5 * rng.normal(),
                       20 * rng.normal(), 3 * scale * rng.normal(), *(scale * rng.normal(size=6))).wire_rounded()
        ref_cmd = (139.0 + 4 * rng.normal(), rng.uniform(-math.pi, math.pi), 300.0)
        reference = np.array([ref_cmd[0] - airframe.trim_speed_mps, ref_cmd[1], ref_cmd[2]])
        u_ref, d_ref = law.step(0.02, state_from_nav(nav, airframe.trim_speed_mps), reference)
        kl.lqr_step(neg_k, z, clip_p, limits, airframe.trim_speed_mps, 0.02, nav.vn_mps, nav.ve_mps, nav.vd_mps,
                    nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s, nav.pitch_rate_rad_s,
                    nav.yaw_rate_rad_s, nav.down_m, reference[0], reference[1], reference[2], xa, u, cmd, diag)
        assert np.array_equal(u, u_ref) and np.array_equal(z, law.z), k
        assert dict(zip(kl.DIAG_KEYS, diag.tolist())) == d_ref, k
        wire = SurfaceCommand.from_rad(u_ref, airframe.input_limits).wire_rounded()
        assert tuple(cmd.tolist()) == (wire.elevator, wire.throttle, wire.aileron, wire.rudder), k


SQUARE_LEGS = Route(np.array([[0.0, 20000.0], [-20000.0, 20000.0]]), (139.0, 139.0), (None, None), (0, 1))


def _fly_both(airframe, script, law: str, route: Route = SQUARE_LEGS, steps: int = 400) -> list:
    """Step the reference and compiled pipelines (each on its own engine's plant) through ``script``:
    a dict step -> action(pipeline, nav); every step's output (command, references, diagnostics, demand,
    guidance fields, fault estimates) equal. Returns the reference's rows."""
    runs = []
    for pipe_cls, plant in zip((FixedWingGncPipeline, CompiledFixedWingPipeline), _plants(airframe)):
        pipe = pipe_cls(FixedWingGncParams(airframe, law=law))
        nav = plant.nav()
        pipe.start(route, nav)
        rows = []
        for k in range(steps):
            out = script[k](pipe, nav) if k in script else pipe.step(nav, plant.dt_s)
            g = out.guidance
            full = None if g is None else (g.full() if hasattr(g, "full") else g)
            rows.append((out.command, out.speed_cmd_mps, out.course_cmd_rad, out.altitude_cmd_m, out.diag,
                         tuple(np.asarray(out.u_rad).tolist()), pipe.active, pipe.following, pipe.fault_estimates(),
                         full))
            plant.step(out.command)
            nav = plant.nav()
        runs.append(rows)
    for k, (a, b) in enumerate(zip(*runs)):
        assert a == b, k
    return runs[0]


@pytest.mark.parametrize("law", ["fw-lqr", "fw-mrac", "fw-mrac-classic"])
def test_the_pipeline_stops_loiters_and_follows_as_the_reference(airframe, law: str) -> None:
    """Step for step: a speed override, a stop (a loiter about where it is), a resume after a gap (the
    integrals and the adaptive state restart), then formation references; every output equal."""
    def speed(pipe, nav):
        pipe.set_speed(150.0)
        return pipe.step(nav, 0.02)

    def stop(pipe, nav):
        pipe.stop()
        return pipe.step(nav, 0.02)

    def follow(pipe, nav):
        pipe.start_follow(nav)
        return pipe.follow(nav, 0.02, 140.0, 0.01)

    def resume(pipe, nav):
        pipe.resume_controllers()
        return pipe.step(nav, 0.02)

    script = {50: speed, 120: stop, 200: resume, 260: follow}
    script.update({k: (lambda pipe, nav: pipe.follow(nav, 0.02, 140.0, 0.01)) for k in range(261, 400)})
    _fly_both(airframe, script, law)


def test_loiters_a_route_with_no_leg_and_the_route_end_fly_as_the_reference(airframe) -> None:
    """Station kept for a 5 s loiter at a waypoint inside the 4 km loiter radius from the first step, then
    the next leg; a last waypoint passed (its 600 m circle entered at step 864: 17.3 s for the 2.5 km to it
    at 139 m/s), after which the pipeline circles it; a route whose only waypoint is the start (no leg: the
    reference follower inside the compiled one). Every step equal on both engines."""
    loiter = Route(np.array([[2000.0, 1000.0], [22000.0, 1000.0]]), (139.0, 139.0), (None, 600.0), (0, 1),
                   loiter_s=(5.0, 0.0))
    rows = _fly_both(airframe, {}, "fw-lqr", loiter, 270)
    assert rows[0][-1].keeping_station and rows[0][-1].reached == (0,)
    assert rows[249][-1].keeping_station and not rows[250][-1].keeping_station  # 5 s = 250 steps
    ahead = Route(np.array([[2698.0, 1450.0]]), (139.0,), (600.0,), (0,))  # 2.6 km along the start heading
    rows = _fly_both(airframe, {}, "fw-lqr", ahead, 1200)
    assert rows[864][-1].finished and rows[864][-1].reached == (0,) and not rows[863][-1].finished
    assert all(r[-1] is None and r[6] for r in rows[865:])  # circling the last waypoint (active, no guidance)
    on_start = Route(np.array([[100.0, -50.0]]), (139.0,), (None,), (0,))
    rows = _fly_both(airframe, {}, "fw-lqr", on_start, 50)
    assert rows[0][-1].finished and rows[0][-1].reached == (0,)


def test_an_invalid_navigation_holds_the_last_command(airframe) -> None:
    pipe = CompiledFixedWingPipeline(FixedWingGncParams(airframe))
    plant = CompiledFixedWing(airframe, FixedWingSimSpec(FixedWingSimStart(), 60.0, 300.0))
    nav = plant.nav()
    pipe.start(Route(np.array([[0.0, 20000.0]]), (139.0,), (None,), (0,)), nav)
    first = pipe.step(nav, 0.02)
    held = pipe.step(replace(nav, vn_mps=math.nan), 0.02)
    assert held.nav_valid is False and held.command == first.command


_WARM_THEN_FLY = """
import json, sys
import importlib, pkgutil
from pathlib import Path
from numba.core.registry import CPUDispatcher
import numpy as np
from pymavlink.dialects.v20 import common as mavlink2
import uvpilot.kernels as pkg
from uvpilot.kernels import aot
from uvpilot.models.fixedwing import SurfaceFault
from uvpilot.kernels.warm import warm_kernels

warm_kernels()
aot.load = lambda part: None  # numba's kernels, where the extension is not built: their signatures are its exports
mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
before = {k: len(v.signatures) for k, v in kernels.items()}

from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.fixedwing.kind import FIXEDWING

for name in sys.argv[1:]:
    mission = load_mission(Path(name))
    params = FIXEDWING.load_params(FIXEDWING.params_name(mission))
    pipe, plant = FIXEDWING.pipeline(params, mission), FIXEDWING.plant(params, mission.sim)
    nav = plant.nav()
    pipe.start(FIXEDWING.mission_route(mission), nav)
    for k in range(300):
        if k == 100:
            plant.inject_failure((mavlink2.FAILURE_UNIT_SYSTEM_SERVO, mavlink2.FAILURE_TYPE_STUCK, 3))
        out = pipe.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
    print(type(pipe).__name__, type(plant).__name__)
    surfaces = type(plant.model.surfaces)(params, [SurfaceFault("rudder", "stuck", 0.0, value=0.1)])
    surfaces.step(0.02, 0.0, np.zeros(4))  # as the surfaces' own step is called (its twin tests)
    surfaces.clear_faults("rudder")
    surfaces.step(0.02, 0.02, np.zeros(4))
print(json.dumps({k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]}))
"""


def test_warming_compiles_every_signature_the_fixedwing_loop_calls() -> None:
    """In a fresh process: warm the kernels, then step the compiled fixed-wing pipeline and plant from Python
    on numba's kernels (fw-lqr and fw-mrac, a failure injected on the way); no kernel may gain a signature, so
    a daemon's first step never compiles, and the kernels built ahead of time (exported with the warm-up's
    signatures, tests/test_aot_kernels.py) are called with their own types."""
    import json
    import subprocess
    import sys

    missions = [str(MISSIONS / "fixedwing-square.yaml"), str(MISSIONS / "thesis" / "fixedwing-rudder-stuck.yaml")]
    done = subprocess.run([sys.executable, "-c", _WARM_THEN_FLY, *missions], capture_output=True, text=True,
                          timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.strip().splitlines()
    assert lines[-3:-1] == ["CompiledFixedWingPipeline CompiledFixedWing"] * 2
    assert json.loads(lines[-1]) == {}


def test_a_retune_reaches_the_compiled_follower_with_its_state_kept(airframe) -> None:
    """``FixedWingKind.retune`` mid-route (a new lookahead, as LA_DELTA_M sets it): both engines fly on the
    same, the compiled follower repacked, the leg and the law's state kept."""
    def retune(pipe, nav):
        FIXEDWING.retune(pipe, replace(FixedWingGncParams(airframe), guidance=replace(
            pipe.params.guidance, lookahead=replace(pipe.params.guidance.lookahead, delta_m=2500.0))))
        return pipe.step(nav, 0.02)

    rows = _fly_both(airframe, {100: retune}, "fw-lqr", SQUARE_LEGS, 300)
    assert rows[99][-1].lookahead_m == 3000.0 and rows[100][-1].lookahead_m == 2500.0
