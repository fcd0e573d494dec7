"""Per-step time of the quadrotor controllers and the 4.2 LMI synthesis time, one row per controller.

Run: .venv/bin/python benchmarks/bench_quad.py
Add a controller by appending a (name, factory) pair to ``controllers()``.
"""

from __future__ import annotations

import tempfile
import time

import numpy as np

from uvpilot.control.quad_aftc import QuadAdaptiveController, QuadAftcParams, QuadNormalController, design_quad_aftc
from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.quadrotor import QuadrotorSim, load_airframe

DT_S = 0.01


def per_step_us(ctl, quad, n: int = 5000) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """Median and p99 of ``ctl.step`` in microseconds, closed loop on the nonlinear model (1 m climb)."""
    sim = QuadrotorSim(quad)
    sim.reset()
    ctl.reset()
    ref = np.array([0.0, 0.0, 1.0, 0.0])
    times = np.empty(n)
    for k in range(n):
        x = sim.measure()
        t0 = time.perf_counter_ns()
        pwm, _ = ctl.step(x, ref, DT_S)
        times[k] = (time.perf_counter_ns() - t0) / 1000.0
        sim.step(pwm, DT_S)
    return float(np.median(times)), float(np.percentile(times, 99))


def main() -> None:
    quad = load_airframe("thesis-4.1")
    with tempfile.TemporaryDirectory() as tmp:
        cache = SynthesisCache(tmp)
        t0 = time.perf_counter()
        design = design_quad_aftc(quad, QuadAftcParams(), cache=cache)
        cold_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        design_quad_aftc(quad, QuadAftcParams(), cache=cache)
        cached_s = time.perf_counter() - t0
        base_gain = cache.tracking(baseline_problem(quad))
    print(f"4.2 synthesis (Theorem 6 + (143)): cold {cold_s:.1f} s, cached {cached_s * 1000:.1f} ms")
    rows = [
        ("baseline (Theorem 5, 95)", QuadBaseline(quad, base_gain)),
        ("4.2 normal (121)", QuadNormalController(design)),
        ("4.2 adaptive FTTC (152)", QuadAdaptiveController(design)),
    ]
    print(f"{'controller':<32} {'median us':>10} {'p99 us':>10}")
    for name, ctl in rows:
        med, p99 = per_step_us(ctl, quad)
        print(f"{name:<32} {med:>10.1f} {p99:>10.1f}")


if __name__ == "__main__":
    main()
