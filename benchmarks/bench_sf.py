"""Benchmark: the 3.2 Serret-Frenet controllers (Table 3.3).

Per-step time of each controller's ``step`` (median and p99, microseconds) on the
states a closed-loop run of scenario 1 (scaled into the linear range) visits, the
OSQP solve time of the compensating QP (80)-(82), and the design time (Theorem 2 LMI
plus LQ and estimator gains) cold and from the on-disk cache. Nothing is asserted.

Run with `.venv/bin/python benchmarks/bench_sf.py [--steps N]`.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.sf_controllers import SF_CONTROLLERS, design_sf, make_sf_controller  # noqa: E402
from uvpilot.control.synthesis_cache import SynthesisCache  # noqa: E402
from uvpilot.experiments.sf_scenario import linear_range_scale, run_sf_scenario, scaled  # noqa: E402
from uvpilot.loading.scenarios import load_scenario  # noqa: E402


def _stats(samples_ns: np.ndarray) -> tuple[float, float]:
    us = samples_ns / 1e3
    return float(np.median(us)), float(np.percentile(us, 99))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000, help="control steps timed per controller")
    args = ap.parse_args()
    vessel = load_vessel("thesis-3.2")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        design = design_sf(vessel, 0.1, cache=SynthesisCache(tmp))
        cold = time.perf_counter() - t0
        cache = SynthesisCache(tmp)
        t0 = time.perf_counter()
        design_sf(vessel, 0.1, cache=cache)
        warm = time.perf_counter() - t0
    print(f"design (LMI + LQ + gains): cold {cold * 1e3:.0f} ms, cached {warm * 1e3:.1f} ms "
          f"(cache solves on second start: {cache.solves})")

    scen = scaled(load_scenario("3.2-scenario1").params, linear_range_scale(vessel))
    # record the measurements of one closed-loop run, then replay them through each controller
    trace = run_sf_scenario(scen, "controller-3", vessel=vessel, design=design)
    n = min(args.steps, trace.t_s.size)
    meas = np.column_stack([trace.e_m, trace.psi_e_rad, trace.r_rad_s, trace.v_mps, trace.rudder_rad])[:n]
    clock = time.perf_counter_ns
    print(f"per-step time over {n} steps (us): median  p99")
    for name in SF_CONTROLLERS:
        ctrl = make_sf_controller(name, design)
        out = np.empty(n)
        for i in range(n):
            t1 = clock()
            ctrl.step(scen.dt_s, meas[i])
            out[i] = clock() - t1
        med, p99 = _stats(out)
        print(f"  {name}: {med:8.1f} {p99:8.1f}")
    # the QP alone, on the same replay
    ctrl = make_sf_controller("controller-3", design)
    qp = ctrl.compensator
    assert qp is not None
    out = np.empty(n)
    for i in range(n):
        ctrl.step(scen.dt_s, meas[i])
        x = np.concatenate([[0.0], meas[i]])
        w = np.asarray(ctrl.diagnostics()["w_hat"], dtype=float)
        t1 = clock()
        qp.solve(x, float(ctrl.diagnostics()["u_normal"]), w)
        out[i] = clock() - t1
    med, p99 = _stats(out)
    print(f"QP (80)-(82) solve (us): median {med:.1f}, p99 {p99:.1f}")


if __name__ == "__main__":
    main()
