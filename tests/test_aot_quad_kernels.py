"""The quadrotor's step kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``quadrotor``): what a
quadrotor daemon's compiled inner law and a quadrotor SITL's compiled plant step, so that neither imports numba.

As for the other parts: an exported kernel does not check its arguments' types, so the part is built with
exactly the signatures its warm-up gives numba's JIT (tests/test_aot_kernels.py checks every part, and the
last test here requires every law's and the plant's own calls on the JIT, after that warm-up, to add none);
the laws and the plant step the built kernels when they are there; and every inner law with a compiled step
(quad-baseline, quad-fuzzy, quad-normal, quad-aftc, quad-lpv, quad-lqr), on the shipped missions with their
faults, payloads, batteries and noise, and with motor failures injected as a ground station injects them,
flies a closed loop on the built kernels that is numba's at every step, to the bit: the command, every
array the inner law and the plant hold, the diagnostics, the fault estimates and the truth.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

import uvpilot.shipped
from uvpilot.kernels import aot
from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.quadrotor.compiled_control import make_inner_controller
from uvpilot.vehicles.quadrotor.compiled_kernels import quad_kernels
from uvpilot.vehicles.quadrotor.compiled_pipeline import CompiledQuadGncPipeline
from uvpilot.vehicles.quadrotor.compiled_plant import CompiledQuadrotor
from uvpilot.vehicles.quadrotor.kind import QUADROTOR
from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams

from aot_twins import array_bytes, same_bits

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
MOTOR = mavlink2.FAILURE_UNIT_SYSTEM_MOTOR


def _pipeline(mission: Any, cache_dir: Path, kernels: Any) -> tuple[CompiledQuadGncPipeline, Any]:
    """The daemon's pipeline for ``mission`` (as ``QuadrotorKind.pipeline`` builds it) on ``kernels``, and the airframe."""
    airframe = QUADROTOR.load_params(QUADROTOR.params_name(mission))
    gnc = QuadGncParams(airframe, mission.quad_law, mission.reference, cache_dir, mission.quad_schedule,
                        mission.control.resynthesis)
    ctl = make_inner_controller(gnc.law, airframe, cache_dir, gnc.schedule, kernels=kernels)
    return CompiledQuadGncPipeline(gnc, ctl), airframe


def test_the_laws_and_the_plant_step_the_built_kernels_when_they_are_there(quad_synthesis_dir: Path) -> None:
    built = aot.load("quadrotor")
    assert built is not None and quad_kernels().source is built
    for name in ("quad-example.yaml", "thesis/quad-4.1-scenario1.yaml", "thesis/quad-4.2-scenario2.yaml",
                 "thesis/quad-4.2-scenario2-normal.yaml", "thesis/quad-4.4.5.yaml"):
        m = load_mission(MISSIONS / name)
        pipe, airframe = _pipeline(m, quad_synthesis_dir, None)
        assert pipe.controller.engine == "compiled" and pipe.controller._k.source is built, name
        assert CompiledQuadrotor(airframe, m.sim)._k.source is built


#: failures a ground station injects (MAV_CMD_INJECT_FAILURE's unit, type, instance) at a step: a motor stuck
#: for a second, then another off for half a second
INJECTED = {800: (MOTOR, mavlink2.FAILURE_TYPE_STUCK, 2), 900: (MOTOR, mavlink2.FAILURE_TYPE_OK, 2),
            1200: (MOTOR, mavlink2.FAILURE_TYPE_OFF, 4), 1250: (MOTOR, mavlink2.FAILURE_TYPE_OK, 4)}

#: (mission, what it flies, failures injected by step, steps flown: None for the whole mission)
FLIGHTS = [
    ("quad-example.yaml", "quad-baseline, failures injected", INJECTED, 3000),
    ("thesis/quad-4.1-scenario1.yaml", "quad-fuzzy, motor faults", {}, None),
    ("thesis/quad-4.1-scenario3.yaml", "quad-fuzzy", {}, None),
    ("thesis/quad-4.1-scenario3-baseline.yaml", "quad-baseline", {}, None),
    ("thesis/quad-4.2-scenario1a.yaml", "quad-aftc, a crash", {}, None),
    ("thesis/quad-4.2-scenario3.yaml", "quad-aftc", {}, None),
    ("thesis/quad-4.2-scenario3-normal.yaml", "quad-normal", {}, None),
    ("thesis/quad-4.4.5.yaml", "quad-lpv, a payload", {}, None),
    ("thesis/quad-4.4.5-lqr.yaml", "quad-lqr, a payload", {}, None),
]


