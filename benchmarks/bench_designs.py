"""Benchmark: Theorem 5 designs by their Riccati form against the LMIs, cold, in the same run.

The shipped Theorem 5 designs (the quadrotor 4.1 baseline, the USV 4.3 heading gain) are solved
both ways with no cache: ``method="riccati"`` (the H-infinity ARE and a 1-D search over gamma)
and ``method="lmi"`` (cvxpy + Clarabel). Printed: the median wall time of each, their ratio, and
how far the gains and costs differ. Nothing is asserted.

Run with `.venv/bin/python benchmarks/bench_designs.py [--repeats 3]`.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.control.adaptive_ftc import AftcDesign  # noqa: E402
from uvpilot.control.nomoto import NomotoModel  # noqa: E402
from uvpilot.control.quad_baseline import baseline_problem  # noqa: E402
from uvpilot.control.synthesis import TrackingProblem, synthesize_tracking  # noqa: E402
from uvpilot.loading.catalogue import load_airframe, load_vessel  # noqa: E402


def _heading_problem() -> TrackingProblem:
    """The 4.3 design of uvpilot.control.adaptive_ftc.design_gains on the thesis-3.1 vessel's Nomoto model."""
    d = AftcDesign()
    vessel = load_vessel("thesis-3.1")
    aug = NomotoModel.from_vessel(vessel).augmented()
    q = np.diag([1.0 / d.z_max_rad_s ** 2, 1.0 / d.psi_max_rad ** 2, 1.0 / d.r_max_rad_s ** 2])
    return TrackingProblem(aug.a, aug.b, aug.g, q, np.array([[1.0 / vessel.max_yaw_moment_nm ** 2]]), gamma=None)


def _time(p: TrackingProblem, repeats: int) -> tuple[float, object]:
    times = []
    gain = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        gain = synthesize_tracking(p)
        times.append(time.perf_counter() - t0)
    return statistics.median(times), gain


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    problems = {"quadrotor 4.1 baseline (16 states, free gamma)": baseline_problem(load_airframe("thesis-4.1")),
                "USV 4.3 heading (3 states, free gamma)": _heading_problem()}
    print(f"Theorem 5 designs, cold, median of {args.repeats}")
    for name, p in problems.items():
        t_ric, g_ric = _time(replace(p, method="riccati"), args.repeats)
        t_lmi, g_lmi = _time(replace(p, method="lmi"), args.repeats)
        dk = float(np.abs(g_ric.K - g_lmi.K).max() / np.abs(g_lmi.K).max())  # type: ignore[attr-defined]
        print(f"  {name}: Riccati {t_ric:.3f} s, LMI {t_lmi:.3f} s (x{t_lmi / t_ric:.1f}); "
              f"gamma {g_ric.gamma:.6g} vs {g_lmi.gamma:.6g}; max |dK| / max |K| = {dk:.1e}")  # type: ignore[attr-defined]
    return 0 if math.isfinite(t_ric) else 1


if __name__ == "__main__":
    raise SystemExit(main())
