"""Benchmark: online re-synthesis from a settled fault estimate (issue 12.2), printed, never asserted.

1. Time from detection to the new gain in use, as the daemon spends it: a :class:`DesignWorker`
   (a fresh ``spawn`` process, as the daemon starts one) solves the 4.4 design for a rudder of
   effectiveness l into an empty cache (cold) and into the warm one (the same level again), then the
   event loop's side: the cached load (``cached_only``) and the law's adoption. Printed per l: the
   worker's wall time from start to answer (process start, imports and solve), the solve time it
   reports, the load + adoption time, and their sum (what "new gain in use after N s" says, less
   at most one control period).
2. Tracking with and without re-synthesis on the 4.4 rudder-fault mission
   (missions/thesis/lpv-scenario2.yaml: 50 % rudder from 4 s, 45 deg route)
   and on the same fault over a route with three gentle turns after it (the tests' mission), for
   both 4.4 laws, in-process with ``delay_s`` = the cold worker time measured in part 1. Printed: when
   the estimate settled and the gain switched, and the heading error RMS (psi - psi_d) and
   cross-track RMS before and after the switch, with and without re-synthesis (the run without uses
   the same split time; before the switch the two runs are the same).
3. The 4.3 fault missions (missions/thesis/aftc-scenario1.yaml, aftc-scenario2.yaml): printed as not
   applicable, with why: their faults are additive yaw moments and the 4.3 law estimates that moment,
   not an effectiveness, so no effectiveness estimate settles and B is not scaled.

Run with `.venv/bin/python benchmarks/bench_resynthesis.py [--repeats 3] [--levels 0.5 0.42 0.3]`.
"""

from __future__ import annotations

import argparse
import asyncio
import dataclasses
import logging
import math
import statistics
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.control.lpv_design import design  # noqa: E402
from uvpilot.control.params import ControlParams, ResynthesisParams  # noqa: E402
from uvpilot.control.tracking import LpvFtcTracking, make_controller  # noqa: E402
from uvpilot.loading.catalogue import load_vessel  # noqa: E402
from uvpilot.loading.configs import parse_config  # noqa: E402
from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.service.design_worker import DesignWorker, PendingDesign, cached_only  # noqa: E402
from uvpilot.sitl.inprocess import SimRun, run_mission  # noqa: E402

sys.path.insert(0, str(ROOT / "tests"))
from test_resynthesis_mission import MISSION as TURNS_MISSION  # noqa: E402

#: the 4.4.4 rudder-fault mission (lpv-scenario2-lqr.yaml is the same with law lpv-lqr: both laws fly here)
LPV_MISSIONS = ("missions/thesis/lpv-scenario2.yaml",)
AFTC_MISSIONS = ("missions/thesis/aftc-scenario1.yaml", "missions/thesis/aftc-scenario2.yaml")
CONFIG = """vehicle: usv
vessel: thesis-4.3
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 0.5
control: {law: lpv-lqr}
"""


async def _worker_s(level: float, cache_dir: Path) -> tuple[float, float]:
    """(wall s from start to answer, solve s the worker reports) for one worker solving ``level``."""
    vessel = load_vessel("thesis-4.3")
    cfg = parse_config(CONFIG, "bench.yaml")
    solve = _solve_into(vessel, level, cache_dir)
    worker = DesignWorker(PendingDesign(cfg, vessel, f"RUD {level}", "lpv-lqr", job=solve))
    t0 = time.perf_counter()
    try:
        worker.start()
        solve_s = await worker.wait()
    finally:
        worker.stop()
    return time.perf_counter() - t0, solve_s


def _solve_into(vessel, level: float, cache_dir: Path):  # type: ignore[no-untyped-def]
    """The law's own re-design call (LpvFtcTracking.resynthesis_solve) pointed at ``cache_dir``."""
    return partial(design, vessel.lpv, cache_dir, rudder_effectiveness=level)


def _adopt_s(level: float, cache_dir: Path) -> float:
    """The event loop's side after the worker: the cached load and the law's adoption, s."""
    vessel = load_vessel("thesis-4.3")
    ctrl = make_controller(vessel, ControlParams(law="lpv-lqr"))
    assert isinstance(ctrl, LpvFtcTracking)
    t0 = time.perf_counter()
    with cached_only():
        new = _solve_into(vessel, level, cache_dir)()
    ctrl.adopt_resynthesis(new)
    return time.perf_counter() - t0


