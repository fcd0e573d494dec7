"""Benchmark: online re-synthesis of the quadrotor's quad-aftc (issue 12.2), printed, never asserted.

0. Which 4.2.3 fault missions the question is meaningful on: per mission, the PWM each motor needs to
   hover at its true effectiveness, ``u_hover / (1 - l)``, against pwm_max, and the most level thrust
   the faulty motors can make against the weight (:func:`uvpilot.models.quadrotor.max_level_thrust_n`).
   Where either fails no design can hold the hover: the mission is flown with and without re-synthesis
   anyway and its crash times printed, but it is left out of the tracking comparison.
1. Time from the estimate settling to the new gain in use, as the daemon spends it: a
   :class:`DesignWorker` (a fresh ``spawn`` process, as the daemon starts one) solves the re-design for
   the effectiveness the in-process run settled at into an empty cache (cold) and into a warm one (the
   same level again), then the event loop's side: the cached load (``cached_only``) and the law's
   adoption. Printed per mission: the worker's wall time (process start, imports, solve), the solve time
   it reports, the load + adoption time and their sum (what "new gain in use after N s" says, less at
   most one control period).
2. Tracking with and without re-synthesis on the meaningful missions, in-process with ``delay_s`` = the
   cold worker time of part 1 (whole 0.01 s steps): when the estimate settled and the gain switched
   (switch - settle = the configured delay), and the position error |p - p_ref| (the carrot, 1 m above
   the origin) RMS and max over the 10 s before the switch, the 10 s after it and from the switch to the
   end, with and without re-synthesis (the run without is split at the same time; before the switch the
   two runs are one).

Re-synthesis settings: threshold 0.9 (scenario 3's 0.75 would never fall below the default 0.7), settle_s
3, band 0.02 (the adaptive estimate of (144) settles smoothly: its slowest pole is -0.31 / s).

Run with `.venv/bin/python benchmarks/bench_quad_resynthesis.py [--repeats 3] [--engine compiled]`.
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
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.control.params import ResynthesisParams  # noqa: E402
from uvpilot.control.quad_aftc import QuadAdaptiveController, design_quad_aftc  # noqa: E402
from uvpilot.control.synthesis_cache import SynthesisCache  # noqa: E402
from uvpilot.loading.catalogue import load_airframe  # noqa: E402
from uvpilot.loading.configs import parse_config  # noqa: E402
from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.models.quadrotor import MOTOR_NAMES, max_level_thrust_n  # noqa: E402
from uvpilot.service.design_worker import DesignWorker, PendingDesign, cached_only  # noqa: E402
from uvpilot.sitl.inprocess import SimRun, run_mission  # noqa: E402

MISSIONS = ("missions/thesis/quad-4.2-scenario1a.yaml", "missions/thesis/quad-4.2-scenario1b.yaml",
            "missions/thesis/quad-4.2-scenario2.yaml", "missions/thesis/quad-4.2-scenario3.yaml")
RS = ResynthesisParams(enabled=True, threshold=0.9, settle_s=3.0, band=0.02)
CONFIG = """vehicle: quadrotor
airframe: thesis-4.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 100
control: {law: quad-aftc, resynthesis: {enabled: true, threshold: 0.9, settle_s: 3, band: 0.02}}
"""
WINDOW_S = 10.0


def _true_effectiveness(mission) -> np.ndarray:  # type: ignore[no-untyped-def]
    eff = np.ones(4)
    for f in mission.sim.faults:
        eff[MOTOR_NAMES.index(f.motor)] *= 1.0 - f.spec.value
    return eff


def _fly(mission, rs: ResynthesisParams | None, engine: str) -> SimRun:  # type: ignore[no-untyped-def]
    sim = dataclasses.replace(mission.sim, engine=engine)
    control = mission.control if rs is None else dataclasses.replace(mission.control, resynthesis=rs)
    return run_mission(dataclasses.replace(mission, sim=sim, control=control))


def part_feasibility(engine: str) -> list[str]:
    q = load_airframe("thesis-4.1")
    print("0. can the faulty quadrotor hover at all? (true effectiveness; thesis-4.1: u_hover "
          f"{q.hover_pwm:.4f}, pwm_max {q.pwm_max:g}, weight {q.weight_n:.2f} N)")
    meaningful = []
    for name in MISSIONS:
        m = load_mission(ROOT / name)
        eff = _true_effectiveness(m)
        need = q.hover_pwm / eff
        level_n = max_level_thrust_n(q, eff)
        ok = bool(np.all(need <= q.pwm_max) and level_n >= q.weight_n)
        print(f"   {Path(name).name:<28} effectiveness {np.round(eff, 2).tolist()}: hover PWM needed "
              f"{np.round(need, 4).tolist()} (max {need.max():.4f} vs {q.pwm_max:g}); most level thrust "
              f"{level_n:.2f} N vs {q.weight_n:.2f} N: {'can hover' if ok else 'CANNOT hover'}")
        if ok:
            meaningful.append(name)
            continue
        on, off = _fly(m, RS, engine), _fly(m, None, engine)
        for label, run in (("with", on), ("without", off)):
            s = run.summary
            print(f"      {label:<7} re-synthesis: {'crashed at t = %.2f s' % s.crash_t_s if s.crashed else 'no crash'}"
                  f"; re-designs: {[(e.request.channel, round(e.request.effectiveness, 3), e.error) for e in run.resyntheses]}")
    print(f"   -> the tracking comparison flies {', '.join(Path(n).name for n in meaningful)}")
    return meaningful


async def _worker_s(solve, cfg, params) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    worker = DesignWorker(PendingDesign(cfg, params, "bench", "quad-aftc", job=solve))
    t0 = time.perf_counter()
    try:
        worker.start()
        solve_s = await worker.wait()
    finally:
        worker.stop()
    return time.perf_counter() - t0, solve_s


def part_timing(missions: list[str], engine: str, repeats: int) -> float:
    print("\n1. estimate settled -> new gain in use (daemon's path: worker process, then cached load + adoption)")
    print(f"   {'mission':<28} {'effectiveness':<30} {'cache':>5} {'worker wall s':>14} {'solve s':>8} "
          f"{'load+adopt ms':>14} {'total s':>8}")
    q = load_airframe("thesis-4.1")
    cfg = parse_config(CONFIG, "bench.yaml")
    healthy = design_quad_aftc(q, cache=SynthesisCache())
    worst = 0.0
    for name in missions:
        run = _fly(load_mission(ROOT / name), RS, engine)
        if not run.resyntheses:
            print(f"   {Path(name).name:<28} no estimate settled")
            continue
        lam = tuple(run.resyntheses[0].request.solve.keywords["effectiveness"])
        for warm in (False, True):
            walls, solves, adopts = [], [], []
            for _ in range(repeats):
                with tempfile.TemporaryDirectory() as d:
                    law = QuadAdaptiveController(healthy, Path(d))
                    solve = law.resynthesis_solve(lam)
                    if warm:
                        asyncio.run(_worker_s(solve, cfg, q))
                    w, s = asyncio.run(_worker_s(solve, cfg, q))
                    t0 = time.perf_counter()
                    with cached_only():
                        new = solve()
                    law.adopt_resynthesis(new)
                    walls.append(w)
                    solves.append(s)
                    adopts.append(time.perf_counter() - t0)
            w, s, a = statistics.median(walls), statistics.median(solves), statistics.median(adopts)
            if not warm:
                worst = max(worst, w + a)
            print(f"   {Path(name).name:<28} {str(np.round(lam, 3).tolist()):<30} {'warm' if warm else 'cold':>5} "
                  f"{w:14.2f} {s:8.3f} {a * 1e3:14.1f} {w + a:8.2f}")
    print(f"   (median of {repeats}; cold: an empty cache, so the worker solves Theorem 6 for the faulty model and "
          f"the Theorem 5 baseline Gamma comes from; warm: both cached)")
    return worst


def _errors(run: SimRun) -> tuple[np.ndarray, np.ndarray]:
    tr = run.trace
    d = np.sqrt(sum((tr.column(f"{a}_m") - tr.column(f"{a}_ref_m")) ** 2 for a in ("north", "east", "up")))
    return tr.column("t_s"), d


def _rms_max(t: np.ndarray, d: np.ndarray, lo: float, hi: float) -> str:
    keep = (t >= lo) & (t < hi) & np.isfinite(d)
    if not keep.any():
        return f"{'-':>15}"
    return f"{math.sqrt(float(np.mean(d[keep] ** 2))):7.4f}/{float(d[keep].max()):7.4f}"


def part_tracking(missions: list[str], engine: str, delay_s: float) -> None:
    delay_s = math.ceil(delay_s * 100) / 100
    rs = dataclasses.replace(RS, delay_s=delay_s)
    print(f"\n2. tracking with and without re-synthesis (in-process, engine {engine}, delay_s {delay_s:.2f} s = the "
          f"cold worker time above)")
    print(f"   {'mission':<28} {'settled':>8} {'switch':>7} {'re-syn':>6} {'10 s before':>15} {'10 s after':>15} "
          f"{'after to end':>15}")
    for name in missions:
        m = load_mission(ROOT / name)
        on, off = _fly(m, rs, engine), _fly(m, None, engine)
        if not on.resyntheses or on.resyntheses[0].in_use_t_s is None:
            print(f"   {Path(name).name:<28} no re-synthesis ({[e.error for e in on.resyntheses]})")
            continue
        ev = on.resyntheses[0]
        t_sw = ev.in_use_t_s
        assert t_sw is not None
        for label, run in (("yes", on), ("no", off)):
            t, d = _errors(run)
            print(f"   {Path(name).name:<28} {ev.request.t_s:8.2f} {t_sw:7.2f} {label:>6} "
                  f"{_rms_max(t, d, t_sw - WINDOW_S, t_sw)} {_rms_max(t, d, t_sw, t_sw + WINDOW_S)} "
                  f"{_rms_max(t, d, t_sw, math.inf)}"
                  + ("" if run.summary.completed else "  (not completed)"))
        print(f"   {'':<28} settled at {ev.request.channel} {ev.request.effectiveness:.3f}; "
              f"{len(on.resyntheses)} re-design(s)")
    print("   position error |p - p_ref| in m, RMS/max; the 4.2 missions hover at (0, 0, 1 m) after the fault")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--engine", choices=("compiled", "reference"), default="compiled")
    args = ap.parse_args()
    logging.basicConfig(level=logging.ERROR)
    missions = part_feasibility(args.engine)
    worst = part_timing(missions, args.engine, args.repeats)
    part_tracking(missions, args.engine, worst)


if __name__ == "__main__":
    main()
