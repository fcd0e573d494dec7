"""Benchmark: a step on the kernels built ahead of time against the same step on numba's JIT, in one process.

:mod:`uvpilot.kernels.aot` builds the USV daemon's GNC step kernels (part ``usv-gnc``) and the USV plant's
(``usv-plant``) with ``numba.pycc``; a daemon and a SITL then step those and never import numba
(``benchmarks/bench_start.py`` times that start). This measures what the loop pays for it: the time of one
:meth:`CompiledGncPipeline.step <uvpilot.vehicles.usv.compiled_pipeline.CompiledGncPipeline.step>` (one law
per mission: los-heading with ALOS, lpv-ftc, sf-controller-3) and of one
:meth:`CompiledUsv.step <uvpilot.vehicles.usv.compiled_plant.CompiledUsv.step>`, on the extension and on
:func:`uvpilot.kernels.aot.jit_kernels`, alternating rep by rep (``--reps``, medians), each rep ``--steps``
steps of the mission from its start (the plant flown by the extension's pipeline, then replayed with the
commands recorded). Printed with the ratio JIT / extension, never asserted. Both sides must be built and
warm: ``make install`` (or any warm-up) has done it.

Run with `.venv/bin/python benchmarks/bench_aot_step.py` (``--reps 5 --steps 5000``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import uvpilot.shipped
from uvpilot.kernels import aot
from uvpilot.kernels.warm import warm_part
from uvpilot.loading.missions import load_mission
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv
from uvpilot.vehicles.usv.pipeline import GncParams

MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
FLIGHTS = ("thesis/alos-scenario1.yaml", "thesis/lpv-scenario1.yaml", "thesis/sf-scenario1.yaml")


def _pipeline_us(name: str, kernels: object, steps: int) -> tuple[float, list]:  # type: ignore[type-arg]
    """Mean microseconds of a pipeline step on ``kernels`` over ``steps`` steps, and the commands given."""
    m = load_mission(MISSIONS / name)
    params = m.kind.load_params(m.kind.params_name(m))
    pipe = CompiledGncPipeline(GncParams(vessel=params, guidance=m.guidance, control=m.control), kernels=kernels)
    plant = CompiledUsv(params, m.sim)
    nav = plant.nav()
    pipe.start(m.kind.mission_route(m), nav)
    took, commands = 0.0, []
    for _ in range(steps):
        t0 = time.perf_counter()
        cmd = pipe.step(nav, plant.dt_s).command
        took += time.perf_counter() - t0
        commands.append(cmd)
        plant.step(cmd)
        nav = plant.nav()
    return took / steps * 1e6, commands


def _plant_us(name: str, kernels: object, commands: list) -> float:  # type: ignore[type-arg]
    """Mean microseconds of a plant step and its navigation read on ``kernels``, under ``commands``."""
    m = load_mission(MISSIONS / name)
    plant = CompiledUsv(m.kind.load_params(m.kind.params_name(m)), m.sim, kernels=kernels)
    t0 = time.perf_counter()
    for cmd in commands:
        plant.step(cmd)
        plant.nav()
    return (time.perf_counter() - t0) / len(commands) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5, help="alternating reps per side (default 5)")
    ap.add_argument("--steps", type=int, default=5000, help="steps per rep (default 5000)")
    args = ap.parse_args()
    warm_part("gnc"), warm_part("plant")
    built = {part: aot.load(part) for part in ("usv-gnc", "usv-plant")}
    missing = [part for part, module in built.items() if module is None]
    if missing:
        raise SystemExit(f"not built ahead of time here: {', '.join(missing)} (no C compiler?)")
    jit = {part: aot.jit_kernels(part) for part in built}
    print(f"{'step':34s} {'extension':>10s} {'numba JIT':>10s} {'JIT/ext':>8s}  (us per step, medians of {args.reps})")
    for name in FLIGHTS:
        gnc: dict[str, list[float]] = {"ext": [], "jit": []}
        plant: dict[str, list[float]] = {"ext": [], "jit": []}
        commands: list = []  # type: ignore[type-arg]
        for _ in range(args.reps):
            us, commands = _pipeline_us(name, built["usv-gnc"], args.steps)
            gnc["ext"].append(us)
            gnc["jit"].append(_pipeline_us(name, jit["usv-gnc"], args.steps)[0])
            plant["ext"].append(_plant_us(name, built["usv-plant"], commands))
            plant["jit"].append(_plant_us(name, jit["usv-plant"], commands))
        for what, runs in ((f"pipeline {Path(name).stem}", gnc), (f"plant {Path(name).stem}", plant)):
            ext, nb = statistics.median(runs["ext"]), statistics.median(runs["jit"])
            print(f"{what:34s} {ext:10.2f} {nb:10.2f} {nb / ext:8.2f}")


if __name__ == "__main__":
    main()
