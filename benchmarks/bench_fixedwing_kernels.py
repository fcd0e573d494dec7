"""Benchmark: the fixed-wing closed loop per step, the Python reference beside the compiled engine (issue 12).

On missions/fixedwing-square.yaml flown with each inner law (fw-lqr, fw-mrac, fw-mrac-classic; the
shipped stuck-rudder cases depart the aircraft 0.28 s after their fault, too short to time) it times
one closed-loop step as the daemon and the world step it (GNC step + plant step + navigation), and
the GNC and plant steps alone, on the states the run visits; both engines in the same run, the
median per step and the ratio. Then where the compiled step's time goes: the Python around the kernels
(the pipeline's, the follower's and the plant's wrappers, the outputs) against the kernels themselves,
each kernel called from Python (its dispatch: numba unboxing every argument) and the same kernels inside
the whole-run kernel. Then the in-process run of ``uvpilot sim`` per step and its real-time factor, for
each law: the reference engine, the compiled engine step by step (an observer forces it, as the daemon
and the MAVLink SITL fly) and the compiled engine's whole run in one kernel call
(:func:`uvpilot.kernels.fw_loop.fly`, trace rows included), medians over ``--repeats``, and the ratios.
Last, the ``uvpilot sim --json`` command itself on the square (its real-time factor, and the process's
wall time with the start-up). ``--profile`` prints a cProfile of the reference and the stepped compiled
loops. Printed, never asserted: shared machines are noisy.

Run with `.venv/bin/python benchmarks/bench_fixedwing_kernels.py` (the kernels compile on the first run).
"""

from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import statistics
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.sitl.inprocess import run_mission  # noqa: E402
from uvpilot.shipped import __file__ as _shipped  # noqa: E402

MISSIONS = Path(_shipped).parent / "missions"
SQUARE = "fixedwing-square.yaml"
LAWS = ("fw-lqr", "fw-mrac", "fw-mrac-classic")


def _parts(mission, engine: str):
    """The kind's plant and pipeline for ``mission`` on ``engine`` (what ``uvpilot sim`` builds)."""
    mission = replace(mission, sim=replace(mission.sim, engine=engine))
    kind = mission.kind
    params = kind.load_params(kind.params_name(mission))
    return kind.pipeline(params, mission), kind.plant(params, mission.sim), kind.mission_route(mission)


