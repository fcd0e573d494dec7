"""Benchmark: a fleet of N route-following USVs in one world at 50 Hz, the wall time of each world period.

Each boat of a square grid (80 m apart) flies its own 40 m square at 1.5 m/s (no formation), in
the in-process world (uvpilot/sitl/world.py), once with every boat stepped alone (the per-vehicle
path: each boat's compiled pipeline and plant called from Python, its trace row built from a dict,
the separations by numpy over all pairs) and once with the batch (one compiled call per period for
every boat, the separations by a compiled kernel), in the same run. The goal (issue 12): a fleet of
1,000 USVs stepped in real time, <= 20 ms per 20 ms period. Printed, never asserted: the median
and p99 of the period's wall time, and whether the largest N meets 20 ms.

Run with `.venv/bin/python benchmarks/bench_fleet.py [--sizes 10 100 1000] [--sim-s 5] [--profile] [--memory]`.
``--profile`` prints where the per-vehicle path spends a period at the largest N (cProfile).
``--memory`` flies the largest N batched twice more under tracemalloc, keeping every trace row and one a
second (``trace_every_s: 1``), and prints each run's peak of traced memory (numpy's arrays included).
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.fleet import Fleet, parse_fleet  # noqa: E402
from uvpilot.sitl.world import run_fleet  # noqa: E402

PERIOD_MS = 20.0  # 50 Hz


def grid_fleet(n: int, sim_s: float, spacing_m: float = 80.0, side_m: float = 40.0,
               trace_every_s: float | None = None) -> Fleet:
    """N boats on a square grid, each flying a square of ``side_m`` from its own corner, none with a system id
    (one in-process world puts none of them on a link): a fleet file's ``grid:`` entry."""
    thinning = "" if trace_every_s is None else f"trace_every_s: {trace_every_s}\n"
    square = [[side_m, 0.0], [side_m, side_m], [0.0, side_m], [0.0, 0.0]]
    text = f"""name: grid of {n}
{thinning}vehicles:
  - grid:
      name: v
      count: {n}
      spacing_m: {spacing_m}
      mission:
        vehicle: usv
        vessel: thesis-3.1
        home: {{lat_deg: 31.3, lon_deg: 121.4}}
        speed_mps: 1.5
        waypoints: {square}
        sim: {{start: {{north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 1.5}}, duration_s: {sim_s}}}
"""
    return parse_fleet(text, f"<grid of {n}>", base_dir=ROOT)


def _rows(trace) -> np.ndarray:
    return np.column_stack([trace.column(name) for name in trace.names])


def _peak_mb(fleet: Fleet) -> tuple[float, object]:
    """The peak of traced memory while ``fleet`` is flown batched (its setup included), and the run."""
    tracemalloc.start()
    try:
        run = run_fleet(fleet, batch=True)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 1e6, run


def _figures(ticks_s: np.ndarray) -> tuple[float, float]:
    ms = ticks_s * 1e3
    return float(np.median(ms)), float(np.percentile(ms, 99))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    ap.add_argument("--sim-s", type=float, default=5.0, help="simulated seconds per run (50 Hz periods)")
    ap.add_argument("--profile", action="store_true", help="profile the per-vehicle path at the largest N")
    ap.add_argument("--memory", action="store_true",
                    help="peak memory at the largest N, every trace row kept and one a second")
    args = ap.parse_args()
    print(f"fleet benchmark: N USVs each flying its own square, {args.sim_s:g} s simulated at 50 Hz; "
          f"wall time per world period (goal: <= {PERIOD_MS:g} ms)")
    verdict = None
    for n in args.sizes:
        t0 = time.perf_counter()
        fleet = grid_fleet(n, args.sim_s)
        load_s = time.perf_counter() - t0
        lines = []
        for label, batch in (("per vehicle", False), ("batched", True)):
            t0 = time.perf_counter()
            run = run_fleet(fleet, batch=batch)
            total_s = time.perf_counter() - t0
            med, p99 = _figures(run.tick_wall_s)
            lines.append((label, med, p99, total_s, run))
        base = lines[0][1]
        print(f"  N = {n:4d} (fleet read in {load_s:.1f} s; {len(lines[1][4].tick_wall_s)} periods):")
        for label, med, p99, total_s, run in lines:
            print(f"    {label:11s}: median {med:8.3f} ms, p99 {p99:8.3f} ms per period "
                  f"({med / n * 1e3:6.2f} us per boat; x{base / med:5.1f}); run with setup {total_s:6.1f} s")
        print(f"    {lines[1][4].describe_stepping()}")
        same = all(np.array_equal(_rows(lines[0][4].runs[k].trace), _rows(lines[1][4].runs[k].trace), equal_nan=True)
                   for k in lines[0][4].runs)
        print(f"    traces bit-equal between the paths: {same}; closest pair "
              f"{lines[1][4].vehicles.distance_m if lines[1][4].vehicles else float('nan'):.3f} m both: "
              f"{lines[0][4].vehicles == lines[1][4].vehicles}")
        verdict = (n, lines[1][1], lines[1][2])
    if verdict is not None:
        n, med, p99 = verdict
        meets = "meets" if p99 <= PERIOD_MS else ("meets at the median, not at p99," if med <= PERIOD_MS else
                                                  "does NOT meet")
        print(f"  N = {n}: the batched world {meets} the {PERIOD_MS:g} ms period (median {med:.2f} ms, p99 {p99:.2f} ms)")
    if args.memory:
        n = args.sizes[-1]
        full_mb, full = _peak_mb(grid_fleet(n, args.sim_s))
        thin_mb, thin = _peak_mb(grid_fleet(n, args.sim_s, trace_every_s=1.0))
        rows = sum(len(r.trace) for r in full.runs.values())
        kept = sum(len(r.trace) for r in thin.runs.values())
        print(f"  N = {n}, {args.sim_s:g} s, batched, peak traced memory: every row {full_mb:.1f} MB ({rows} rows), "
              f"a row a second {thin_mb:.1f} MB ({kept} rows kept; x{full_mb / thin_mb:.2f})")
    if args.profile:
        n = args.sizes[-1]
        fleet = grid_fleet(n, min(args.sim_s, 2.0))
        prof = cProfile.Profile()
        prof.enable()
        run = run_fleet(fleet, batch=False)
        prof.disable()
        out = io.StringIO()
        stats = pstats.Stats(prof, stream=out).sort_stats("cumulative")
        stats.print_callees("run_fleet")  # the loop's parts (and the setup's: plant, pipeline) by total time
        print(f"  profile of the per-vehicle path, N = {n}, {len(run.tick_wall_s)} periods, "
              f"{run.tick_wall_s.sum():.1f} s in the loop of {run.wall_time_s:.1f} s (what run_fleet calls):")
        print(out.getvalue())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
