"""Benchmark: GNC step time for the USV with ALOS, and the in-process simulation's real-time factor.

Run with `make bench` (or `.venv/bin/python benchmarks/bench_gnc.py`). Figures are
medians over repeated runs; nothing here is asserted: shared machines are noisy.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.catalogue import load_vessel
from uvpilot.vehicles.usv.pipeline import GncParams, GncPipeline  # noqa: E402
from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import run_mission  # noqa: E402
from uvpilot.vehicles.usv.plant import SimulatedUsv  # noqa: E402


def gnc_step_times_us(mission_path: Path, steps: int) -> np.ndarray:
    """Time GncPipeline.step alone, on the states a closed-loop run visits."""
    m = load_mission(mission_path)
    assert m.sim is not None
    vessel = load_vessel(m.vessel)
    vehicle = SimulatedUsv(vessel, m.sim)
    gnc = GncPipeline(GncParams(vessel=vessel, guidance=m.guidance, control=m.control))
    nav = vehicle.nav()
    gnc.start(m.route(), nav)
    out = np.empty(steps)
    clock = time.perf_counter_ns
    for i in range(steps):
        t0 = clock()
        o = gnc.step(nav, vehicle.dt_s)
        out[i] = (clock() - t0) / 1000.0
        if o.guidance is not None and o.guidance.finished:
            return out[: i + 1]
        vehicle.step(o.command)
        nav = vehicle.nav()
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--mission", default=str(ROOT / "missions/thesis/alos-scenario1.yaml"))
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()

    meds, p99s = [], []
    for _ in range(args.repeats):
        t = gnc_step_times_us(Path(args.mission), 20_000)
        meds.append(float(np.median(t)))
        p99s.append(float(np.percentile(t, 99)))
    rtf, wall = [], []
    for _ in range(args.repeats):
        run = run_mission(load_mission(args.mission))
        rtf.append(run.summary.real_time_factor)
        wall.append(run.summary.wall_time_s)
    print(f"mission: {Path(args.mission).relative_to(ROOT) if Path(args.mission).is_relative_to(ROOT) else args.mission}")
    print(f"GNC step (USV, ALOS, Hermite path), {args.repeats} runs of {len(t)} steps:")
    print(f"  median {statistics.median(meds):8.1f} us   p99 {statistics.median(p99s):8.1f} us"
          f"   (50 Hz budget 20000 us: {20000 / statistics.median(meds):.0f}x headroom at the median)")
    print(f"in-process simulation (GNC + RK4 vehicle, 2 substeps), {args.repeats} runs:")
    print(f"  real-time factor median {statistics.median(rtf):8.1f}x   "
          f"(wall {statistics.median(wall):.2f} s for {run.summary.sim_time_s:.0f} s simulated)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
