"""Per-step time of the 4.3 heading laws (normal (157), adaptive FTC (177)) and their design time.

Run: .venv/bin/python benchmarks/bench_aftc.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.adaptive_ftc import AdaptiveFtcController, AdaptiveFtcParams, NormalTrackingLaw
from uvpilot.control.nomoto import NomotoModel
from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimatorParams
from uvpilot.experiments.aftc_scenario import AftcDesign, design_gains


def per_step_us(law, n: int = 20000, dt_s: float = 0.02) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    model = NomotoModel.from_vessel(load_vessel("thesis-3.1"))
    phi, gam = model.discretize(dt_s)
    x = np.array([0.0, 0.0])
    times = np.empty(n)
    for k in range(n):
        psi_d = math.radians(30.0) * math.sin(0.05 * k * dt_s)
        t0 = time.perf_counter_ns()
        tau, _ = law.step(dt_s, float(x[0]), float(x[1]), psi_d)
        times[k] = (time.perf_counter_ns() - t0) / 1000.0
        x = phi @ x + gam[:, 0] * (tau + (0.2 if k * dt_s > 20 else 0.0))
    return float(np.median(times)), float(np.percentile(times, 99))


def main() -> None:
    v = load_vessel("thesis-3.1")
    model = NomotoModel.from_vessel(v)
    u_max = v.max_yaw_moment_nm
    t0 = time.perf_counter()
    gains = design_gains(model, u_max)
    design_s = time.perf_counter() - t0
    d = AftcDesign()
    est = AdaptiveFaultEstimatorParams(k_p=d.k_p, k_d=d.k_d, lower=-u_max, upper=u_max)
    laws = {
        "normal (157)": NormalTrackingLaw(u_max, gains.k_row),
        "adaptive FTC (177)": AdaptiveFtcController(AdaptiveFtcParams(max_moment_nm=u_max, estimator=est), model, gains),
    }
    print(f"gain design (Theorem 5 + (165), cvxpy/Clarabel, not cached): {design_s * 1000:.0f} ms")
    for name, law in laws.items():
        med, p99 = per_step_us(law)
        print(f"{name:>20}: median {med:.1f} us, p99 {p99:.1f} us per step")


if __name__ == "__main__":
    main()
