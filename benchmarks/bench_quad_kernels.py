"""The quadrotor closed loop per law, reference against compiled engine, in the same run (issue 12, part 1).

For each inner law, one shipped mission flown in process (:func:`uvpilot.sitl.inprocess.run_mission`, the
steps ``uvpilot sim`` takes) on ``sim.engine: reference`` and on ``compiled``, ``--repeats`` times each, in
full and cut to its first half. The cost per step ("us") is the marginal one: the full run's lockstep wall
time (the run's ``wall_time_s``: the loop, not loading the mission or the design) less the half run's, over
the rows between, so one-off work inside the loop (a law's first ZOH discretisation, about 20 ms for the
4.2 and 4.4.5 laws; drawing the noise ahead) is left out on both engines; "whole run ratio" is the ratio of
wall time over rows with it in, "best-of ratio" that of the least whole costs over the repeats (on a shared
machine the other processes only ever add time). The other columns are medians over the repeats. ``compiled`` is what the
compiled engine does with that law: the whole run in one kernel call (every law has a compiled twin; a law
without one would fly the reference law on the compiled plant, and the last column would say so). For
quad-fuzzy the law's step is most of the reference's cost: in a profile of a reference run about half of it
is the fuzzy inference of the three channels (memberships, max-min, centroid), a quarter the EKF over the
42 membership parameters (every fifth step, ~1 ms each), the rest the reference model with its baseline twin,
the scaled law and the bumpless reset. ``step-by-step`` is the compiled
engine one period at a time (an observer forces it), as the daemon and the MAVLink SITL fly. The first
call of each engine is not timed (kernels loaded, designs read from the user's cache; a cold design cache
solves the LMIs first, minutes for the 4.2 and 4.4.5 designs).

Run: PYTHONPATH=$PWD .venv/bin/python benchmarks/bench_quad_kernels.py [--repeats N] [--laws LAW ...]
[--profile [LAW]]
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import statistics
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any

import uvpilot.shipped
from uvpilot.loading.missions import load_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.quadrotor.compiled_control import compiled_law_refusal

warnings.filterwarnings("ignore", message="Solution may be inaccurate")
MISSIONS = Path(uvpilot.shipped.__file__).parent / "missions"
#: law -> the mission it is timed on
LAW_MISSIONS = {
    "quad-baseline": "thesis/quad-4.1-scenario1-baseline.yaml",
    "quad-normal": "thesis/quad-4.2-scenario3-normal.yaml",
    "quad-fuzzy": "thesis/quad-4.1-scenario1.yaml",
    "quad-aftc": "thesis/quad-4.2-scenario3.yaml",
    "quad-lpv": "thesis/quad-4.4.5.yaml",
    "quad-lqr": "thesis/quad-4.4.5-lqr.yaml",
}


def _engine(mission: Any, engine: str) -> Any:
    return replace(mission, sim=replace(mission.sim, engine=engine))


def _half(mission: Any, rows: int) -> Any:
    """``mission`` cut to half the rows its full run has (the same run's first half)."""
    return replace(mission, sim=replace(mission.sim, duration_s=(rows // 2) * mission.sim.dt_s))


def _per_step_us(mission: Any, repeats: int, step_by_step: bool = False) -> tuple[float, float, float, int]:
    """A run's cost per step over ``repeats``, us: the median marginal cost (the full run less its first half,
    over the rows between: what each further step costs, one-off set-up such as a law's first discretisation
    left out on both engines), the median and the least whole cost (the lockstep wall time over the rows);
    and the rows of a run."""
    observe = (lambda plant, pipeline, out: None) if step_by_step else None
    rows = len(run_mission(mission, observe=observe).trace)  # untimed: kernels and designs loaded
    half = _half(mission, rows)
    marginal, whole = [], []
    for _ in range(repeats):
        full, part = run_mission(mission, observe=observe), run_mission(half, observe=observe)
        marginal.append((full.summary.wall_time_s - part.summary.wall_time_s) / (len(full.trace) - len(part.trace)))
        whole.append(full.summary.wall_time_s / len(full.trace))
    return statistics.median(marginal) * 1e6, statistics.median(whole) * 1e6, min(whole) * 1e6, rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per law and engine (default 7)")
    ap.add_argument("--laws", nargs="+", choices=sorted(LAW_MISSIONS), default=list(LAW_MISSIONS),
                    help="the laws to time (default all)")
    ap.add_argument("--profile", nargs="?", const="quad-baseline", choices=sorted(LAW_MISSIONS), default=None,
                    help="profile one reference run of LAW's mission (default quad-baseline)")
    args = ap.parse_args()
    header = ("law", "mission", "rows", "reference us", "compiled us", "ratio", "whole run ratio", "best-of ratio",
              "step-by-step us", "ratio", "compiled engine")
    table = []
    for law in args.laws:
        name = LAW_MISSIONS[law]
        mission = load_mission(MISSIONS / name)
        ref_us, ref_whole, ref_best, rows = _per_step_us(_engine(mission, "reference"), args.repeats)
        com_us, com_whole, com_best, _ = _per_step_us(_engine(mission, "compiled"), args.repeats)
        sbs_us, _, _, _ = _per_step_us(_engine(mission, "compiled"), args.repeats, step_by_step=True)
        what = "whole run, one kernel call" if compiled_law_refusal(law) is None else "reference law, compiled plant"
        table.append((law, Path(name).name, str(rows), f"{ref_us:.1f}", f"{com_us:.1f}", f"{ref_us / com_us:.1f}x",
                      f"{ref_whole / com_whole:.1f}x", f"{ref_best / com_best:.1f}x", f"{sbs_us:.1f}",
                      f"{ref_us / sbs_us:.1f}x", what))
        print(f"  {law}: reference {ref_us:.1f} us/step ({ref_whole:.1f} whole), compiled {com_us:.1f} "
              f"({com_whole:.1f}), step-by-step {sbs_us:.1f}", flush=True)
    widths = [max(len(h), *(len(r[i]) for r in table)) for i, h in enumerate(header)]
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    print("  ".join("-" * w for w in widths))
    for r in table:
        print("  ".join(v.ljust(w) for v, w in zip(r, widths)))
    if args.profile:
        mission = _engine(load_mission(MISSIONS / LAW_MISSIONS[args.profile]), "reference")
        prof = cProfile.Profile()
        prof.runcall(run_mission, mission)
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)


if __name__ == "__main__":
    main()
