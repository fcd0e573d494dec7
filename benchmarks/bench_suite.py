"""Benchmark: where the test suite's time goes (issue 12, section 4: ``make test`` within 6 minutes on 2 cores).

pytest's ``--durations`` gives each test's wall time, which on pytest-xdist's workers mixes a test's
own work with its wait for the processes it starts (daemons, SITLs, MAVProxy, pip, pools) and with
the other worker's use of the cores. This runs the suite (or the pytest arguments given) as
``make test`` does, with this file loaded as a pytest plugin in every worker, and records for each
test its wall time, the CPU time of the worker's own process, and the CPU time of every process it
started and reaped (``RUSAGE_CHILDREN``: a child's reaped descendants come with it). The whole
run's CPU (every process of the tree, as the runner reaps pytest) is measured beside it; what no
test holds is collection, session fixtures and the helpers the session keeps (the quadrotor
designs' warming child, a module's dask cluster). A process a test leaves to a later one is
counted in the test that reaps it.

A suite run takes minutes, so this is one run, not a median: compare two runs of the same tree
on the same machine, and read the machine's load (printed) before reading a difference.

Run with `.venv/bin/python benchmarks/bench_suite.py` (options: ``--workers``, ``--top``; anything
after ``--`` goes to pytest, e.g. ``-- tests/test_fleet.py``). Printed, never asserted.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: the directory the plugin writes one JSON-lines file per worker into; unset, the plugin does nothing
OUT_ENV = "UVPILOT_BENCH_SUITE_DIR"

#: ``make test``'s goal (issue 12, section 4), seconds on 2 cores
GOAL_S = 360.0


def _children_cpu_s() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _record(row: dict[str, object]) -> None:
    out = Path(os.environ[OUT_ENV]) / f"{os.environ.get('PYTEST_XDIST_WORKER', 'main')}.jsonl"
    with out.open("a", encoding="utf-8") as fh:
        fh.write(json.dumps(row) + "\n")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """The plugin: one row per test (setup, call and teardown together)."""
    if OUT_ENV not in os.environ:
        yield
        return
    wall0, cpu0, kids0 = time.perf_counter(), time.process_time(), _children_cpu_s()
    yield
    _record({"test": item.nodeid, "wall_s": time.perf_counter() - wall0, "cpu_s": time.process_time() - cpu0,
             "children_s": _children_cpu_s() - kids0, "worker": os.environ.get("PYTEST_XDIST_WORKER", "main"),
             "end_epoch_s": time.time()})


@dataclass(frozen=True)
class TestCost:
    test: str
    wall_s: float
    cpu_s: float
    children_s: float
    worker: str = "main"
    #: when the test ended, seconds since the epoch (the workers' clocks are the machine's)
    end_epoch_s: float = 0.0

    @property
    def file(self) -> str:
        return self.test.split("::", 1)[0]

    @property
    def total_s(self) -> float:
        return self.cpu_s + self.children_s


def read_rows(directory: Path) -> list[TestCost]:
    rows = []
    for path in sorted(directory.glob("*.jsonl")):
        for line in path.read_text(encoding="utf-8").splitlines():
            r = json.loads(line)
            rows.append(TestCost(r["test"], r["wall_s"], r["cpu_s"], r["children_s"], r["worker"], r["end_epoch_s"]))
    return rows


def _by_file(rows: list[TestCost]) -> list[tuple[str, int, float, float, float]]:
    """(file, tests, wall_s, worker CPU s, children CPU s) per file, the costliest first."""
    acc: dict[str, list[float]] = defaultdict(lambda: [0.0, 0.0, 0.0, 0.0])
    for r in rows:
        a = acc[r.file]
        a[0] += 1
        a[1] += r.wall_s
        a[2] += r.cpu_s
        a[3] += r.children_s
    table = [(f, int(a[0]), a[1], a[2], a[3]) for f, a in acc.items()]
    return sorted(table, key=lambda t: -(t[3] + t[4]))


def worker_spans(rows: list[TestCost], end_epoch_s: float) -> list[tuple[str, float, float, str]]:
    """(worker, the sum of its tests' wall s, how long before the run ended its last test ended, that test's
    file) per worker: a worker idle at the end is wall time the split of the files lost."""
    spans = []
    for worker in sorted({r.worker for r in rows}):
        mine = [r for r in rows if r.worker == worker]
        last = max(mine, key=lambda r: r.end_epoch_s)
        spans.append((worker, sum(r.wall_s for r in mine), end_epoch_s - last.end_epoch_s, last.file))
    return spans


def report(rows: list[TestCost], wall_s: float, total_cpu_s: float, workers: int, top: int,
           end_epoch_s: float | None = None) -> str:
    cpu_in = sum(r.cpu_s for r in rows)
    kids_in = sum(r.children_s for r in rows)
    outside = total_cpu_s - cpu_in - kids_in
    lines = [
        f"{len(rows)} tests on {workers} workers: {wall_s:.1f} s wall, {total_cpu_s:.1f} CPU-s in all "
        f"({total_cpu_s / (wall_s * workers):.0%} of {workers} cores over the run)",
        f"  in the workers' tests {cpu_in:.1f} CPU-s ({cpu_in / total_cpu_s:.0%}), in the processes the tests "
        f"started {kids_in:.1f} ({kids_in / total_cpu_s:.0%}), outside any test {outside:.1f} ({outside / total_cpu_s:.0%})",
        f"  {GOAL_S:.0f} s on {workers} cores holds {GOAL_S * workers:.0f} CPU-s: this run's CPU is "
        f"x{total_cpu_s / (GOAL_S * workers):.2f} of it",
    ]
    if end_epoch_s is not None:
        lines.append("  each worker: the sum of its tests' wall time; idle at the end (its last test ended before the "
                     "run's end), and that test's file")
        lines += [f"    {w}: {busy:.1f} s in tests, idle {idle:.1f} s at the end after {f}"
                  for w, busy, idle, f in worker_spans(rows, end_epoch_s)]
    lines += [
        "",
        f"the {top} costliest files (CPU-s: worker + started processes; wall: the sum of their tests')",
        f"{'CPU-s':>7s} {'worker':>7s} {'started':>7s} {'wall':>7s} {'tests':>5s}  file",
    ]
    for f, n, wall, cpu, kids in _by_file(rows)[:top]:
        lines.append(f"{cpu + kids:7.1f} {cpu:7.1f} {kids:7.1f} {wall:7.1f} {n:5d}  {f}")
    lines += ["", f"the {top} costliest tests", f"{'CPU-s':>7s} {'worker':>7s} {'started':>7s} {'wall':>7s}  test"]
    for r in sorted(rows, key=lambda r: -r.total_s)[:top]:
        lines.append(f"{r.total_s:7.1f} {r.cpu_s:7.1f} {r.children_s:7.1f} {r.wall_s:7.1f}  {r.test}")
    lines += ["", f"the {top} tests whose wall time most exceeds their CPU (waiting: real time, sleeps, the other "
              "worker, processes they do not reap)", f"{'wait s':>7s} {'wall':>7s} {'CPU-s':>7s}  test"]
    for r in sorted(rows, key=lambda r: -(r.wall_s - r.total_s))[:top]:
        lines.append(f"{r.wall_s - r.total_s:7.1f} {r.wall_s:7.1f} {r.total_s:7.1f}  {r.test}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="pytest-xdist workers, as make test's TEST_WORKERS (default: one per core)")
    ap.add_argument("--top", type=int, default=15, help="rows of each table (default 15)")
    ap.add_argument("pytest_args", nargs="*", help="after --: passed to pytest (default: the whole suite)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="uvpilot-bench-suite-") as out:
        env = dict(os.environ, **{OUT_ENV: out})
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(Path(__file__).parent), env.get("PYTHONPATH")) if p)
        load = os.getloadavg()[0]
        kids0, wall0 = _children_cpu_s(), time.perf_counter()
        rc = subprocess.run([sys.executable, "-m", "pytest", "-n", str(args.workers), "--dist", "loadfile", "-q",
                             "-p", Path(__file__).stem, *args.pytest_args], cwd=ROOT, env=env).returncode
        wall_s, total_s, end_epoch_s = time.perf_counter() - wall0, _children_cpu_s() - kids0, time.time()
        rows = read_rows(Path(out))
    print(f"\nload average before the run {load:.1f}; pytest exited {rc}\n")
    if not rows:
        print("no test ran")
        return rc or 1
    print(report(rows, wall_s, total_s, max(args.workers, 1), args.top, end_epoch_s))
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
