"""Benchmark: ahead-of-time compiled kernels against numba's cached JIT (issue 12, section 4: the suite).

Every daemon and SITL pays numba's import and its first cached-kernel load (about 0.8 CPU-s a
process, ``benchmarks/bench_start.py``); the suite starts some 120 of them. A kernel compiled ahead
of time into an extension module needs neither: this measures how much of that a process would
keep, on the USV plant's two kernels (:func:`uvpilot.kernels.usv_plant.plant_step` and
:func:`~uvpilot.kernels.usv_plant.nav_values`, what a USV SITL steps).

1. The two kernels are built with ``numba.pycc`` (pending deprecation in numba, still shipped in the
   pinned version) into a temporary directory, each exported with the signature numba's JIT gave it
   on the shipped scenario's own arrays; the build's CPU time is printed.
2. In fresh interpreters, alternating run by run (``--reps``, medians): import numpy and the
   kernels, then fly the scenario's plant ``--steps`` periods from its ``CompiledUsv`` state under a
   fixed command sequence; once with the extension, once with ``uvpilot.kernels.usv_plant`` on the
   warm kernel cache. Printed: the CPU and wall time to the first step, the time per step, whether
   numba was imported, and whether both gave the same final state to the bit.

Nothing here changes how uvpilot runs; it only measures the lever. Printed, never asserted.

Run with `.venv/bin/python benchmarks/bench_aot.py` (``--reps 5 --steps 20000``).
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

MISSION = ROOT / "missions" / "thesis" / "alos-scenario1.yaml"
MODULE = "uvpilot_aot_plant"

# Run in the child: argv = engine ("aot" or "jit"), the extension's directory, the mission, steps.
_CHILD = r"""
import json, resource, sys, time
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
t0, c0 = time.perf_counter(), cpu()
engine, ext_dir, mission_path, steps = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
import numpy as np
if engine == "aot":
    sys.path.insert(0, ext_dir)
    kernels = __import__("uvpilot_aot_plant")
else:
    from uvpilot.kernels import usv_plant as kernels
state = np.load(ext_dir + "/state.npz")
a = {k: state[k].copy() for k in state.files}
x, rs, ts = a["x"], a["rudder_s"], a["thrust_s"]
nav = np.zeros(7)
def step(k, steering, throttle):
    kernels.plant_step(a["vp"], x, a["rudder_p"], rs, a["rudder_f"], a["thrust_p"], ts, a["thrust_f"], a["current"],
                       a["forces"], k, int(a["dt_ms"]), int(a["substeps"]), steering, throttle, a["work"])
    kernels.nav_values(x, k * int(a["dt_ms"]) / 1000.0, nav)
