"""The quadrotor's costs in one table: per-step time of every inner controller, of the 4.1 EKF
update and of the nonlinear model, and the LMI synthesis time of each design, cold and cached.

Each controller is timed closed loop on QuadrotorSim in the scenario it is made for, 0.01 s
steps: the Theorem 5 baseline and the 4.1 QuadFuzzy in 4.1.3 scenario 1 (25 % loss in all
motors at 12 s), the 4.2 normal and adaptive controllers on the 1 m climb of 4.2.3, the
4.4.5 LPV controller and K_lqr in the 4.4.5 take-off (0.2 kg payload, 80 % battery, noise).
The EKF row times MembershipEkf.step (three channels, 42 parameters each) alone on the
errors and targets of the QuadFuzzy flight. The cold solves run in a temporary cache (about
two minutes on one core in all; ``--no-cold`` skips them); the cached time is the second
call into the same cache (hashing the problem and reading the result from disk).

Run: PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_quad.py [--no-cold]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from uvpilot.control.quad_aftc import QuadAdaptiveController, QuadAftcParams, QuadNormalController, design_quad_aftc
from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.quad_fuzzy import QuadFuzzy
from uvpilot.control.quad_lpv import NOMINAL_VERTEX, QuadLpvController, QuadLpvParams, lpv_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.fdd.ekf_membership import MembershipEkf
from uvpilot.models.quadrotor import (
    BatteryDrain, PayloadChange, QuadrotorParams, QuadrotorSim, SensorNoise, hover_state,
)
from uvpilot.loading.catalogue import load_airframe
from uvpilot.loading.scenarios import load_scenario

warnings.filterwarnings("ignore", message="Solution may be inaccurate")
DT_S = 0.01
_COLUMNS = ("item", "median us", "p99 us", "n", "cold s", "cached ms")


def _timed(f: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = f()
    return out, time.perf_counter() - t0


def _synthesis(quad: QuadrotorParams, cold: bool) -> tuple[dict[str, Any], list[tuple[str, float | None, float]]]:
    """The three designs; rows (name, cold s or None, cached s)."""
    jobs = {
        "Theorem 5 (baseline, 4.1)": lambda c: c.tracking(baseline_problem(quad)),
        "Theorem 6 + (143) (4.2)": lambda c: design_quad_aftc(quad, QuadAftcParams(), cache=c),
        "Theorem 9, 4 vertices (4.4.5)": lambda c: c.polytopic(lpv_problem(quad)),
    }
    out: dict[str, Any] = {}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = SynthesisCache(tmp if cold else None)  # warm: the user's cache ($XDG_CACHE_HOME/uvpilot)
        for name, job in jobs.items():
            result, first_s = _timed(lambda: job(cache))
            _, cached_s = _timed(lambda: job(cache))
            out[name] = result
            rows.append((name, first_s if cold else None, cached_s))
    return out, rows


def _loop(quad: QuadrotorParams, sim: QuadrotorSim, ctl: Any, ref: Callable[[float], np.ndarray], n: int,
          schedule: bool = False, on_step: Callable[[np.ndarray, dict], None] | None = None
          ) -> tuple[list[float], list[float]]:
    """Fly ``n`` steps; per-step seconds of ``ctl.step`` and of ``sim.step``."""
    ctl_s, sim_s = [], []
    for k in range(n):
        t = k * DT_S
        if schedule:
            ctl.schedule(sim.mass_kg(t), sim.motors.effectiveness(t))
        x = sim.measure()
        r = ref(t)
        t0 = time.perf_counter()
        pwm, diag = ctl.step(DT_S, x, r)
        t1 = time.perf_counter()
        sim.step(pwm, DT_S)
        t2 = time.perf_counter()
        ctl_s.append(t1 - t0)
        sim_s.append(t2 - t1)
        if on_step is not None:
            on_step(x, diag)
    return ctl_s, sim_s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-cold", action="store_true", help="skip the cold LMI solves (use the user's cache)")
    args = ap.parse_args()
    quad = load_airframe("thesis-4.1")
    designs, synth_rows = _synthesis(quad, cold=not args.no_cold)
    base_gain = designs["Theorem 5 (baseline, 4.1)"]
    aftc = designs["Theorem 6 + (143) (4.2)"]
    lpv_gain = designs["Theorem 9, 4 vertices (4.4.5)"]
    steps: dict[str, list[float]] = {}

    scn = load_scenario("4.1-scenario1").params
    start = hover_state(*scn.start_m)
    n41 = int(round(scn.duration_s / scn.dt_s))
    ref41 = np.asarray(scn.reference, dtype=float)
    ekf_inputs: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def keep_ekf_input(x: np.ndarray, diag: dict) -> None:
        if np.all(np.isfinite(diag["ekf_target"])):
            ekf_inputs.append(((ref41 - x[[0, 1, 2, 5]])[[2, 0, 1]], -x[[8, 6, 7]], diag["ekf_target"]))

    fuzzy = QuadFuzzy(quad, base_gain)
    for name, ctl, hook in (("QuadBaseline (Theorem 5, (95))", QuadBaseline(quad, base_gain), None),
                            ("4.1 QuadFuzzy (113) + EKF every 5th", fuzzy, keep_ekf_input)):
        sim = QuadrotorSim(quad, motor_faults=scn.faults())
        sim.reset(start)
        ctl.reset(start)
        steps[name], sim_s = _loop(quad, sim, ctl, lambda t: ref41, n41, on_step=hook)
        if name.startswith("QuadBaseline"):
            steps["QuadrotorSim.step (model (4), motors)"] = sim_s
    ekf = MembershipEkf(fuzzy.fuzzy_params)
    ekf_s = []
    for e, de, d in ekf_inputs:
        t0 = time.perf_counter()
        ekf.step(e, de, d)
        ekf_s.append(time.perf_counter() - t0)
    steps["4.1 EKF update (110)-(112), 3 ch"] = ekf_s

    ref42 = np.array([0.0, 0.0, 1.0, 0.0])
    for name, ctl in (("4.2 normal (121)", QuadNormalController(aftc)),
                      ("4.2 adaptive FTTC (152)", QuadAdaptiveController(aftc))):
        sim = QuadrotorSim(quad)
        sim.reset()
        ctl.reset()
        steps[name], _ = _loop(quad, sim, ctl, lambda t: ref42, 3000)

    lscn = load_scenario("4.4.5-takeoff").params
    for name, kw in (("4.4.5 LPV (194) + filter + observer", {}),
                     ("4.4.5 K_lqr + filter + observer", {"fixed_vertex": NOMINAL_VERTEX})):
        sim = QuadrotorSim(quad, battery=BatteryDrain(start_v=lscn.battery_start_v, end_v=lscn.battery_start_v),
                           payload=[PayloadChange(0.0, lscn.payload_kg)],
                           noise=SensorNoise(lscn.noise_variance, lscn.noise_period_s, lscn.noise_seed))
        sim.reset()
        ctl = QuadLpvController(quad, lpv_gain, QuadLpvParams(), **kw)
        ctl.reset(pwm=quad.hover_pwm)
        steps[name], _ = _loop(quad, sim, ctl, lscn.reference, int(round(lscn.duration_s / DT_S)), schedule=True)

    rows = []
    for name, s in steps.items():
        us = np.asarray(s) * 1e6
        rows.append((name, f"{np.median(us):.1f}", f"{np.percentile(us, 99):.1f}", str(len(us)), "-", "-"))
    for name, cold_s, cached_s in synth_rows:
        rows.append((f"LMI synthesis: {name}", "-", "-", "1", "-" if cold_s is None else f"{cold_s:.1f}",
                     f"{cached_s * 1e3:.1f}"))
    widths = [max(len(c), *(len(r[i]) for r in rows)) for i, c in enumerate(_COLUMNS)]
    print("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(_COLUMNS, widths))))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print("  ".join(v.ljust(w) if i == 0 else v.rjust(w) for i, (v, w) in enumerate(zip(r, widths))))


if __name__ == "__main__":
    main()
