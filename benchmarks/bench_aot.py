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

Then the USV's whole compiled engine (unless ``--plant-only``): the entry kernels of the ``gnc``,
``plant`` and ``loop`` parts (:data:`USV_ENTRIES`, eleven of them, the whole-run kernel
:func:`uvpilot.kernels.usv_loop.fly` included), each side in a fresh interpreter on an empty kernel
cache:

3. numba's JIT compile of the three parts (:func:`uvpilot.kernels.warm.warm_part`), CPU time;
4. the ``numba.pycc`` build of the same eleven kernels, exported with the signatures step 3 gave
   them, CPU time (the C compiler's included);
5. every shipped thesis USV mission flown by ``uvpilot sim``'s compiled engine twice, the second
   time with the extension's whole-run kernel in place of the JIT's (a benchmark-only swap of
   ``uvpilot.kernels.usv_loop.fly``): whether each trace is the same to the bit.

Nothing here changes how uvpilot runs; it only measures the lever. Printed, never asserted.

Run with `.venv/bin/python benchmarks/bench_aot.py` (``--reps 5 --steps 20000``; ``--plant-only``
skips steps 3-5, which take a few minutes).
"""

from __future__ import annotations

import argparse
import json
import os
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

# Run in the child: argv = engine ("aot" or "jit"), the extension's directory (with the scenario's arrays), steps.
_CHILD = r"""
import json, resource, sys, time
def cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime
t0, c0 = time.perf_counter(), cpu()
engine, ext_dir, steps = sys.argv[1], sys.argv[2], int(sys.argv[3])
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
    out = subprocess.run([sys.executable, "-c", _CHILD, engine, str(ext_dir), str(steps)],
                         capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


#: (kernel module under uvpilot.kernels, entry kernel): the gnc, plant and loop parts' entry points
USV_ENTRIES = (("gnc", "gnc_step_packed"), ("gnc", "gnc_step"), ("gnc", "aftc_gnc_step"), ("gnc", "lpv_gnc_step"),
               ("gnc", "sf_gnc_step"), ("usv_plant", "plant_step"), ("usv_plant", "lpv_plant_step"),
               ("usv_plant", "nav_values"), ("usv_plant", "lpv_sync"), ("usv_plant", "mass_at"), ("usv_loop", "fly"))

# Run in a child on an empty kernel cache: argv = "jit" (compile the parts, pickle each entry's signature to
# argv[2]) or "aot" (build the extension from that pickle into argv[3]). Prints its CPU seconds.
_WHOLE_CHILD = r"""
import importlib, pickle, resource, sys, warnings
def cpu():
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime
how, sigs_path, out_dir, entries = sys.argv[1], sys.argv[2], sys.argv[3], eval(sys.argv[4])
mods = {m: importlib.import_module("uvpilot.kernels." + m) for m, _ in entries}
if how == "jit":
    from uvpilot.kernels import warm
    c = cpu()
    for part in ("gnc", "plant", "loop"):
        warm.warm_part(part)
    spent = cpu() - c
    sigs = []
    for m, name in entries:
        d = getattr(mods[m], name)
        sig = d.signatures[0]
        sigs.append((m, name, d.overloads[sig].signature.return_type, sig))
    with open(sigs_path, "wb") as fh:
        pickle.dump(sigs, fh)
else:
    warnings.simplefilter("ignore")
    from numba.pycc import CC
    with open(sigs_path, "rb") as fh:
        sigs = pickle.load(fh)
    cc = CC("uvpilot_aot_usv")
    cc.output_dir = out_dir
    for m, name, ret, sig in sigs:
        cc.export(name, ret(*sig))(getattr(mods[m], name).py_func)
    c = cpu()
    cc.compile()
    spent = cpu() - c
print(spent)
"""


class _Extension:
    """The extension's whole-run kernel where ``usv_loop.fly`` stood (the warm-up reads ``signatures``)."""

    def __init__(self, fn) -> None:  # type: ignore[no-untyped-def]
        self.fn = fn
        self.signatures = ["ahead of time"]

    def __call__(self, *args):  # type: ignore[no-untyped-def]
        return self.fn(*args)


def _whole_usv(work: Path) -> None:
    import importlib.util

    import numpy as np

    from uvpilot.kernels import usv_loop
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.inprocess import run_mission

    entries = repr(USV_ENTRIES)
    spent = {}
    for how in ("jit", "aot"):
        with tempfile.TemporaryDirectory(prefix="uvpilot-bench-aot-cache-") as cache:
            env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
            env.update(NUMBA_CACHE_DIR=cache, XDG_CACHE_HOME=cache)
            out = subprocess.run([sys.executable, "-c", _WHOLE_CHILD, how, str(work / "sigs.pkl"), str(work), entries],
                                 capture_output=True, text=True, check=True, cwd=ROOT, env=env)
            spent[how] = float(out.stdout.strip().splitlines()[-1])
    print(f"USV compiled engine, {len(USV_ENTRIES)} entry kernels (gnc, plant and loop parts), each on an empty "
          f"kernel cache: numba JIT compile {spent['jit']:.1f} CPU-s, numba.pycc build {spent['aot']:.1f} CPU-s "
          f"(x{spent['jit'] / spent['aot']:.2f})")
    so = next(work.glob("uvpilot_aot_usv*.so"))
    spec = importlib.util.spec_from_file_location("uvpilot_aot_usv", so)
    assert spec is not None and spec.loader is not None
    ext = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ext)
    jit_fly, rows = usv_loop.fly, []
    for path in sorted((ROOT / "missions" / "thesis").glob("*.yaml")):
        text = path.read_text(encoding="utf-8")
        if "vehicle: usv" not in text or "vehicles:" in text:
            continue  # another kind, or a fleet
        mission = load_mission(path)
        a = run_mission(mission)
        usv_loop.fly = _Extension(ext.fly)
        try:
            b = run_mission(mission)
        finally:
            usv_loop.fly = jit_fly
        same = a.trace.names == b.trace.names and len(a.trace) == len(b.trace) and all(
            np.array_equal(a.trace.column(n), b.trace.column(n), equal_nan=True) for n in a.trace.names)
        rows.append((path.name, len(a.trace), same))
    print(f"  the extension's whole-run kernel against the JIT's, every shipped thesis USV mission: "
          f"{sum(s for *_, s in rows)} of {len(rows)} traces the same to the bit")
    for name, n, same in rows:
        print(f"    {name}: {n} rows, {'the same to the bit' if same else 'DIFFERENT'}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=5, help="fresh interpreters per engine (default 5)")
    ap.add_argument("--steps", type=int, default=20000, help="plant periods each child flies (default 20000)")
    ap.add_argument("--plant-only", action="store_true", help="only the plant's two kernels (skip the whole engine)")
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
    if not args.plant_only:
        with tempfile.TemporaryDirectory(prefix="uvpilot-bench-aot-") as d:
            _whole_usv(Path(d))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
