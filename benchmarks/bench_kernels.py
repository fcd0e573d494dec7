"""Benchmark: the USV's compiled engine beside the Python reference, in the same run (issue 12).

Figures for both engines on missions/thesis/alos-scenario1.yaml (ALOS, Hermite path, heading
cascade): the GNC step alone (median and p99, goal p99 <= 10 us); the closed loop per step stepped
from Python (GNC step + vehicle step + navigation, as the daemon and the world step them); the
in-process closed loop of ``uvpilot sim`` per step (the compiled engine flies it in one kernel call,
trace rows included; goal <= 5 us and >= 35x the reference) and its real-time factor (goal >= 2000).
Printed, never asserted: shared machines are noisy.

Run with `.venv/bin/python benchmarks/bench_kernels.py` (the kernels compile on the first run).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.catalogue import load_vessel  # noqa: E402
from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.sitl.inprocess import run_mission  # noqa: E402
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline  # noqa: E402
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv  # noqa: E402
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline  # noqa: E402
from uvpilot.vehicles.usv.plant import SimulatedUsv  # noqa: E402

ENGINES = {"reference": (GncPipeline, SimulatedUsv), "compiled": (CompiledGncPipeline, CompiledUsv)}


def _parts(mission, engine: str):
    pipeline_cls, plant_cls = ENGINES[engine]
    vessel = load_vessel(mission.vessel)
    return pipeline_cls(GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control)), \
        plant_cls(vessel, mission.sim)


def gnc_step_times_us(mission, engine: str, steps: int) -> np.ndarray:
    """Each GNC step alone (the output's command read, as the loop does), on the states a run visits."""
    gnc, vehicle = _parts(mission, engine)
    nav = vehicle.nav()
    gnc.start(mission.route(), nav)
    out = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        t0 = clock()
        o = gnc.step(nav, vehicle.dt_s)
        cmd = o.command
        out[i] = (clock() - t0) / 1000.0
        if not gnc.active:
            return out[: i + 1]
        vehicle.step(cmd)
        nav = vehicle.nav()
    return out


def closed_loop_us_per_step(mission, engine: str, steps: int) -> float:
    """GNC step + vehicle step + navigation, per step, over a whole run (no trace kept)."""
    gnc, vehicle = _parts(mission, engine)
    nav = vehicle.nav()
    gnc.start(mission.route(), nav)
    clock = time.perf_counter
    t0 = clock()
    n = 0
    for n in range(1, steps + 1):
        o = gnc.step(nav, vehicle.dt_s)
        if not gnc.active:
            break
        vehicle.step(o.command)
        nav = vehicle.nav()
    return (clock() - t0) / n * 1e6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--mission", default=str(ROOT / "missions/thesis/alos-scenario1.yaml"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    mission = load_mission(Path(args.mission))
    _parts(mission, "compiled")  # compile or load the kernels before any timing

    print(f"{Path(args.mission).name}: medians of {args.repeats} repeats")
    step, loop, rtf, sim_us = {}, {}, {}, {}
    for engine in ENGINES:
        meds, p99s = [], []
        for _ in range(args.repeats):
            t = gnc_step_times_us(mission, engine, 20_000)
            meds.append(float(np.median(t)))
            p99s.append(float(np.percentile(t, 99)))
        step[engine] = (statistics.median(meds), statistics.median(p99s))
        loop[engine] = statistics.median(closed_loop_us_per_step(mission, engine, 20_000)
                                         for _ in range(args.repeats))
        m = replace(mission, sim=replace(mission.sim, engine=engine))
        runs = [run_mission(m) for _ in range(args.repeats)]
        rtf[engine] = statistics.median(r.summary.real_time_factor for r in runs)
        sim_us[engine] = statistics.median(r.summary.wall_time_s / len(r.trace) * 1e6 for r in runs)
    for engine in ENGINES:
        med, p99 = step[engine]
        print(f"  {engine:9s} GNC step median {med:7.2f} us, p99 {p99:7.2f} us; loop stepped from Python "
              f"{loop[engine]:7.2f} us/step; uvpilot sim {sim_us[engine]:7.2f} us/step, real-time factor x{rtf[engine]:.0f}")
    print(f"  compiled / reference: GNC step median x{step['reference'][0] / step['compiled'][0]:.1f}, "
          f"loop stepped from Python x{loop['reference'] / loop['compiled']:.1f}, "
          f"uvpilot sim per step x{sim_us['reference'] / sim_us['compiled']:.1f}, "
          f"real-time factor x{rtf['compiled'] / rtf['reference']:.1f}")
    print("  goals: GNC step p99 <= 10 us; uvpilot sim loop <= 5 us/step and >= 35x; real-time factor >= 2000")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
