"""Benchmark: the 3.2 laws (sf-controller-1..5) on the USV's compiled GNC step beside the Python reference, in the
same run (issue 12, section 1).

For a shipped Serret-Frenet mission (thesis 3.2.5, by default scenario 1) with each of the five laws of Table 3.3:
the GNC step alone (median and p99: the measurement, the rudder estimate, the integral, the normal input and its
holds, the disturbance observer, the equilibrium and the exact QP, the path follower, the surge PI and the
allocation) and ``uvpilot sim``'s in-process loop per step with its real-time factor: the compiled engine flies
the mission, its sway disturbance included, in one call of the whole-run kernel (compiled plant and pipeline).
The same mission without its disturbance ("calm") is timed too. Each figure is the median over the repeats.
Printed, never asserted: shared machines are noisy.

Run with `.venv/bin/python benchmarks/bench_sf_kernels.py` (the kernels compile on the first run).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.control.params import SF_CONTROL_LAWS  # noqa: E402
from uvpilot.loading.catalogue import load_vessel  # noqa: E402
from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.sitl.inprocess import run_mission  # noqa: E402
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline  # noqa: E402
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline  # noqa: E402
from uvpilot.vehicles.usv.plant import SimulatedUsv  # noqa: E402

PIPELINES = {"reference": GncPipeline, "compiled": CompiledGncPipeline}


def gnc_step_times_us(mission, engine: str, steps: int) -> np.ndarray:
    """Each GNC step alone (the output's command read, as the loop does), on the states a run visits."""
    vessel = load_vessel(mission.vessel)
    gnc = PIPELINES[engine](GncParams(vessel=vessel, guidance=mission.guidance, control=mission.control))
    plant = SimulatedUsv(vessel, mission.sim)
    nav = plant.nav()
    gnc.start(mission.route(), nav)
    out = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        t0 = clock()
        cmd = gnc.step(nav, plant.dt_s).command
        out[i] = (clock() - t0) / 1000.0
        if not gnc.active:
            return out[: i + 1]
        plant.step(cmd)
        nav = plant.nav()
    return out


def sim_us_per_step(mission, engine: str, repeats: int) -> tuple[float, float]:
    """``uvpilot sim`` on ``engine``: (us per step, real-time factor), medians over the repeats."""
    m = replace(mission, sim=replace(mission.sim, engine=engine))
    runs = [run_mission(m) for _ in range(repeats)]
    return (statistics.median(r.summary.wall_time_s / len(r.trace) * 1e6 for r in runs),
            statistics.median(r.summary.real_time_factor for r in runs))


def bench(mission, repeats: int, steps: int) -> dict[str, tuple[float, float, float, float]]:
    """Per engine: (GNC step median us, p99 us, uvpilot sim us/step, real-time factor)."""
    out = {}
    for engine in PIPELINES:
        meds, p99s = [], []
        for _ in range(repeats):
            t = gnc_step_times_us(mission, engine, steps)
            meds.append(float(np.median(t)))
            p99s.append(float(np.percentile(t, 99)))
        sim_us, rtf = sim_us_per_step(mission, engine, repeats)
        out[engine] = (statistics.median(meds), statistics.median(p99s), sim_us, rtf)
    return out


def main() -> int:
    logging.getLogger("uvpilot").setLevel(logging.ERROR)  # the kernels' compile notices, every run
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--steps", type=int, default=10_000, help="GNC steps timed per repeat (at most the mission's)")
    ap.add_argument("--laws", nargs="*", default=list(SF_CONTROL_LAWS))
    ap.add_argument("mission", nargs="?", default=str(ROOT / "missions/thesis/sf-scenario1.yaml"))
    args = ap.parse_args()
    base = load_mission(Path(args.mission))
    print(f"{Path(args.mission).name}: medians of {args.repeats} repeats; each engine on its own plant")
    for law in args.laws:
        mission = replace(base, control=replace(base.control, law=law))
        gnc_step_times_us(mission, "compiled", 3)  # compile or load the kernels (and the cached design) first
        res = bench(mission, args.repeats, args.steps)
        print(f" {law}")
        for engine, (med, p99, sim_us, rtf) in res.items():
            print(f"  {engine:9s} GNC step median {med:7.2f} us, p99 {p99:7.2f} us; uvpilot sim {sim_us:7.2f} "
                  f"us/step, real-time factor x{rtf:.0f}")
        ref, com = res["reference"], res["compiled"]
        print(f"  compiled / reference: GNC step median x{ref[0] / com[0]:.1f}, uvpilot sim per step "
              f"x{ref[2] / com[2]:.1f}")
        calm = replace(mission, sim=replace(mission.sim, disturbances=()))
        (ref_us, ref_rtf), (com_us, com_rtf) = (sim_us_per_step(calm, e, args.repeats) for e in PIPELINES)
        print(f"  calm: uvpilot sim reference {ref_us:7.2f} us/step (x{ref_rtf:.0f} real time), compiled whole run "
              f"{com_us:7.2f} us/step (x{com_rtf:.0f}): x{ref_us / com_us:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