def part_timing(levels: list[float], repeats: int) -> float:
    print("1. detection -> new gain in use (daemon's path: worker process, then cached load + adoption)")
    print(f"   {'l':>5} {'cache':>5} {'worker wall s':>14} {'solve s':>8} {'load+adopt ms':>14} {'total s':>8}")
    cold_walls = []
    for level in levels:
        for warm in (False, True):
            walls, solves, adopts = [], [], []
            for _ in range(repeats):
                with tempfile.TemporaryDirectory() as d:
                    cache = Path(d)
                    if warm:
                        asyncio.run(_worker_s(level, cache))
                    w, s = asyncio.run(_worker_s(level, cache))
                    walls.append(w)
                    solves.append(s)
                    adopts.append(_adopt_s(level, cache))
            w, s, a = statistics.median(walls), statistics.median(solves), statistics.median(adopts)
            if not warm:
                cold_walls.append(w + a)
            print(f"   {level:5.2f} {'warm' if warm else 'cold':>5} {w:14.2f} {s:8.3f} {a * 1e3:14.1f} {w + a:8.2f}")
    print(f"   (median of {repeats}; 'warm': the same level solved before, a cache hit in the worker)")
    return max(cold_walls)


def _split_rms(run: SimRun, t_switch: float) -> tuple[float, float, float, float]:
    """(heading RMS deg before, after; xtrack RMS m before, after) about ``t_switch``."""
    t, psi, psi_d, x = (run.trace.column(c) for c in ("t_s", "psi_rad", "psi_d_rad", "xtrack_m"))
    err = np.degrees(np.arctan2(np.sin(psi - psi_d), np.cos(psi - psi_d)))
    ok = np.isfinite(err) & np.isfinite(x)

    def rms(v: np.ndarray, keep: np.ndarray) -> float:
        return float(np.sqrt(np.mean(v[keep] ** 2))) if keep.any() else math.nan

    before, after = ok & (t < t_switch), ok & (t >= t_switch)
    return rms(err, before), rms(err, after), rms(x, before), rms(x, after)


def _fly(mission, law: str, rs: ResynthesisParams) -> SimRun:  # type: ignore[no-untyped-def]
    return run_mission(dataclasses.replace(mission, control=dataclasses.replace(mission.control, law=law,
                                                                               resynthesis=rs)))


def part_tracking(delay_s: float) -> None:
    delay_s = math.ceil(delay_s * 100) / 100  # whole control periods of 0.01 s
    rs = ResynthesisParams(enabled=True, threshold=0.7, settle_s=2.0, band=0.05, delay_s=delay_s)
    print(f"\n2. tracking with and without re-synthesis (in-process, threshold 0.7, settle 2 s, band 0.05, "
          f"delay_s {delay_s:.2f} s = the cold worker time above)")
    print(f"   {'mission':<36} {'law':<8} {'settled':>8} {'l_hat':>6} {'switch':>7} {'re-syn':>6} "
          f"{'hdg RMS before':>15} {'hdg RMS after':>14} {'xtrack before':>14} {'xtrack after':>13}")
    with tempfile.TemporaryDirectory() as d:
        turns = Path(d) / "rudder-fault-turns.yaml"
        turns.write_text(TURNS_MISSION)
        missions = [(m, load_mission(ROOT / m)) for m in LPV_MISSIONS] + [("tests' turning route", load_mission(turns))]
        for name, mission in missions:
            for law in ("lpv-ftc", "lpv-lqr"):
                on = _fly(mission, law, rs)
                off = _fly(mission, law, dataclasses.replace(rs, enabled=False))
                if not on.resyntheses or on.resyntheses[0].in_use_t_s is None:
                    print(f"   {name:<36} {law:<8} no re-synthesis ({[e.error for e in on.resyntheses]})")
                    continue
                ev = on.resyntheses[0]
                t_sw = ev.in_use_t_s
                assert t_sw is not None
                for label, run in (("yes", on), ("no", off)):
                    hb, ha, xb, xa = _split_rms(run, t_sw)
                    print(f"   {name:<36} {law:<8} {ev.request.t_s:8.2f} {ev.request.effectiveness:6.3f} "
                          f"{t_sw:7.2f} {label:>6} {hb:15.3f} {ha:14.3f} {xb:14.4f} {xa:13.4f}")
                if len(on.resyntheses) > 1:
                    print(f"   {'':<36} (and {len(on.resyntheses) - 1} more re-designs)")
    print("   heading RMS in deg, cross-track RMS in m; before/after: t < / >= the switch; the 4.4 thesis missions "
          "end at their waypoint (about 18.7 s)")


def part_aftc() -> None:
    print("\n3. the 4.3 fault missions")
    for m in AFTC_MISSIONS:
        mission = load_mission(ROOT / m)
        print(f"   {m}: law {mission.control.law}: not applicable: the fault is an additive yaw moment and the law "
              f"estimates that moment (FTC_F_YAW, N m), not an effectiveness; the input matrix B is unchanged, "
              f"so there is no faulty B to re-design for (control.resynthesis refuses the law)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--levels", type=float, nargs="+", default=[0.5, 0.42, 0.3])
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)
    worst = part_timing(args.levels, args.repeats)
    part_tracking(worst)
    part_aftc()


if __name__ == "__main__":
    main()