step(0, 0.1, 0.8)
first_wall, first_cpu = time.perf_counter() - t0, cpu() - c0
t1 = time.perf_counter()
for k in range(1, steps):
    step(k, 0.3 * ((k // 500) % 3 - 1), 0.8)
per_step_us = (time.perf_counter() - t1) / max(steps - 1, 1) * 1e6
print(json.dumps({"first_wall_s": first_wall, "first_cpu_s": first_cpu, "per_step_us": per_step_us,
                  "numba": "numba" in sys.modules, "final": x.tolist() + rs.tolist() + ts.tolist() + nav.tolist()}))
"""


def _scenario_arrays(ext_dir: Path) -> tuple:
    """The shipped scenario's CompiledUsv arrays (saved for the children) and numba's signature for each kernel."""
    import numpy as np

    from uvpilot.kernels import usv_plant as kp
    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.loading.missions import load_mission
    from uvpilot.vehicles.usv.compiled_plant import CompiledUsv

    mission = load_mission(MISSION)
    plant = CompiledUsv(load_vessel(mission.vessel), mission.sim)
    (_, vp, _, _, _, x, rudder_p, rudder_s, rudder_f, thrust_p, thrust_s, thrust_f, current, forces, _, dt_ms,
     substeps) = plant.kernel_state()
    arrays = dict(vp=vp, x=x, rudder_p=rudder_p, rudder_s=rudder_s, rudder_f=rudder_f, thrust_p=thrust_p,
                  thrust_s=thrust_s, thrust_f=thrust_f, current=current, forces=forces, work=np.zeros((5, kp.N_STATE)),
                  dt_ms=np.array(dt_ms), substeps=np.array(substeps))
    np.savez(ext_dir / "state.npz", **arrays)
    # the JIT's own signatures on these arrays: the extension must take exactly what the callers pass
    a = {k: v.copy() for k, v in arrays.items()}
    kp.plant_step(a["vp"], a["x"], a["rudder_p"], a["rudder_s"], a["rudder_f"], a["thrust_p"], a["thrust_s"],
                  a["thrust_f"], a["current"], a["forces"], 0, int(dt_ms), int(substeps), 0.1, 0.8, a["work"])
    kp.nav_values(a["x"], 0.0, np.zeros(7))
    return kp, kp.plant_step.signatures[-1], kp.nav_values.signatures[-1]


def _cpu_s() -> float:
    """This process's CPU time and its reaped children's (the build runs the C compiler and linker)."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def _build(ext_dir: Path) -> tuple[float, float]:
    """Compile the extension into ``ext_dir``; returns the build's (CPU s, wall s)."""
    from numba import types
    from numba.core.errors import NumbaPendingDeprecationWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC

    kp, plant_sig, nav_sig = _scenario_arrays(ext_dir)
    cc = CC(MODULE)
    cc.output_dir = str(ext_dir)
    cc.verbose = False
    cc.export("plant_step", types.void(*plant_sig))(kp.plant_step.py_func)
    cc.export("nav_values", types.void(*nav_sig))(kp.nav_values.py_func)
    c0, w0 = _cpu_s(), time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cc.compile()
    return _cpu_s() - c0, time.perf_counter() - w0


def _child(engine: str, ext_dir: Path, steps: int) -> dict:
    out = subprocess.run([sys.executable, "-c", _CHILD, engine, str(ext_dir), str(MISSION), str(steps)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5, help="fresh interpreters per engine (default 5)")
    ap.add_argument("--steps", type=int, default=20000, help="plant periods each child flies (default 20000)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="uvpilot-bench-aot-") as d:
        ext_dir = Path(d)
        build_cpu_s, build_wall_s = _build(ext_dir)
        _child("jit", ext_dir, 2)  # a cold kernel cache compiles here, outside the figures
        runs: dict[str, list[dict]] = {"aot": [], "jit": []}
        for _ in range(args.reps):
            for engine in runs:
                runs[engine].append(_child(engine, ext_dir, args.steps))
    print(f"USV plant kernels (plant_step, nav_values) on {MISSION.name}: numba.pycc build {build_cpu_s:.1f} CPU-s "
          f"({build_wall_s:.1f} s wall, the C compiler's included); "
          f"medians of {args.reps} fresh interpreters, {args.steps} periods each")
    med = {e: {k: statistics.median(r[k] for r in rs) for k in ("first_wall_s", "first_cpu_s", "per_step_us")}
           for e, rs in runs.items()}
    for engine, label in (("aot", "ahead of time"), ("jit", "numba JIT, warm cache")):
        m = med[engine]
        print(f"  {label:22s}: to the first step {m['first_cpu_s']:.3f} CPU-s ({m['first_wall_s']:.3f} s wall), "
              f"{m['per_step_us']:.2f} us a period; numba imported: {runs[engine][0]['numba']}")
    a, j = med["aot"], med["jit"]
    same = all(r["final"] == runs["jit"][0]["final"] for rs in runs.values() for r in rs)
    print(f"  ahead of time saves {j['first_cpu_s'] - a['first_cpu_s']:.3f} CPU-s a process to its first step "
          f"(x{j['first_cpu_s'] / a['first_cpu_s']:.1f}); per period x{j['per_step_us'] / a['per_step_us']:.2f}; "
          f"every run's final state equal to the bit: {same}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
