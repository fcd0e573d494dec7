"""Per-step time of the 4.1 learning-based FTTC (QuadFuzzy) and of the EKF membership update.

Flies scenario 1 of 4.1.3 (25 % loss in all motors at 12 s, 30 s at 0.01 s) and times
each controller step, then times MembershipEkf.step for the three channels alone on the
errors and targets that flight produced. The Theorem 5 baseline is timed for comparison.

Run: PYTHONPATH=$PWD /work/main/.venv/bin/python benchmarks/bench_quad_fuzzy.py
"""

from __future__ import annotations

import tempfile
import time

import numpy as np

from uvpilot.control.quad_baseline import QuadBaseline
from uvpilot.control.quad_fuzzy import QuadFuzzy
from uvpilot.fdd.ekf_membership import MembershipEkf
from uvpilot.models.quadrotor import QuadrotorSim, hover_state, load_airframe
from uvpilot.sitl.quad_fuzzy_scenario import SCENARIOS, design


def _stats(samples: list[float]) -> str:
    us = np.array(samples) * 1e6
    return f"median {np.median(us):8.1f} us   p99 {np.percentile(us, 99):8.1f} us   (n = {len(us)})"


def main() -> None:
    quad = load_airframe("thesis-4.1")
    with tempfile.TemporaryDirectory() as cache:
        gain = design(quad, cache_dir=cache)
    scn = SCENARIOS["all_motors"]
    ref = np.asarray(scn.reference)
    start = hover_state(*scn.start_m)
    n = int(round(scn.duration_s / scn.dt_s))
    times: dict[str, list[float]] = {}
    ekf_inputs = []
    for name, ctl in (("baseline (Theorem 5)", QuadBaseline(quad, gain)), ("4.1 QuadFuzzy step", QuadFuzzy(quad, gain))):
        sim = QuadrotorSim(quad, motor_faults=scn.faults())
        sim.reset(start)
        ctl.reset(start)
        samples = []
        for _ in range(n):
            x = sim.measure()
            t0 = time.perf_counter()
            pwm, diag = ctl.step(x, ref, scn.dt_s)
            samples.append(time.perf_counter() - t0)
            sim.step(pwm, scn.dt_s)
            if name.startswith("4.1"):
                e = (ref - x[[0, 1, 2, 5]])[[2, 0, 1]]
                ekf_inputs.append((e, -x[[8, 6, 7]], diag["ekf_target"]))
        times[name] = samples
    ekf = MembershipEkf(QuadFuzzy(quad, gain).fuzzy_params)
    samples = []
    for e, de, d in ekf_inputs:
        if not np.all(np.isfinite(d)):
            continue
        t0 = time.perf_counter()
        ekf.step(e, de, d)
        samples.append(time.perf_counter() - t0)
    times["EKF update, 3 channels"] = samples
    for name, s in times.items():
        print(f"{name:24s} {_stats(s)}")


if __name__ == "__main__":
    main()
