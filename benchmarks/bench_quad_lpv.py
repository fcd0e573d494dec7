"""Per-step time of the 4.4.5 quadrotor LPV controller and K_lqr; LMI synthesis cold (optional) and cached.

Run: .venv/bin/python benchmarks/bench_quad_lpv.py [--cold]
(--cold also times the uncached Theorem 9 solve over the 4 vertices, one to two minutes.)
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from uvpilot.control.quad_lpv import NOMINAL_VERTEX, QuadLpvController, QuadLpvParams, design_lpv
from uvpilot.control.synthesis_cache import DEFAULT_CACHE_DIR
from uvpilot.models.quadrotor import BatteryDrain, PayloadChange, QuadrotorSim, SensorNoise, load_airframe

warnings.filterwarnings("ignore", message="Solution may be inaccurate")


def _stats(samples: list[float]) -> str:
    us = np.array(samples) * 1e6
    return f"median {np.median(us):8.1f} us   p99 {np.percentile(us, 99):8.1f} us"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cold", action="store_true", help="also time the uncached synthesis")
    args = ap.parse_args()
    quad = load_airframe("thesis-4.1")
    cache = Path.cwd() / DEFAULT_CACHE_DIR
    if args.cold:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter(); design_lpv(quad, cache_dir=tmp); cold = time.perf_counter() - t0
            print(f"LMI synthesis (188)-(189), 4 vertices, 16 states: cold {cold:.1f} s")
            for f in Path(tmp).iterdir():  # keep the result for the cached timing below
                cache.mkdir(parents=True, exist_ok=True)
                shutil.copy(f, cache / f.name)
    t0 = time.perf_counter(); gain = design_lpv(quad, cache_dir=cache); warm = time.perf_counter() - t0
    print(f"LMI synthesis, cached (or first solve into {cache}): {warm * 1e3:.1f} ms")
    for name, kw in (("lpv", {}), ("k_lqr", {"fixed_vertex": NOMINAL_VERTEX})):
        sim = QuadrotorSim(quad, battery=BatteryDrain(start_v=11.7, end_v=11.7), payload=[PayloadChange(0.0, 0.2)],
                           noise=SensorNoise(1e-4, 0.01, 0))
        sim.reset(); ctl = QuadLpvController(quad, gain, QuadLpvParams(), **kw); ctl.reset(pwm=quad.hover_pwm)
        steps: list[float] = []
        sched: list[float] = []
        for k in range(3000):
            t = k * 0.01
            t0 = time.perf_counter(); ctl.schedule(sim.mass_kg(t), 0.8 + 1e-6 * (k % 2)); t1 = time.perf_counter()
            pwm, _ = ctl.step(sim.measure(), np.array([0.0, 0.0, min(1.0, 0.2 * t), 0.0]), 0.01)
            t2 = time.perf_counter()
            sim.step(pwm, 0.01)
            sched.append(t1 - t0); steps.append(t2 - t1)
        print(f"{name:6s} step (filter + observer + law) {_stats(steps)}")
        print(f"{name:6s} schedule() with a new delta    {_stats(sched)}")


if __name__ == "__main__":
    main()
