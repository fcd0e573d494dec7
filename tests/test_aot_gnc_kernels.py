"""The USV GNC step's kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``usv-gnc``): what a
daemon's :class:`~uvpilot.vehicles.usv.compiled_pipeline.CompiledGncPipeline` steps, so that a USV daemon
imports no numba.

As for the plant's: an exported kernel does not check its arguments' types, so the part is built with
exactly the signatures its warm-up gives numba's JIT (tests/test_aot_kernels.py checks both parts, and
tests/test_kernel_warmup.py requires the pipeline's own calls on the JIT to add none); the pipeline steps the
built kernels when they are there; and every law the compiled pipeline flies (los-heading with LOS, ILOS and
ALOS on straight and Hermite paths and station keeping, adaptive-ftc, lpv-ftc, lpv-lqr, sf-controller-1..5)
gives, step by step on the shipped missions, the same command, outputs, states and fault estimates as numba's
kernels, to the bit.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

import uvpilot.shipped
from uvpilot.control.params import SF_CONTROL_LAWS
from uvpilot.kernels import aot
from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline, pipeline_kernels
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
from uvpilot.vehicles.usv.pipeline import GncParams

from aot_twins import array_bytes, same_bits

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"


def _gnc(mission) -> GncParams:  # type: ignore[no-untyped-def]
    params = mission.kind.load_params(mission.kind.params_name(mission))
    return GncParams(vessel=params, guidance=mission.guidance, control=mission.control)


def test_a_compiled_pipeline_steps_the_built_kernels_when_they_are_there() -> None:
    built = aot.load("usv-gnc")
    assert built is not None and pipeline_kernels().source is built
    assert CompiledGncPipeline(_gnc(load_mission(MISSIONS / "lake-survey.yaml")))._k.source is built


def _law(law: str):  # type: ignore[no-untyped-def]
    def change(m):  # type: ignore[no-untyped-def]
        return dataclasses.replace(m, control=dataclasses.replace(m.control, law=law))
    return change


def _guidance(law: str):  # type: ignore[no-untyped-def]
    def change(m):  # type: ignore[no-untyped-def]
        return dataclasses.replace(m, guidance=dataclasses.replace(m.guidance, law=law))
    return change


#: a mission of each law and guidance the compiled pipeline flies: (mission, what it flies, a change to it)
FLIGHTS = [
    ("lake-survey.yaml", "los-heading, LOS, straight, a current", None),
    ("thesis/alos-scenario1.yaml", "los-heading, ALOS, Hermite", None),
    ("thesis/alos-scenario1.yaml", "los-heading, ILOS, Hermite", _guidance("ilos")),
    ("thesis/alos-scenario2.yaml", "los-heading, ALOS", None),
    ("thesis/aftc-scenario1.yaml", "adaptive-ftc and its fault decision", None),
    ("thesis/aftc-scenario2.yaml", "adaptive-ftc, sine disturbances", None),
    ("thesis/lpv-scenario1.yaml", "lpv-ftc, payload changes", None),
    ("thesis/lpv-scenario2.yaml", "lpv-ftc, a rudder fault", None),
    ("thesis/lpv-scenario1-lqr.yaml", "lpv-lqr", None),
    ("thesis/lpv-scenario2-lqr.yaml", "lpv-lqr, a rudder fault", None),
    ("thesis/sf-scenario2.yaml", "sf-controller-3", None),
    ("thesis/sf-scenario3.yaml", "sf-controller-3", None),
    *[("thesis/sf-scenario1.yaml", law, _law(law)) for law in SF_CONTROL_LAWS],
]


@pytest.mark.parametrize(("name", "what", "change"), FLIGHTS, ids=[f"{n}: {w}" for n, w, _ in FLIGHTS])
def test_the_built_kernels_step_as_numbas_to_the_bit(name: str, what: str, change) -> None:
    m = load_mission(MISSIONS / name)
    if change is not None:
        m = change(m)
    gnc = _gnc(m)
    built = aot.load("usv-gnc")
    assert built is not None
    a, b = CompiledGncPipeline(gnc, kernels=built), CompiledGncPipeline(gnc, kernels=aot.jit_kernels("usv-gnc"))
    assert a.reference_note is None, a.reference_note
    plant = CompiledUsv(gnc.vessel, m.sim)
    nav = plant.nav()
    route = m.kind.mission_route(m)
    a.start(route, nav), b.start(route, nav)
    for k in range(int(m.sim.duration_s * 1000.0 / plant.dt_ms)):
        oa, ob = a.step(nav, plant.dt_s), b.step(nav, plant.dt_s)
        assert oa.command == ob.command, k
        assert array_bytes(a) == array_bytes(b), k  # the outputs and every state, every bit
        assert same_bits(oa.diag, ob.diag) and same_bits(a.fault_estimates(), b.fault_estimates()), k
        ga, gb = oa.guidance, ob.guidance  # None where the step held the last command
        assert (ga is None) == (gb is None) and (ga is None or ga.reached == gb.reached), k
        plant.step(oa.command)
        nav = plant.nav()
