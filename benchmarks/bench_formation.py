"""Benchmark: a formation of N boats in one process, wall seconds per simulated second, and how it grows with N.

Each formation is a leaderless consensus ring of N USVs (a ring is biconnected, as a
consensus formation must be) in a line abreast 20 m apart, flown in the in-process world
(uvpilot/sitl/world.py) with every vehicle hearing every other one's GLOBAL_POSITION_INT /
ATTITUDE values each step, as over a shared radio channel. Printed, never asserted:
medians over repeats, and the growth exponent b of wall ~ N^b fitted over the sizes.

Run with `.venv/bin/python benchmarks/bench_formation.py [--sizes 3 10 50] [--sim-s 10]`.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.fleet import parse_fleet  # noqa: E402
from uvpilot.sitl.world import run_fleet  # noqa: E402


def ring_fleet(n: int, sim_s: float) -> str:
    """N boats abreast, 20 m apart, in a consensus ring moving north at 1.5 m/s."""
    names = [f"v{i:03d}" for i in range(n)]
    vehicles = []
    places = []
    for i, name in enumerate(names):
        right = 20.0 * (i - (n - 1) / 2.0)
        vehicles.append(f"""  - name: {name}
    system_id: {i + 1}
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {{lat_deg: 31.3, lon_deg: 121.4}}
      speed_mps: 1.5
      waypoints: [[0, 0]]
      sim: {{start: {{north_m: 0, east_m: {right}, heading_deg: 0, speed_mps: 1.5}}, duration_s: {sim_s}}}""")
        places.append(f"    - {{name: {name}, forward_m: 0, right_m: {right}}}")
    edges = ", ".join(f"[{names[i]}, {names[(i + 1) % n]}]" for i in range(n))
    return ("vehicles:\n" + "\n".join(vehicles) + "\nformation:\n  kind: consensus\n"
            "  reference: {speed_mps: 1.5, heading_deg: 0}\n"
            "  avoidance: {d_max_m: 10, d_min_m: 5}\n  members:\n" + "\n".join(places) + f"\n  graph: [{edges}]\n")


def wall_per_sim_s(n: int, sim_s: float) -> float:
    fleet = parse_fleet(ring_fleet(n, sim_s), f"<ring of {n}>", base_dir=ROOT)
    t0 = time.perf_counter()
    run = run_fleet(fleet)
    wall = time.perf_counter() - t0
    return wall / run.sim_time_s


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[3, 10, 50])
    ap.add_argument("--sim-s", type=float, default=10.0, help="simulated seconds per run (50 Hz)")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    medians = []
    print(f"formation benchmark: consensus ring of N USVs, {args.sim_s:g} s simulated at 50 Hz, "
          f"median of {args.repeats}")
    for n in args.sizes:
        runs = [wall_per_sim_s(n, args.sim_s) for _ in range(args.repeats)]
        med = statistics.median(runs)
        medians.append(med)
        print(f"  N = {n:4d}: {med:8.4f} wall s per simulated s ({med / n * 1e3:7.2f} ms per vehicle-second), "
              f"real-time factor {1.0 / med:7.1f}")
    if len(args.sizes) >= 2:
        b = np.polyfit(np.log(args.sizes), np.log(medians), 1)[0]
        print(f"  growth: wall ~ N^{b:.2f} over N = {args.sizes[0]}..{args.sizes[-1]}")
    return 0 if all(math.isfinite(m) for m in medians) else 1


if __name__ == "__main__":
    raise SystemExit(main())
