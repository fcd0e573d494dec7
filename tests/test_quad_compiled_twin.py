"""The quadrotor's reference-twin test: every shipped quadrotor mission flies the same trajectory on both
engines (every trace column within 1e-12; in practice to the bit).

The compiled plant (:class:`CompiledQuadrotor`) simulates every shipped world, so every mission flies it;
every inner law has a compiled step, so every mission flies the whole run in one kernel call
(:meth:`CompiledQuadGncPipeline.fly`; quad-fuzzy's own twin tests are tests/test_quad_fuzzy_twin.py). The
step-by-step path (what the daemon and the MAVLink lockstep run,
forced here by an observer) is checked against the reference too, and the plant's run-time interface
(an injected fault, a repair) step for step.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import uvpilot.shipped
from uvpilot.errors import MissionError
from uvpilot.loading.missions import load_mission
from uvpilot.models.faults import FaultSpec
from uvpilot.models.signals import MotorCommand
from uvpilot.sitl.inprocess import run_mission
from uvpilot.control.quad_tracking import QUAD_CONTROLLERS
from uvpilot.vehicles.quadrotor.compiled_control import (COMPILED_CONTROLLERS, CompiledQuadAdaptive,
                                                         CompiledQuadBaseline, CompiledQuadLpv, CompiledQuadNormal,
                                                         compiled_law_refusal)
from uvpilot.vehicles.quadrotor.compiled_fuzzy import CompiledQuadFuzzy
from uvpilot.vehicles.quadrotor.compiled_pipeline import CompiledQuadGncPipeline
from uvpilot.vehicles.quadrotor.compiled_plant import CompiledQuadrotor
from uvpilot.vehicles.quadrotor.kind import QUADROTOR
from uvpilot.vehicles.quadrotor.pipeline import QuadGncPipeline
from uvpilot.vehicles.quadrotor.plant import SimulatedQuadrotor
from uvpilot.vehicles.quadrotor.schema import MotorFault

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"

def _quad_missions() -> list[str]:
    names = []
    for path in sorted(MISSIONS.glob("*.yaml")) + sorted(MISSIONS.glob("thesis/*.yaml")):
        try:
            mission = load_mission(path)
        except MissionError as exc:
            assert "fleet file" in str(exc)  # fleets fly in the world (tests/test_fleet.py)
            continue
        if mission.kind is QUADROTOR:
            names.append(path.relative_to(MISSIONS).as_posix())
    return names


#: the compiled missions that end in a crash (its step and last truth row are compared too): 60 % lost on every
#: motor (1a) leaves 4 x 0.4 x 6 N = 9.6 N and 50 % on the rear and left (1b) at most 2 x 3 + 2 x 3 = 12 N of level
#: thrust (max_level_thrust_n), both below the 13.7 N weight, so either law comes down; the normal law, which does
#: not compensate, also loses its 1 m of height at the 25-30 % faults of scenarios 2 and 3
CRASHES = ("thesis/quad-4.2-scenario1a-normal.yaml", "thesis/quad-4.2-scenario1b-normal.yaml",
           "thesis/quad-4.2-scenario2-normal.yaml", "thesis/quad-4.2-scenario3-normal.yaml",
           "thesis/quad-4.2-scenario1a.yaml", "thesis/quad-4.2-scenario1b.yaml")
COMPILED_LAWS = (CompiledQuadBaseline, CompiledQuadFuzzy, CompiledQuadNormal, CompiledQuadAdaptive, CompiledQuadLpv)
QUAD_MISSIONS = _quad_missions()
COMPILED = QUAD_MISSIONS


def _engine(mission, engine: str):
    return replace(mission, sim=replace(mission.sim, engine=engine))


def _same_run(ref, com) -> None:
    assert ref.trace.names == com.trace.names and len(ref.trace) == len(com.trace) > 1000
    for column in ref.trace.names:
        a, b = ref.trace.column(column), com.trace.column(column)
        assert np.array_equal(np.isnan(a), np.isnan(b)), column
        both = ~np.isnan(a)
        assert np.max(np.abs(a[both] - b[both]), initial=0.0) <= 1e-12, column
    assert ref.reached_at_s == com.reached_at_s
    untimed = {"wall_time_s": 0.0, "real_time_factor": 0.0}
    assert replace(ref.summary, **untimed) == replace(com.summary, **untimed)


def test_the_lists_cover_every_shipped_quadrotor_mission() -> None:
    # compiled: the default law with a take-off and a landing, noise, the 4.1 law with noise, the 4.2 laws with a
    # force disturbance, the 4.4.5 law with a payload and a drained battery
    for name in ("quad-example.yaml", "thesis/quad-4.1-scenario3-baseline.yaml", "thesis/quad-4.1-scenario3.yaml",
                 "thesis/quad-4.2-scenario2-normal.yaml", "thesis/quad-4.2-scenario2.yaml", "thesis/quad-4.4.5.yaml"):
        assert name in COMPILED


@pytest.fixture(scope="module")
def reference_run(quad_synthesis_dir):  # type: ignore[no-untyped-def]
    """The reference engine's run of a shipped mission, flown once for the module: the whole-run and the
    step-by-step tests compare their compiled runs with the same one (they only read it)."""
    runs: dict = {}  # type: ignore[type-arg]

    def run(name: str):  # type: ignore[no-untyped-def]
        if name not in runs:
            runs[name] = run_mission(_engine(load_mission(MISSIONS / name), "reference"), cache_dir=quad_synthesis_dir)
        return runs[name]
    return run


@pytest.mark.parametrize("name", COMPILED)
def test_compiled_and_reference_fly_the_same_trajectory(name: str, quad_synthesis_dir, reference_run) -> None:
    mission = load_mission(MISSIONS / name)
    params = QUADROTOR.load_params(QUADROTOR.params_name(mission))
    assert type(QUADROTOR.plant(params, mission.sim)) is CompiledQuadrotor
    gnc = QUADROTOR.pipeline(params, mission, quad_synthesis_dir)
    assert type(gnc) is CompiledQuadGncPipeline
    assert type(gnc.controller) in COMPILED_LAWS
    ref = reference_run(name)
    com = run_mission(mission, cache_dir=quad_synthesis_dir)  # compiled is the default
    _same_run(ref, com)
    assert com.summary.crashed == (name in CRASHES) and com.summary.completed == (name not in CRASHES)


@pytest.mark.parametrize("name", ["quad-example.yaml", "thesis/quad-4.1-scenario3.yaml",
                                  "thesis/quad-4.2-scenario2-normal.yaml", "thesis/quad-4.2-scenario2.yaml",
                                  "thesis/quad-4.4.5.yaml"])
def test_the_step_by_step_path_flies_the_same_trajectory(name: str, quad_synthesis_dir, reference_run) -> None:
    """An observer makes run_mission step the pipeline and the plant one period at a time (as the daemon and
    the SITL do): the compiled inner law and plant against the reference."""
    mission = load_mission(MISSIONS / name)
    seen: list[type] = []

    def observe(plant, pipeline, out) -> None:
        if not seen:
            seen.extend((type(plant), type(pipeline.controller)))

    ref = reference_run(name)
    com = run_mission(mission, cache_dir=quad_synthesis_dir, observe=observe)
    assert seen[0] is CompiledQuadrotor and seen[1] in COMPILED_LAWS
    _same_run(ref, com)


def test_every_inner_law_has_a_compiled_twin() -> None:
    assert set(COMPILED_CONTROLLERS) == set(QUAD_CONTROLLERS)
    assert all(compiled_law_refusal(law) is None for law in QUAD_CONTROLLERS)
    assert "no compiled twin" in compiled_law_refusal("quad-unknown")


def test_the_reference_engine_builds_the_reference(quad_synthesis_dir) -> None:
    mission = _engine(load_mission(MISSIONS / "quad-example.yaml"), "reference")
    params = QUADROTOR.load_params(QUADROTOR.params_name(mission))
    assert type(QUADROTOR.plant(params, mission.sim)) is SimulatedQuadrotor
    gnc = QUADROTOR.pipeline(params, mission, quad_synthesis_dir)
    assert type(gnc) is QuadGncPipeline and not isinstance(gnc.controller, CompiledQuadBaseline)


def test_sim_engine_is_read_and_checked(tmp_path: Path) -> None:
    text = (MISSIONS / "quad-example.yaml").read_text()
    assert "dt_s: 0.01" in text
    good = tmp_path / "ref.yaml"
    good.write_text(text.replace("dt_s: 0.01", "dt_s: 0.01\n  engine: reference", 1))
    assert load_mission(good).sim.engine == "reference"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("dt_s: 0.01", "dt_s: 0.01\n  engine: fast", 1))
    with pytest.raises(MissionError, match="engine") as exc:
        load_mission(bad)
    assert "bad.yaml" in str(exc.value) and "compiled" in str(exc.value)


def test_injected_faults_and_repairs_match_the_reference() -> None:
    """MAV_CMD_INJECT_FAILURE at run time (a stuck motor, then a loss on another, then a repair) on both plants
    under the same commands: the truth equal at every step."""
    mission = load_mission(MISSIONS / "thesis/quad-4.2-scenario1b-normal.yaml")
    params = QUADROTOR.load_params(QUADROTOR.params_name(mission))
    sim = replace(mission.sim, faults=(MotorFault("front", FaultSpec("thrust", "bias", 0.2, 1.0, -0.5)),))
    plants = (SimulatedQuadrotor(params, sim), CompiledQuadrotor(params, sim))
    span = params.pwm_max - params.pwm_min
    hover = (params.hover_pwm - params.pwm_min) / span
    for k in range(300):
        cmd = MotorCommand(hover * 1.02, hover * 0.99, hover, hover * (1.0 + 0.01 * math.sin(0.05 * k)))
        for p in plants:
            if k == 50:
                p.inject_fault("rear", FaultSpec("thrust", "stuck", p.t_s))
            if k == 120:
                p.inject_fault("left", FaultSpec("thrust", "loe", p.t_s, value=0.3))
            if k == 200:
                p.clear_faults("rear")
            p.step(cmd)
        a, b = (p.truth().columns() for p in plants)
        assert a == b, k
        assert np.array_equal(plants[0].lost_thrust_n(), plants[1].lost_thrust_n())
        assert plants[0].nav() == plants[1].nav() and plants[0].servo_output_us() == plants[1].servo_output_us()
    assert plants[1].lost_thrust_n()[2] > 0.0  # the loss on the left motor is in force


@pytest.mark.parametrize("engine, pipeline", [("compiled", CompiledQuadGncPipeline), ("reference", QuadGncPipeline)])
def test_loop_engine_of_a_configuration_chooses_the_pipeline(engine: str, pipeline: type, tmp_path: Path,
                                                             quad_synthesis_dir) -> None:
    from uvpilot.loading.configs import load_config

    text = (Path(uvpilot.shipped.__file__).parent / "config" / "quad-sitl.yaml").read_text()
    assert "loop: {rate_hz: 100, lockstep: true}" in text
    path = tmp_path / "quad.yaml"
    path.write_text(text.replace("lockstep: true}", f"lockstep: true, engine: {engine}}}"))
    config = load_config(path)
    params = QUADROTOR.load_params(QUADROTOR.params_name(config))
    assert type(QUADROTOR.pipeline(params, config, quad_synthesis_dir)) is pipeline
