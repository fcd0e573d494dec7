"""Solve the quadrotor LMI designs the tests share into one cache directory.

tests/conftest.py runs this in a child process at the start of a session that will use
``quad_synthesis_dir``, so the cold solves (Theorem 5, Theorem 6 + (143), Theorem 9: 7 s of one
core with the child's start, measured 2026-12-24; a minute before the designs' fast paths) overlap the tests that come before the first quadrotor test instead of
stalling it: every module that does not use ``quad_synthesis_dir``, as tests/conftest.py runs
those first. The fixture waits for the child; if it failed, the tests solve for themselves.

With ``--measured-c`` (the session has tests/test_quad_aftc.py's measured-C tests) it then solves
Theorem 6 for scenario 2's measured C = 0.0245 m too (a few seconds more): last, because
only those tests need it and a session of a few quadrotor files should not wait for it.

CACHE_DIR is the session's default cache, $XDG_CACHE_HOME/uvpilot/synthesis (see tests/conftest.py).

Usage: python tests/warm_quad_cache.py CACHE_DIR [--measured-c]
"""

from __future__ import annotations

import fcntl
import sys
from pathlib import Path

from uvpilot.control.quad_aftc import design_quad_aftc
from uvpilot.control.quad_baseline import baseline_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.loading.catalogue import load_airframe
from uvpilot.experiments import quad_lpv_scenario
from uvpilot.experiments.quad_aftc_scenario import scenario_airframe
from uvpilot.loading.scenarios import load_scenario


def main(argv: list[str]) -> int:
    if not argv or argv[1:] not in ([], ["--measured-c"]):
        print(__doc__, file=sys.stderr)
        return 2
    cache_dir = Path(argv[0])
    # one solver at a time: under pytest-xdist every worker starts this child; the second waits here,
    # then finds each design cached (0 solves)
    with (cache_dir.parent / "warm-quad.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        _solve(cache_dir, measured_c=argv[1:] == ["--measured-c"])
    return 0


def _solve(cache_dir: Path, *, measured_c: bool) -> None:
    quad = load_airframe("thesis-4.1")
    cache = SynthesisCache(cache_dir)
    cache.tracking(baseline_problem(quad))  # quad-baseline, 4.1, and Gamma of 4.2
    design_quad_aftc(quad, cache=cache)  # 4.2 (tests/test_failsafe.py needs it early)
    quad_lpv_scenario.design(quad, cache_dir=cache_dir)  # 4.4.5
    if measured_c:
        design_quad_aftc(scenario_airframe(load_scenario("4.2-scenario2").params, quad), cache=cache)  # C = 0.0245 m


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
