"""Benchmark: every shipped design cold, and Theorem 5 by its Riccati form against the LMIs.

First every design a shipped law makes at start (:data:`DESIGNS`) is solved into an empty
cache, each time in a fresh process (cold: nothing cached, nothing warmed), and the median
wall time of the design call is printed. With ``--against DIR`` (another checkout, e.g. the
main branch's worktree, with its own ``.venv``) the same designs are timed there too,
alternating run by run so that both see the same load, with the ratio.

Then the shipped Theorem 5 designs (the quadrotor 4.1 baseline, the USV 4.3 heading gain) are
solved both ways with no cache: ``method="riccati"`` (the H-infinity ARE and a 1-D search
over gamma) and ``method="lmi"`` (cvxpy and the conic solver). Printed: the median wall time
of each, their ratio, and how far the gains and costs differ. Nothing is asserted.

``--choices`` also times the slow designs (Theorem 6 of 4.2, Theorem 9 of 4.4 and 4.4.5) with each
speed-up left out in turn (Clarabel instead of CVXOPT; Theorem 9 solved whole, not in its parts).

Run with `.venv/bin/python benchmarks/bench_designs.py [--repeats 3] [--against /work/main] [--choices]`.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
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


#: name -> (laws that need it, the design call on an empty cache directory), run in the child
DESIGNS = {
    "usv adaptive-ftc: Theorem 5 (Riccati) + (165) LMI": "adaptive-ftc",
    "usv sf-controller-1..3: Theorem 2, bounded, structured (3.2)": "sf",
    "usv lpv-ftc / lpv-lqr: Theorem 9, 8 vertices (4.4)": "lpv",
    "quad-baseline / quad-fuzzy: Theorem 5 (Riccati)": "quad-baseline",
    "quad-normal / quad-aftc: Theorem 6, bounded (4.2)": "quad-aftc",
    "quad-lpv / quad-lqr: Theorem 9, 4 vertices (4.4.5)": "quad-lpv",
}

#: the choices --choices measures on this checkout: what each leaves out of the shipped path
CHOICES = {
    "shipped (CVXOPT, parts, no phase 1, no X > 0 cone)": "",
    "Clarabel instead of CVXOPT": "clarabel",
    "Theorem 9 not split into parts": "whole",
    "Clarabel, not split": "clarabel,whole",
}

_CHILD = """
import sys, time, json, tempfile
sys.path.insert(0, sys.argv[1])
import cvxpy, scipy.linalg  # imports are not the design's time
choice = sys.argv[3].split(",") if len(sys.argv) > 3 else []
if choice and choice != [""]:
    import uvpilot.control.synthesis as syn
    if "clarabel" in choice:
        syn._SOLVER_ORDER = ("CLARABEL", "SCS")
    if "whole" in choice:
        syn._independent_parts = lambda p: None
from uvpilot.loading.catalogue import load_airframe, load_vessel
from uvpilot.control.synthesis_cache import SynthesisCache
which = sys.argv[2]
def call(d):
    cache = SynthesisCache(d)
    if which == "adaptive-ftc":
        from uvpilot.control.adaptive_ftc import AftcDesign, design_gains
        from uvpilot.control.nomoto import NomotoModel
        v = load_vessel("thesis-3.1")
        design_gains(NomotoModel.from_vessel(v), v.max_yaw_moment_nm, AftcDesign(), cache=cache)
    elif which == "sf":
        from uvpilot.control.sf_controllers import design_sf
        design_sf(load_vessel("thesis-3.2"), 0.1, cache=cache)
    elif which == "lpv":
        from uvpilot.control.lpv_design import design
        design(load_vessel("thesis-4.3").lpv, cache_dir=d)
    elif which == "quad-baseline":
        from uvpilot.control.quad_baseline import baseline_problem
        cache.tracking(baseline_problem(load_airframe("thesis-4.1")))
    elif which == "quad-aftc":
        from uvpilot.control.quad_aftc import design_quad_aftc
        design_quad_aftc(load_airframe("thesis-4.1"), cache=cache)
    elif which == "quad-lpv":
        from uvpilot.control.quad_lpv import lpv_problem
        cache.polytopic(lpv_problem(load_airframe("thesis-4.1")))
with tempfile.TemporaryDirectory() as d:
    t0 = time.perf_counter()
    call(d)
    print(json.dumps({"s": time.perf_counter() - t0}))
"""


def _cold_once(root: Path, which: str, choice: str = "") -> float:
    """One cold design in a fresh process of ``root``'s own virtualenv (this one's when it has none)."""
    py = root / ".venv" / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    extra = [choice] if choice else []
    out = subprocess.run([str(py if py.exists() else sys.executable), "-c", _CHILD, str(root), which, *extra],
                         capture_output=True, text=True, check=True, env=env, cwd=tempfile.gettempdir())
    return float(json.loads(out.stdout.strip().splitlines()[-1])["s"])


def _cold_table(repeats: int, against: Path | None) -> None:
    head = "median cold s" if against is None else f"here / {against} (median cold s)"
    print(f"Every shipped design, cold (empty cache, fresh process), median of {repeats}: {head}")
    for name, which in DESIGNS.items():
        here, there = [], []
        for _ in range(repeats):
            here.append(_cold_once(ROOT, which))
            if against is not None:
                there.append(_cold_once(against, which))
        h = statistics.median(here)
        if against is None:
            print(f"  {name}: {h:.2f} s")
        else:
            t = statistics.median(there)
            print(f"  {name}: {h:.2f} s here, {t:.2f} s there (x{t / h:.1f} faster here)")


def _choices_table(repeats: int) -> None:
    """The slow designs of before under each choice, interleaved run by run (this checkout only)."""
    slow = {k: v for k, v in DESIGNS.items() if v in ("lpv", "quad-aftc", "quad-lpv")}
    print(f"Each choice, cold, median of {repeats} (s): " + "; ".join(slow))
    for label, choice in CHOICES.items():
        times = {which: [] for which in slow.values()}
        for _ in range(repeats):
            for which in slow.values():
                times[which].append(_cold_once(ROOT, which, choice))
        print(f"  {label}: " + ", ".join(f"{statistics.median(t):.2f}" for t in times.values()))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--against", type=Path, default=None,
                    help="another checkout (with its own .venv) to time the same designs in, alternating")
    ap.add_argument("--skip-cold", action="store_true", help="only the Riccati-against-LMI comparison")
    ap.add_argument("--choices", action="store_true", help="also time the slow designs under each choice")
    args = ap.parse_args()
    if not args.skip_cold:
        _cold_table(args.repeats, args.against)
    if args.choices:
        _choices_table(args.repeats)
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
