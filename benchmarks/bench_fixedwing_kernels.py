"""Benchmark: the fixed-wing closed loop per step, the Python reference beside the compiled engine (issue 12).

On missions/fixedwing-square.yaml flown with each inner law (fw-lqr, fw-mrac, fw-mrac-classic; the
shipped stuck-rudder cases depart the aircraft 0.28 s after their fault, too short to time) it times
one closed-loop step as the daemon and the world step it (GNC step + plant step + navigation), and
the GNC and plant steps alone, on the states the run visits; both engines in the same run, the
median per step and the ratio. Then the in-process run of ``uvpilot sim`` (the compiled engine flies
it through ``CompiledFixedWingPipeline.fly``, trace rows included) per step and its real-time factor,
for each law on both engines. ``--profile``
prints a cProfile of the reference loop. Printed, never asserted: shared machines are noisy.

Run with `.venv/bin/python benchmarks/bench_fixedwing_kernels.py` (the kernels compile on the first run).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.sitl.inprocess import run_mission  # noqa: E402
from uvpilot.shipped import __file__ as _shipped  # noqa: E402

MISSIONS = Path(_shipped).parent / "missions"
SQUARE = "fixedwing-square.yaml"
LAWS = ("fw-lqr", "fw-mrac", "fw-mrac-classic")


def _parts(mission, engine: str):
    """The kind's plant and pipeline for ``mission`` on ``engine`` (what ``uvpilot sim`` builds)."""
    mission = replace(mission, sim=replace(mission.sim, engine=engine))
    kind = mission.kind
    params = kind.load_params(kind.params_name(mission))
    return kind.pipeline(params, mission), kind.plant(params, mission.sim), kind.mission_route(mission)


def loop_times_us(mission, engine: str, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step: the whole closed loop, the GNC step alone and the plant step + navigation alone (us)."""
    gnc, plant, route = _parts(mission, engine)
    nav = plant.nav()
    gnc.start(route, nav)
    loop, g_us, p_us = np.empty(steps), np.empty(steps), np.empty(steps)
    clock = time.perf_counter_ns
    n = 0
    for n in range(steps):
        t0 = clock()
        out = gnc.step(nav, plant.dt_s)
        cmd = out.command
        t1 = clock()
        plant.step(cmd)
        nav = plant.nav()
        t2 = clock()
        loop[n], g_us[n], p_us[n] = (t2 - t0) / 1000.0, (t1 - t0) / 1000.0, (t2 - t1) / 1000.0
        if plant.crashed() or not gnc.active:
            break
    return loop[: n + 1], g_us[: n + 1], p_us[: n + 1]


def profile(mission, steps: int) -> None:
    gnc, plant, route = _parts(mission, "reference")
    nav = plant.nav()
    gnc.start(route, nav)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        out = gnc.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(25)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="steps timed per case and engine")
    ap.add_argument("--profile", action="store_true", help="print a cProfile of each reference loop")
    ap.add_argument("--sim-s", type=float, default=800.0, help="simulated seconds of each uvpilot sim run (the square's 800)")
    args = ap.parse_args()
    engines = ["reference", "compiled"]
    sample = load_mission(MISSIONS / SQUARE)
    _parts(sample, "compiled")  # compile or load the kernels before anything is timed
    print(f"{'law':16s} {'engine':10s} {'loop us':>9s} {'gnc us':>9s} {'plant+nav us':>13s} {'steps':>6s} "
          f"{'loop ratio':>10s}")
    for law in LAWS:
        mission = replace(sample, kind_settings=replace(sample.kind_settings, law=law))
        medians = {}
        for engine in engines:
            loop_times_us(mission, engine, 200)  # warm the caches of this case
            loop, g, p = loop_times_us(mission, engine, args.steps)
            medians[engine] = float(np.median(loop))
            ratio = medians["reference"] / medians[engine]
            print(f"{law:16s} {engine:10s} {np.median(loop):9.1f} {np.median(g):9.1f} {np.median(p):13.1f} "
                  f"{len(loop):6d} {ratio:9.1f}x")
        if args.profile:
            print(f"-- cProfile of the reference loop, {law}, {args.steps} steps")
            profile(mission, args.steps)
    print(f"\nuvpilot sim (in-process run with its trace), {SQUARE} cut to {args.sim_s:g} s")
    print(f"{'law':16s} {'engine':10s} {'us/step':>9s} {'x real time':>12s} {'ratio':>7s}")
    for law in LAWS:
        mission = replace(sample, kind_settings=replace(sample.kind_settings, law=law),
                          sim=replace(sample.sim, duration_s=args.sim_s))
        per_step = {}
        for engine in engines:
            run = run_mission(replace(mission, sim=replace(mission.sim, engine=engine)))
            per_step[engine] = run.summary.wall_time_s / len(run.trace) * 1e6
            print(f"{law:16s} {engine:10s} {per_step[engine]:9.1f} {run.summary.real_time_factor:12.0f} "
                  f"{per_step['reference'] / per_step[engine]:6.1f}x")


if __name__ == "__main__":
    main()
