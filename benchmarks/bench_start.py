"""Benchmark: what a ``uvpilot`` process pays before its loop runs (issue 12, section 4: the suite).

The test suite starts about a hundred daemons and SITLs; each waits for its start. For each role,
in a fresh interpreter per repetition (``--reps``, medians printed): the imports of the command
(``uvpilot.cli`` and the role's modules), the build of what the loop steps (a daemon's vehicle
context: configuration, pipeline, designs from their cache; a SITL's plant), and within the build
numba's part: its import and its first cached-kernel load (numba's own one-time set-up) against
the kernels themselves. Whether the role imported numba at all is printed beside it: only the
roles that step numba's compiled kernels should, and no daemon or SITL does on its default engine once its
kernels are built ahead of time (:mod:`uvpilot.kernels.aot`). Each daemon and SITL is also timed on numba's
kernels (``numba's``: the child loads no extension), as where they cannot be built and as before they were,
in the same run. The last column is the process's peak resident memory by then (Linux's VmHWM).

The kernel cache is the user's (``uvpilot.kernels.cache``); a cold one compiles on the first
repetition, which is reported and left out of the medians. Printed, never asserted.

Run with `.venv/bin/python benchmarks/bench_start.py` (``--reps 7``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: role -> (what is built, the shipped file it is built from, whether it steps compiled kernels, the part of
#: them built ahead of time (uvpilot.kernels.aot.PARTS) or None, whether the child loads that part or numba's)
ROLES = {
    "usv daemon": ("daemon", "config/usv-sitl.yaml", True, "usv-gnc", True),
    "usv daemon, numba's": ("daemon", "config/usv-sitl.yaml", True, "usv-gnc", False),
    "usv sitl": ("plant", "missions/lake-survey.yaml", True, "usv-plant", True),
    "usv sitl, numba's": ("plant", "missions/lake-survey.yaml", True, "usv-plant", False),
    "quadrotor daemon": ("daemon", "config/quad-sitl.yaml", True, "quadrotor", True),
    "quad daemon, numba's": ("daemon", "config/quad-sitl.yaml", True, "quadrotor", False),
    "quadrotor sitl": ("plant", "missions/quad-example.yaml", True, "quadrotor", True),
    "quad sitl, numba's": ("plant", "missions/quad-example.yaml", True, "quadrotor", False),
    "fixed-wing daemon": ("daemon", "config/fixedwing-sitl.yaml", True, "fixedwing", True),
    "fw daemon, numba's": ("daemon", "config/fixedwing-sitl.yaml", True, "fixedwing", False),
    "fixed-wing sitl": ("plant", "missions/fixedwing-square.yaml", True, "fixedwing", True),
    "fw sitl, numba's": ("plant", "missions/fixedwing-square.yaml", True, "fixedwing", False),
    "ground-station tool": ("gcs", "", False, None, False),
}

# Run in the child: each phase timed with perf_counter. A compiled role imports numba first (its build would,
# at the same point) so that numba's import and each kernel's load can be timed apart; another role must not
# import it at all, and says whether it did.
_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
what, path, compiled, jit = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4] == "1"
import uvpilot.cli  # noqa: F401
if jit:  # numba's kernels even where they are built ahead of time
    import uvpilot.kernels.aot
    uvpilot.kernels.aot.load = lambda part: None
if what == "daemon":
    from uvpilot.loading.formation_member import load_vehicle_config
    from uvpilot.service.daemon import Daemon, VehicleContext
elif what == "plant":
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.mavlink_peer import SitlPeer  # noqa: F401
    from uvpilot.sitl.world_peer import WorldPeer  # noqa: F401
else:
    from uvpilot.mavlink.signing import load_key  # noqa: F401
    from uvpilot.service.ground_station import upload_and_start  # noqa: F401
t_import = time.perf_counter()
loads = []
numba_import_s = 0.0
if compiled:
    s = time.perf_counter()
    import uvpilot.kernels.jit  # numba, pointed at the user's cache
    numba_import_s = time.perf_counter() - s
    from numba.core.dispatcher import Dispatcher
    inner = Dispatcher._compile_for_args
    def timed(self, *a, **k):
        s = time.perf_counter()
        try:
            return inner(self, *a, **k)
        finally:
            loads.append(time.perf_counter() - s)
    Dispatcher._compile_for_args = timed
if what == "daemon":
    cfg = load_vehicle_config(path)
    Daemon([VehicleContext.build(cfg, cfg.kind.load_params(cfg.kind.params_name(cfg)))])
elif what == "plant":
    m = load_mission(path)
    m.kind.plant(m.kind.load_params(m.kind.params_name(m)), m.sim)
t_build = time.perf_counter()
# VmHWM: this process image's own peak (getrusage's maxrss keeps the parent's from before the exec)
hwm_kb = next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmHWM:"))
print(json.dumps({"import_s": t_import - t0, "build_s": t_build - t_import, "numba": "numba" in sys.modules,
                  "peak_mb": hwm_kb / 1024.0,
                  "numba_import_s": numba_import_s, "first_load_s": loads[0] if loads else 0.0,
                  "other_loads_s": sum(loads[1:]), "n_kernels": len(loads)}))
"""


def _one(what: str, path: str, compiled: bool, jit: bool) -> dict[str, float | bool]:
    r = subprocess.run([sys.executable, "-c", _CHILD, what, str(ROOT / path) if path else "", "1" if compiled else "0",
                        "1" if jit else "0"], capture_output=True, text=True, cwd=ROOT, timeout=600)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    return json.loads(r.stdout.splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7, help="fresh interpreters per role (default 7)")
    args = ap.parse_args()
    from uvpilot.kernels.warm import kernels_cached

    if not kernels_cached():
        print("the kernel cache is cold: the first USV repetition compiles (left out of the medians)")
    print(f"{'role':20s} {'numba':>5s} {'import':>8s} {'build':>8s} {'numba imp':>9s} {'1st load':>8s} "
          f"{'kernels':>8s} {'total':>8s} {'peak MB':>8s}  (seconds and peak resident memory, medians of {args.reps})")
    from uvpilot.kernels import aot

    for role, (what, path, compiled, part, built) in ROLES.items():
        if part is not None and built:
            if aot.extension_path(part) is None:
                print(f"{role:20s} not built ahead of time here")
                continue
            compiled = False  # it steps the kernels built ahead of time: numba is not imported
        jit = part is not None and not built
        runs = [_one(what, path, compiled, jit) for _ in range(args.reps + 1)][1:]  # the first warms the file cache
        med = {k: statistics.median(float(r[k]) for r in runs) for k in
               ("import_s", "build_s", "numba_import_s", "first_load_s", "other_loads_s", "peak_mb")}
        print(f"{role:20s} {'yes' if runs[0]['numba'] else 'no':>5s} {med['import_s']:8.3f} {med['build_s']:8.3f} "
              f"{med['numba_import_s']:9.3f} {med['first_load_s']:8.3f} {med['other_loads_s']:8.3f} "
              f"{med['import_s'] + med['build_s']:8.3f} {med['peak_mb']:8.0f}")


if __name__ == "__main__":
    main()
