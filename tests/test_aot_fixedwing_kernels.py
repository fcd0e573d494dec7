"""The fixed-wing's step kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``fixedwing``): what a
fixed-wing daemon's compiled pipeline and path follower and a fixed-wing SITL's compiled plant step, so that
neither imports numba.

As for the USV's parts: an exported kernel does not check its arguments' types, so the part is built with
exactly the signatures its warm-up gives numba's JIT (tests/test_aot_kernels.py checks every part, and
tests/test_fixedwing_compiled_twin.py requires the pipeline's and the plant's own calls on the JIT to add
none); the pipeline, its follower and the plant step the built kernels when they are there; and every inner
law (fw-lqr, fw-mrac, fw-mrac-classic) and guidance law (LOS, ILOS, ALOS), on the shipped missions, with
their scheduled faults and with failures injected as a ground station injects them, flies a closed loop on
the built kernels that is numba's at every step, to the bit: the command, every array the pipeline, its
follower and the plant hold, the diagnostics, the fault estimates, the waypoints reached and the truth.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

import uvpilot.shipped
from uvpilot.kernels import aot
from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.fixedwing.compiled_kernels import fixedwing_kernels
from uvpilot.vehicles.fixedwing.compiled_pipeline import CompiledFixedWingPipeline
from uvpilot.vehicles.fixedwing.compiled_plant import CompiledFixedWing
from uvpilot.vehicles.fixedwing.kind import FIXEDWING
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams

from aot_twins import array_bytes, same_bits

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
SERVO, MOTOR = mavlink2.FAILURE_UNIT_SYSTEM_SERVO, mavlink2.FAILURE_UNIT_SYSTEM_MOTOR


def _params(mission: Any) -> FixedWingGncParams:
    airframe = FIXEDWING.load_params(FIXEDWING.params_name(mission))
    return FixedWingGncParams(airframe, mission.guidance, mission.kind_settings.law)


def test_the_pipeline_its_follower_and_the_plant_step_the_built_kernels_when_they_are_there() -> None:
    m = load_mission(MISSIONS / "fixedwing-square.yaml")
    built = aot.load("fixedwing")
    assert built is not None and fixedwing_kernels().source is built
    pipe = CompiledFixedWingPipeline(_params(m))
    plant = CompiledFixedWing(_params(m).airframe, m.sim)
    assert pipe._k.source is built and pipe.follower._k is pipe._k
    assert plant._k.source is built and plant.model.surfaces._k is plant._k


def _law(law: str):  # type: ignore[no-untyped-def]
    def change(m):  # type: ignore[no-untyped-def]
        return dataclasses.replace(m, kind_settings=dataclasses.replace(m.kind_settings, law=law))
    return change


def _guidance(law: str):  # type: ignore[no-untyped-def]
    def change(m):  # type: ignore[no-untyped-def]
        return dataclasses.replace(m, guidance=dataclasses.replace(m.guidance, law=law))
    return change


#: the failures a ground station injects (MAV_CMD_INJECT_FAILURE's unit, type, instance) at a step
INJECTED = {1000: (SERVO, mavlink2.FAILURE_TYPE_STUCK, 3), 2000: (SERVO, mavlink2.FAILURE_TYPE_OK, 3),
            2500: (SERVO, mavlink2.FAILURE_TYPE_OFF, 1), 3500: (MOTOR, mavlink2.FAILURE_TYPE_STUCK, 1)}

#: (mission, what it flies, a change to it, failures injected by step, steps flown: None for the whole mission)
FLIGHTS = [
    ("fixedwing-square.yaml", "fw-lqr, LOS, the square's turns", None, {}, None),
    ("fixedwing-square.yaml", "fw-mrac, ILOS, failures injected", lambda m: _guidance("ilos")(_law("fw-mrac")(m)),
     INJECTED, 5000),
    ("fixedwing-square.yaml", "fw-mrac-classic, ALOS, failures injected",
     lambda m: _guidance("alos")(_law("fw-mrac-classic")(m)), INJECTED, 5000),
    ("thesis/fixedwing-rudder-stuck.yaml", "fw-mrac, the rudder stuck", None, {}, None),
    ("thesis/fixedwing-rudder-stuck-classic.yaml", "fw-mrac-classic, the rudder stuck", None, {}, None),
    ("thesis/fixedwing-rudder-stuck-lqr.yaml", "fw-lqr, the rudder stuck", None, {}, None),
]


@pytest.mark.parametrize(("name", "what", "change", "injected", "steps"), FLIGHTS,
                         ids=[f"{f[0]}: {f[1]}" for f in FLIGHTS])
def test_the_built_kernels_fly_as_numbas_to_the_bit(name: str, what: str, change: Any, injected: dict,
                                                    steps: int | None) -> None:
    m = load_mission(MISSIONS / name)
    if change is not None:
        m = change(m)
    params = _params(m)
    built, jit = aot.load("fixedwing"), aot.jit_kernels("fixedwing")
    assert built is not None
    pipes = [CompiledFixedWingPipeline(params, kernels=k) for k in (built, jit)]
    plants = [CompiledFixedWing(params.airframe, m.sim, kernels=k) for k in (built, jit)]
    route = FIXEDWING.mission_route(m)
    navs = [p.nav() for p in plants]
    for pipe, nav in zip(pipes, navs):
        pipe.start(route, nav)
    n_steps = int(round(m.sim.duration_s / m.sim.dt_s)) if steps is None else steps
    reached: list[list[int]] = [[], []]
    for k in range(n_steps):
        if k in injected:
            for plant in plants:
                plant.inject_failure(injected[k])
        outs = [pipe.step(nav, plant.dt_s) for pipe, nav, plant in zip(pipes, navs, plants)]
        assert outs[0].command == outs[1].command, k
        assert same_bits(outs[0].diag, outs[1].diag) and same_bits(*(p.fault_estimates() for p in pipes)), k
        for out, plant in zip(outs, plants):
            plant.step(out.command)
        for i, out in enumerate(outs):
            reached[i] += list(getattr(out.guidance, "reached", ()))
        navs = [p.nav() for p in plants]
        assert navs[0] == navs[1] and plants[0].truth() == plants[1].truth(), k
        assert array_bytes(pipes[0], pipes[0].follower, plants[0].model, plants[0].model.surfaces) == \
            array_bytes(pipes[1], pipes[1].follower, plants[1].model, plants[1].model.surfaces), k
    assert reached[0] == reached[1]
    assert plants[0].crashed() == plants[1].crashed() and plants[0].failure == plants[1].failure