def loop_times_us(mission, engine: str, steps: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per step: the whole closed loop, the GNC step alone and the plant step + navigation alone (us)."""
    gnc, plant, route = _parts(mission, engine)
    nav = plant.nav()
    gnc.start(route, nav)
    loop, g_us, p_us = np.empty(steps), np.empty(steps), np.empty(steps)
    clock = time.perf_counter_ns
    n = 0
    for n in range(steps):
        t0 = clock()
        out = gnc.step(nav, plant.dt_s)
        cmd = out.command
        t1 = clock()
        plant.step(cmd)
        nav = plant.nav()
        t2 = clock()
        loop[n], g_us[n], p_us[n] = (t2 - t0) / 1000.0, (t1 - t0) / 1000.0, (t2 - t1) / 1000.0
        if plant.crashed() or not gnc.active:
            break
    return loop[: n + 1], g_us[: n + 1], p_us[: n + 1]


def kernel_calls_us(mission, steps: int) -> dict[str, float]:
    """Each kernel of the compiled step called from Python with the arguments the wrappers pass, us per call
    (median over ``steps`` calls on states a run visits): the kernel and numba's dispatch of its arguments."""
    from uvpilot.kernels import fw_guidance, fw_lqr, fw_mrac, fw_plant

    gnc, plant, route = _parts(mission, "compiled")
    nav = plant.nav()
    gnc.start(route, nav)
    for _ in range(200):  # onto the first leg, the law designed
        out = gnc.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
    r, (station_p, glaw, glaw_p, look_p, switch_p, min_speed), fol_s, glaw_s = gnc.follower.kernel_route()
    o, reached = np.zeros(len(gnc.follower._out)), np.zeros(len(r.pts) + 1)
    m, s = plant.model, plant.model.surfaces
    u, cmd, xa = np.zeros(4), np.zeros(4), np.zeros(13)
    v = nav
    law = gnc.law
    calls = {
        "guidance_step": lambda: fw_guidance.guidance_step(
            r.kind, *r.path_arrays, *r.tables, station_p, glaw, glaw_p, look_p, switch_p, min_speed, fol_s.copy(),
            glaw_s.copy(), v.t_s, 0.02, v.north_m, v.east_m, v.vn_mps, v.ve_mps, o, reached),
        "plant_step": lambda: fw_plant.plant_step(
            *plant.kernel_state()[:-2], 0.02, plant.t_s, np.full(4, 0.01)),
        "nav_values": lambda: fw_plant.nav_values(m.x, m.pos, plant._trim_mps, plant.t_s, plant._nav),
    }
    if gnc._lqr is not None and gnc._packed_for is law:
        neg_k, clip_p = gnc._lqr
        calls["lqr_step"] = lambda: fw_lqr.lqr_step(
            neg_k, law.z.copy(), clip_p, gnc._limits, gnc._trim_mps, 0.02, v.vn_mps, v.ve_mps, v.vd_mps, v.roll_rad,
            v.pitch_rad, v.yaw_rad, v.roll_rate_rad_s, v.pitch_rate_rad_s, v.yaw_rate_rad_s, v.down_m, 0.0, 0.5, 300.0,
            xa, u, cmd, np.empty(fw_lqr.N_DIAG))
    else:
        state = gnc._mrac_state
        calls["mrac_step"] = lambda: fw_mrac.mrac_step(
            *gnc._mrac, *(a.copy() for a in state), gnc._trim_mps, 0.02, v.vn_mps, v.ve_mps, v.vd_mps, v.roll_rad,
            v.pitch_rad, v.yaw_rad, v.roll_rate_rad_s, v.pitch_rate_rad_s, v.yaw_rate_rad_s, v.down_m, 0.0, 0.5,
            300.0, u, cmd, np.empty(fw_mrac.N_DIAG))
    del s
    out_us = {}
    clock = time.perf_counter_ns
    for name, call in calls.items():
        t = np.empty(steps)
        for k in range(steps):
            t0 = clock()
            call()
            t[k] = (clock() - t0) / 1000.0
        out_us[name] = float(np.median(t))
    return out_us


def whole_run_stretch_us(mission, stretches: int, steps: int = 1000) -> float:
    """The whole-run kernel's least cost per step over ``stretches`` calls of ``steps`` steps each (us), one
    aircraft flying on (each call starts the route again from where it is): on a shared machine the least
    stretch is the one no other process cut into."""
    from uvpilot.sitl.trace import Trace

    gnc, plant, route = _parts(mission, "compiled")
    kind = mission.kind
    least = float("inf")
    for _ in range(stretches):
        trace = Trace(steps + 1, kind.trace_columns())
        t0 = time.perf_counter()
        gnc.fly(plant, route, trace, steps)
        least = min(least, (time.perf_counter() - t0) / len(trace) * 1e6)
        if plant.crashed():
            break
    return least


def sim_per_step_us(mission, engine: str, repeats: int) -> tuple[float, float, float, int]:
    """``run_mission`` on ``engine`` (``compiled-stepped``: the compiled engine one period at a time, forced by
    an observer that reads nothing), in full and cut to its first half, ``repeats`` times each: the marginal
    cost per step (the full run's loop wall time less the half run's, over the rows between, so that one-off
    work inside the loop, the law's design at the first step, is left out), its median and its least over the
    repeats (on a shared machine other processes only ever add time), us; the full run's real-time factor
    (median, one-off work included: what ``uvpilot sim`` reports); the rows."""
    step_by_step = engine == "compiled-stepped"
    full = replace(mission, sim=replace(mission.sim, engine="compiled" if step_by_step else engine))
    observe = (lambda plant, pipeline, out: None) if step_by_step else None
    marginal, rtf, rows = [], [], 0
    for _ in range(repeats):
        run = run_mission(full, observe=observe)
        rows = len(run.trace)
        half = replace(full, sim=replace(full.sim, duration_s=(rows // 2) * full.sim.dt_s))
        first = run_mission(half, observe=observe)
        marginal.append((run.summary.wall_time_s - first.summary.wall_time_s) / (rows - len(first.trace)) * 1e6)
        rtf.append(run.summary.real_time_factor)
    return statistics.median(marginal), min(marginal), statistics.median(rtf), rows


def profile(mission, steps: int, engine: str = "reference") -> None:
    gnc, plant, route = _parts(mission, engine)
    nav = plant.nav()
    gnc.start(route, nav)
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(steps):
        out = gnc.step(nav, plant.dt_s)
        plant.step(out.command)
        nav = plant.nav()
    prof.disable()
    pstats.Stats(prof).sort_stats("tottime").print_stats(25)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="steps timed per case and engine")
    ap.add_argument("--profile", action="store_true", help="print a cProfile of each reference loop")
    ap.add_argument("--sim-s", type=float, default=800.0, help="simulated seconds of each uvpilot sim run (the square's 800)")
    ap.add_argument("--repeats", type=int, default=3, help="runs of each uvpilot sim case (the median is printed)")
    args = ap.parse_args()
    engines = ["reference", "compiled"]
    sample = load_mission(MISSIONS / SQUARE)
    _parts(sample, "compiled")  # compile or load the kernels before anything is timed
    print(f"{'law':16s} {'engine':10s} {'loop us':>9s} {'gnc us':>9s} {'plant+nav us':>13s} {'steps':>6s} "
          f"{'loop ratio':>10s}")
    stepped_us = {}
    for law in LAWS:
        mission = replace(sample, kind_settings=replace(sample.kind_settings, law=law))
        medians = {}
        for engine in engines:
            loop_times_us(mission, engine, 200)  # warm the caches of this case
            loop, g, p = loop_times_us(mission, engine, args.steps)
            medians[engine] = float(np.median(loop))
            ratio = medians["reference"] / medians[engine]
            print(f"{law:16s} {engine:10s} {np.median(loop):9.1f} {np.median(g):9.1f} {np.median(p):13.1f} "
                  f"{len(loop):6d} {ratio:9.1f}x")
        stepped_us[law] = medians["compiled"]
        if args.profile:
            for engine in engines:
                print(f"-- cProfile of the {engine} loop, {law}, {args.steps} steps")
                profile(mission, args.steps, engine)
    print(f"\nuvpilot sim (in-process run with its trace), {SQUARE} cut to {args.sim_s:g} s, median of "
          f"{args.repeats}")
    print("(us/step: the marginal cost per step, median and least over the repeats; ratios of the medians, "
          "best-of ratios of the least)")
    print(f"{'law':16s} {'engine':17s} {'us/step':>9s} {'least':>7s} {'x real time':>12s} {'rows':>6s} "
          f"{'vs reference':>13s} {'best-of':>8s} {'vs stepped':>11s} {'best-of':>8s}")
    whole_us = {}
    for law in LAWS:
        mission = replace(sample, kind_settings=replace(sample.kind_settings, law=law),
                          sim=replace(sample.sim, duration_s=args.sim_s))
        per_step, least = {}, {}
        for engine in ("reference", "compiled-stepped", "compiled"):
            us, best, rtf, rows = sim_per_step_us(mission, engine, args.repeats)
            per_step[engine], least[engine] = us, best
            vs_stepped = (f"{per_step['compiled-stepped'] / us:10.1f}x {least['compiled-stepped'] / best:7.1f}x"
                          if engine == "compiled" else "")
            print(f"{law:16s} {engine:17s} {us:9.2f} {best:7.2f} {rtf:12.0f} {rows:6d} "
                  f"{per_step['reference'] / us:12.1f}x {least['reference'] / best:7.1f}x {vs_stepped}")
        whole_us[law] = least["compiled"]
    print("\nwhere the compiled step goes (us per step): the loop stepped from Python, each kernel called from "
          "Python (kernel + argument dispatch), the whole-run kernel's step (least marginal cost of a run, and "
          "least of 20 stretches of 1000 steps: the kernels alone, trace row included)")
    for law in LAWS:
        mission = replace(sample, kind_settings=replace(sample.kind_settings, law=law))
        calls = kernel_calls_us(mission, args.steps)
        kernels = sum(calls.values())
        print(f"{law:16s} stepped loop {stepped_us[law]:6.1f} = Python wrappers "
              f"{stepped_us[law] - kernels:5.1f} + kernel calls {kernels:5.1f} "
              f"({', '.join(f'{k} {v:.2f}' for k, v in calls.items())}); whole-run step {whole_us[law]:5.2f}, "
              f"least 1000-step stretch {whole_run_stretch_us(mission, 20):5.2f}")
    print(f"\nuvpilot sim --json {SQUARE} (the command; process wall time includes start-up and loading)")
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "uvpilot.cli", "sim", "--json", str(MISSIONS / SQUARE)],
                          capture_output=True, text=True, cwd=ROOT, check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        print(f"  failed: {done.stderr.strip()[-500:]}")
    else:
        fig = json.loads(done.stdout.strip().splitlines()[-1])
        print(f"  real-time factor {fig['real_time_factor']:.0f} (run {fig['wall_time_s']:.3f} s for "
              f"{fig['sim_time_s']:.1f} s simulated); process {wall:.2f} s")


if __name__ == "__main__":
    main()
