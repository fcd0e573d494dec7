"""Benchmark: fault-campaign throughput, USV cases of up to 400 s simulated at 50 Hz on local workers.

Run with `.venv/bin/python benchmarks/bench_campaign.py [--cases N] [--workers K] [--engine E]`. It flies the
first N cases of a rudder-fault campaign on the shipped base mission campaigns/usv-rudder (a
400 s sim at dt 0.02 s; a case ends early when the route is finished, as every case does) on
K local processes (uvpilot.campaign.execute.run_cases, what `uvpilot campaign` runs), and
prints the cases per second, the simulated steps per second, and the projected time for
10,000 cases of a full 400 s (20,000 steps each): the goal of issue 12.3 is <= 10 minutes on
2 cores. ``--engine`` is ``compiled`` (the default engine: the lpv-178 plant and both laws as kernels,
one call per case), ``reference`` (the Python engines) or ``both``, one after the other in the same
run. Nothing is asserted: shared machines are noisy.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from dataclasses import replace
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
    ap.add_argument("--engine", choices=("compiled", "reference", "both"), default="compiled")
    args = ap.parse_args()

    spec = parse_campaign(SPEC, str(ROOT / "benchmarks" / "bench-campaign.yaml"))
    cases = expand(spec)[:args.cases]
    for engine in ("reference", "compiled") if args.engine == "both" else (args.engine,):
        mission = replace(spec.mission, sim=replace(spec.mission.sim, engine=engine))
        measure(engine, mission, cases, args.workers)
    return 0


def measure(engine: str, mission, cases: list, workers: int) -> None:
    """Fly ``cases`` on ``workers`` processes and print the figures."""
    rows: list[dict] = []
    cpu0 = _cpu_s()
    t0 = time.perf_counter()
    run_cases(mission, cases, rows.append, workers=workers)
    wall = time.perf_counter() - t0
    cpu = _cpu_s() - cpu0  # this process and its finished workers: what a loaded machine does not inflate
    load = os.getloadavg()[0]  # other work on the machine during the run, said beside the figures
    dt_s = mission.sim.dt_s
    steps = sum(int(round(r["sim_time_s"] / dt_s)) + 1 for r in rows if not r["error"])
    errors = sum(1 for r in rows if r["error"])
    rate = len(rows) / wall
    step_rate = steps / wall
    projected = GOAL_CASES * GOAL_STEPS_PER_CASE / step_rate
    print(f"campaign ({engine}): {len(rows)} USV cases ({errors} errors) on {workers} workers in {wall:.1f} s: "
          f"{rate:.2f} cases/s, {steps} steps simulated ({steps * dt_s:.0f} s at {1 / dt_s:.0f} Hz), "
          f"{step_rate:,.0f} steps/s ({1e6 / step_rate * workers:.1f} us per step per worker; "
          f"load average {load:.1f} on {os.cpu_count()} cores)")
    print(f"campaign ({engine}): CPU time {cpu:.1f} s, {cpu / steps * 1e6:.1f} us per step; at that rate 10,000 "
          f"cases on {workers} cores: {GOAL_CASES * GOAL_STEPS_PER_CASE * cpu / steps / workers / 60:.1f} min")
    print(f"campaign ({engine}): projected for {GOAL_CASES:,} cases of 400 s at 50 Hz: {projected / 60:.1f} min "
          f"(goal <= {GOAL_S / 60:.0f} min on 2 cores: {projected / GOAL_S:.1f}x too slow)"
          if projected > GOAL_S else
          f"campaign ({engine}): projected for {GOAL_CASES:,} cases of 400 s at 50 Hz: {projected / 60:.1f} min "
          f"(goal <= {GOAL_S / 60:.0f} min on 2 cores: met)")


def _cpu_s() -> float:
    """User and system CPU seconds of this process and of its children that have ended."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


if __name__ == "__main__":
    raise SystemExit(main())
