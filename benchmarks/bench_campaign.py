"""Benchmark: fault-campaign throughput, USV cases of up to 400 s simulated at 50 Hz on local workers.

Run with `.venv/bin/python benchmarks/bench_campaign.py [--cases N] [--workers K]`. It flies the
first N cases of a rudder-fault campaign on the shipped base mission campaigns/usv-rudder (a
400 s sim at dt 0.02 s; a case ends early when the route is finished, as every case does) on
K local processes (uvpilot.campaign.execute.run_cases, what `uvpilot campaign` runs), and
prints the cases per second, the simulated steps per second, and the projected time for
10,000 cases of a full 400 s (20,000 steps each): the goal of issue 12.3 is <= 10 minutes on
2 cores. Nothing is asserted: shared machines are noisy.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.campaign.cases import expand  # noqa: E402
from uvpilot.campaign.execute import run_cases  # noqa: E402
from uvpilot.loading.campaign import parse_campaign  # noqa: E402

SPEC = """\
mission: campaigns/usv-rudder
duration_s: 400
laws: [adaptive-ftc, los-heading]
faults:
  - kind: loe
    actuator: rudder
    value: {from: 0.0, to: 0.9, count: 4}
    start_s: {from: 20, to: 200, count: 4}
current:
  speed_mps: [0.0, 0.25, 0.5]
  direction_deg: 30
"""

GOAL_CASES = 10_000
GOAL_STEPS_PER_CASE = 20_000  # 400 s at 50 Hz
GOAL_S = 600.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()

    spec = parse_campaign(SPEC, str(ROOT / "benchmarks" / "bench-campaign.yaml"))
    cases = expand(spec)[:args.cases]
    rows: list[dict] = []
    t0 = time.perf_counter()
    run_cases(spec.mission, cases, rows.append, workers=args.workers)
    wall = time.perf_counter() - t0
    load = os.getloadavg()[0]  # other work on the machine during the run, said beside the figures
    dt_s = spec.mission.sim.dt_s
    steps = sum(int(round(r["sim_time_s"] / dt_s)) + 1 for r in rows if not r["error"])
    errors = sum(1 for r in rows if r["error"])
    rate = len(rows) / wall
    step_rate = steps / wall
    projected = GOAL_CASES * GOAL_STEPS_PER_CASE / step_rate
    print(f"campaign: {len(rows)} USV cases ({errors} errors) on {args.workers} workers in {wall:.1f} s: "
          f"{rate:.2f} cases/s, {steps} steps simulated ({steps * dt_s:.0f} s at {1 / dt_s:.0f} Hz), "
          f"{step_rate:,.0f} steps/s ({1e6 / step_rate * args.workers:.0f} us per step per worker; "
          f"load average {load:.1f} on {os.cpu_count()} cores)")
    print(f"campaign: projected for {GOAL_CASES:,} cases of 400 s at 50 Hz: {projected / 60:.1f} min "
          f"(goal <= {GOAL_S / 60:.0f} min on 2 cores: {projected / GOAL_S:.1f}x too slow)"
          if projected > GOAL_S else
          f"campaign: projected for {GOAL_CASES:,} cases of 400 s at 50 Hz: {projected / 60:.1f} min "
          f"(goal <= {GOAL_S / 60:.0f} min on 2 cores: met)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
