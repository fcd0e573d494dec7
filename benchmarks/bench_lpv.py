"""Per-step time of the 4.4 LPV controller, mass estimator and fault observer; LMI synthesis cold and cached.

Run: .venv/bin/python benchmarks/bench_lpv.py
"""

from __future__ import annotations

import math
import tempfile
import time
import warnings

import numpy as np

from uvpilot.control.lpv_ftc import LpvFtcController, LpvFtcParams
from uvpilot.fdd.lpv_fault_observer import LpvFaultObserver, LpvFaultObserverParams
from uvpilot.fdd.mass_estimator import MassEstimator
from uvpilot.experiments.lpv_scenario import design

warnings.filterwarnings("ignore", message="Solution may be inaccurate")


def _stats(samples: list[float]) -> str:
    us = np.array(samples) * 1e6
    return f"median {np.median(us):8.1f} us   p99 {np.percentile(us, 99):8.1f} us"


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        t0 = time.perf_counter(); des = design(cache_dir=cache); cold = time.perf_counter() - t0
        t0 = time.perf_counter(); design(cache_dir=cache); warm = time.perf_counter() - t0
    print(f"LMI synthesis (188)-(189), 8 vertices: cold {cold * 1e3:.0f} ms, cached {warm * 1e3:.1f} ms")
    p, model = des.model.params, des.model
    ctl = LpvFtcController(LpvFtcParams((p.thrust_limit_n, p.rudder_limit_rad), p.d11), des.gains, des.box)
    est = MassEstimator(p)
    vA = np.array([model.matrices(v)[0] for v in des.box.vertices()])
    obs = LpvFaultObserver(LpvFaultObserverParams(), model.matrices, vA, des.box.weights)
    x, y_ref = np.array([0.5, 0.0, 0.0]), np.array([0.5, math.radians(45)])
    times: dict[str, list[float]] = {"controller": [], "mass estimator": [], "fault observer": []}
    for k in range(5000):
        delta = model.scheduling(23.8 + 0.001 * k, 1.0)
        t0 = time.perf_counter(); cmd, _ = ctl.step(0.01, x, y_ref, delta); t1 = time.perf_counter()
        est.step(0.01, x, cmd); t2 = time.perf_counter()
        obs.step(0.01, x, cmd, delta); t3 = time.perf_counter()
        times["controller"].append(t1 - t0); times["mass estimator"].append(t2 - t1)
        times["fault observer"].append(t3 - t2)
        x = model.step(x, cmd, 0.01, 23.8)
    for name, s in times.items():
        print(f"{name:16s} {_stats(s)}")


if __name__ == "__main__":
    main()
