"""Benchmark: the 4.4 laws (lpv-ftc, lpv-lqr) on the USV's compiled engine beside the Python reference, in the
same run (issue 12, section 1).

For each shipped 4.4 mission (thesis 4.4.4 mass and rudder-fault cases, flown on the LPV model (178)): the GNC
step alone (median and p99: the law, its mass estimator and fault observer, the fault decisions, the path
follower and the allocation), the closed loop stepped from Python (GNC step + vehicle step + navigation, as the
daemon and the world step them), and ``uvpilot sim``'s in-process loop per step with its real-time factor. Each
figure is the median over the repeats. Printed, never asserted: shared machines are noisy.

Run with `.venv/bin/python benchmarks/bench_lpv_kernels.py` (the kernels compile on the first run).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_kernels import ENGINES, _parts, closed_loop_us_per_step, gnc_step_times_us  # noqa: E402
from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.sitl.inprocess import run_mission  # noqa: E402

MISSIONS = ("lpv-scenario1.yaml", "lpv-scenario2.yaml", "lpv-scenario2-lqr.yaml")


def bench(mission, repeats: int) -> dict[str, tuple[float, float, float, float, float]]:
    """Per engine: (GNC step median us, p99 us, loop from Python us/step, uvpilot sim us/step, real-time factor)."""
    out = {}
    for engine in ENGINES:
        meds, p99s = [], []
        for _ in range(repeats):
            t = gnc_step_times_us(mission, engine, 20_000)
            meds.append(float(np.median(t)))
            p99s.append(float(np.percentile(t, 99)))
        loop = statistics.median(closed_loop_us_per_step(mission, engine, 20_000) for _ in range(repeats))
        m = replace(mission, sim=replace(mission.sim, engine=engine))
        runs = [run_mission(m) for _ in range(repeats)]
        sim_us = statistics.median(r.summary.wall_time_s / len(r.trace) * 1e6 for r in runs)
        rtf = statistics.median(r.summary.real_time_factor for r in runs)
        out[engine] = (statistics.median(meds), statistics.median(p99s), loop, sim_us, rtf)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("missions", nargs="*", default=[str(ROOT / "missions/thesis" / m) for m in MISSIONS])
    args = ap.parse_args()
    for name in args.missions:
        mission = load_mission(Path(name))
        _parts(mission, "compiled")  # compile or load the kernels (and the cached design) before any timing
        print(f"{Path(name).name} ({mission.control.law}): medians of {args.repeats} repeats")
        res = bench(mission, args.repeats)
        for engine, (med, p99, loop, sim_us, rtf) in res.items():
            print(f"  {engine:9s} GNC step median {med:7.2f} us, p99 {p99:7.2f} us; loop stepped from Python "
                  f"{loop:7.2f} us/step; uvpilot sim {sim_us:7.2f} us/step, real-time factor x{rtf:.0f}")
        ref, com = res["reference"], res["compiled"]
        print(f"  compiled / reference: GNC step median x{ref[0] / com[0]:.1f}, loop stepped from Python "
              f"x{ref[2] / com[2]:.1f}, uvpilot sim per step x{ref[3] / com[3]:.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