@pytest.mark.parametrize(("name", "what", "injected", "steps"), FLIGHTS, ids=[f"{f[0]}: {f[1]}" for f in FLIGHTS])
def test_the_built_kernels_fly_as_numbas_to_the_bit(quad_synthesis_dir: Path, name: str, what: str,
                                                    injected: dict, steps: int | None) -> None:
    m = load_mission(MISSIONS / name)
    built, jit = aot.load("quadrotor"), aot.jit_kernels("quadrotor")
    assert built is not None
    pipes, plants = [], []
    for kernels in (built, jit):
        pipe, airframe = _pipeline(m, quad_synthesis_dir, kernels)
        pipes.append(pipe)
        plants.append(CompiledQuadrotor(airframe, m.sim, kernels=kernels))
    assert pipes[0].controller._k is built and pipes[1].controller._k is not built
    route = QUADROTOR.mission_route(m)
    navs = [p.nav() for p in plants]
    for pipe, nav in zip(pipes, navs):
        pipe.start(route, nav)
    dt_s = plants[0].dt_s
    n_steps = int(round(m.sim.duration_s / dt_s)) if steps is None else steps
    for k in range(n_steps):
        if k in injected:
            for plant in plants:
                plant.inject_failure(injected[k])
        outs = [pipe.step(nav, dt_s) for pipe, nav in zip(pipes, navs)]
        assert outs[0].command == outs[1].command, k
        assert same_bits(outs[0].diag, outs[1].diag) and same_bits(*(p.fault_estimates() for p in pipes)), k
        for out, plant in zip(outs, plants):
            plant.step(out.command)
        navs = [p.nav() for p in plants]
        assert navs[0] == navs[1] and plants[0].truth() == plants[1].truth(), k
        assert array_bytes(pipes[0].controller, plants[0]) == array_bytes(pipes[1].controller, plants[1]), k
        if plants[0].crashed():
            break
    assert plants[0].crashed() == plants[1].crashed()


_WARM_THEN_STEP = textwrap.dedent("""
    import importlib, json, pkgutil, sys
    from pathlib import Path
    from numba.core.registry import CPUDispatcher
    import uvpilot.kernels as pkg
    from uvpilot.kernels import aot
    from uvpilot.kernels.warm import warm_quad_kernels
    from uvpilot.loading.missions import load_mission
    from uvpilot.vehicles.quadrotor.kind import QUADROTOR

    warm_quad_kernels()
    aot.load = lambda part: None  # numba's kernels, where the extension is not built: their signatures are its exports
    mods = [importlib.import_module("uvpilot.kernels." + m.name) for m in pkgutil.iter_modules(pkg.__path__)]
    kernels = {f"{m.__name__}.{k}": v for m in mods for k, v in vars(m).items() if isinstance(v, CPUDispatcher)}
    before = {k: len(v.signatures) for k, v in kernels.items()}
    laws = []
    for name in sys.argv[2:]:
        mission = load_mission(Path(name))
        params = QUADROTOR.load_params(QUADROTOR.params_name(mission))
        pipe = QUADROTOR.pipeline(params, mission, cache_dir=sys.argv[1])
        plant = QUADROTOR.plant(params, mission.sim)
        laws.append(type(pipe.controller).__name__ + " " + type(plant).__name__)
        nav = plant.nav()
        pipe.start(QUADROTOR.mission_route(mission), nav)
        for k in range(300):
            if k == 100:
                plant.inject_failure((101, 2, 2))  # FAILURE_UNIT_SYSTEM_MOTOR, FAILURE_TYPE_STUCK, motor 2
            out = pipe.step(nav, plant.dt_s)
            plant.step(out.command)
            plant.truth()  # the plant's mass and effectiveness, as the SITL's truth log reads them
            nav = plant.nav()
    gained = {k: len(v.signatures) - before[k] for k, v in kernels.items() if len(v.signatures) != before[k]}
    print(json.dumps({"gained": gained, "laws": laws}))
""")


def test_after_the_warm_up_stepping_every_law_and_the_plant_compiles_nothing(quad_synthesis_dir: Path) -> None:
    # in a fresh process, on numba's kernels: warm the quadrotor's part, then step each inner law and the plant
    # from Python as a daemon and a SITL do (a failure injected on the way); no kernel may gain a signature, so a
    # daemon's first step never compiles and the kernels built ahead of time are called with their own types
    missions = ["quad-example.yaml", "thesis/quad-4.1-scenario1.yaml", "thesis/quad-4.2-scenario3.yaml",
                "thesis/quad-4.2-scenario3-normal.yaml", "thesis/quad-4.4.5.yaml", "thesis/quad-4.4.5-lqr.yaml"]
    r = subprocess.run([sys.executable, "-c", _WARM_THEN_STEP, str(quad_synthesis_dir),
                        *(str(MISSIONS / n) for n in missions)], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    result = json.loads(r.stdout.splitlines()[-1])
    assert result["gained"] == {}
    assert result["laws"] == [f"{law} CompiledQuadrotor" for law in (
        "CompiledQuadBaseline", "CompiledQuadFuzzy", "CompiledQuadAdaptive", "CompiledQuadNormal", "CompiledQuadLpv",
        "CompiledQuadLpv")]
