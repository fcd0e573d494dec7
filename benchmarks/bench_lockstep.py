"""Benchmark: what one lockstep step costs a daemon and its SITL, each in its own process, over MAVLink.

Each run starts a lockstep SITL and the daemon (the config of tests/conftest.py's ``config_text``, as the
end-to-end tests fly it) on free loopback ports, uploads and starts ``--mission`` from a ground-station
endpoint in this process, and waits until the mission completes. Each process's CPU time (user + system,
from /proc through psutil) is read when the vehicle is first ready (its start-up: imports, plant and
pipeline builds, kernels) and again when the mission has completed; the difference over the SITL's
steps (the rows of its truth trace) is the CPU per step. Printed, never asserted: medians over
``--repeats`` runs of the daemon's and the SITL's microseconds of CPU per step, their start-up CPU,
and the wall time per step (both processes take turns, so it is about their sum).

With ``--against DIR`` (another checkout, e.g. a worktree of the main branch) the same runs alternate
between the two, processes started with ``DIR``'s sources (its ``.venv`` when it has one, else this
interpreter), so both see the same load; the ratios are of medians of the same run. The daemon's and the
SITL's kernels are compiled first when the cache is cold (as ``make demo`` does), outside the runs.

Run with `.venv/bin/python benchmarks/bench_lockstep.py [--repeats 5] [--mission missions/lake-survey.yaml]
[--against /tmp/base]`.
"""

from __future__ import annotations

import argparse
import asyncio
import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import psutil
from pymavlink.dialects.v20 import common as mavlink2

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from conftest import config_text, free_udp_ports  # noqa: E402

from uvpilot.loading.missions import load_mission  # noqa: E402
from uvpilot.mavlink.gcs_client import upload_mission  # noqa: E402
from uvpilot.mavlink.mission_items import mission_to_items  # noqa: E402
from uvpilot.mavlink.transport import open_endpoint  # noqa: E402
from uvpilot.service.demo import stop_process, warm_demo_kernels  # noqa: E402
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission  # noqa: E402


@dataclass(frozen=True)
class Run:
    steps: int
    daemon_start_cpu_s: float
    sitl_start_cpu_s: float
    daemon_step_us: float
    sitl_step_us: float
    wall_step_us: float


def _cpu_s(p: psutil.Process) -> float:
    t = p.cpu_times()
    return t.user + t.system


def _python(root: Path) -> str:
    py = root / ".venv" / "bin" / "python"
    return str(py) if py.exists() else sys.executable


async def _fly(root: Path, mission: Path, path: str, tmp: Path) -> Run:
    ap, gcs = free_udp_ports(2)
    config = tmp / "service.yaml"
    config.write_text(config_text(ap_port=ap, gcs_port=gcs, log_dir=tmp / "daemon", lockstep=True, path=path))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    py = _python(root)
    procs = []
    try:
        with (tmp / "daemon.log").open("w") as dlog, (tmp / "sitl.log").open("w") as slog:
            procs.append(subprocess.Popen([py, "-m", "uvpilot.cli", "run", "--config", str(config)], cwd=root,
                                          env=env, stdout=dlog, stderr=subprocess.STDOUT))
            procs.append(subprocess.Popen([py, "-m", "uvpilot.cli", "sitl", "--vehicle", "usv", "--mission-sim",
                                           str(mission), "--connect", f"udpout:127.0.0.1:{ap}", "--lockstep",
                                           "--log", str(tmp / "sitl")], cwd=root, env=env, stdout=slog,
                                          stderr=subprocess.STDOUT))
        daemon, sitl = (psutil.Process(p.pid) for p in procs)
        ep = await open_endpoint(f"udpout:127.0.0.1:{gcs}", source_system=255,
                                 source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        try:
            if await announce_and_wait(ep, 1, timeout_s=60.0) is None:
                raise RuntimeError(f"no HEARTBEAT from the daemon:\n{(tmp / 'daemon.log').read_text()}")
            items = mission_to_items(load_mission(mission))
            if await upload_mission(ep, items, 1, 1, timeout_s=10.0) != mavlink2.MAV_MISSION_ACCEPTED:
                raise RuntimeError("the mission upload was refused")
            d0, s0, t0 = _cpu_s(daemon), _cpu_s(sitl), time.perf_counter()
            if not await start_mission(ep, 1):
                raise RuntimeError("the mission did not start")
            progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=600.0)
            d1, s1, t1 = _cpu_s(daemon), _cpu_s(sitl), time.perf_counter()
        finally:
            ep.close()
        if not progress.completed:
            raise RuntimeError(f"the mission did not complete:\n{(tmp / 'daemon.log').read_text()[-3000:]}")
    finally:
        codes = [stop_process(p) for p in reversed(procs)]
    if codes != [0, 0]:
        raise RuntimeError(f"exit codes {codes}")
    with (tmp / "sitl" / "sitl-truth.csv").open() as fh:
        steps = sum(1 for _ in fh) - 1
    return Run(steps, d0, s0, (d1 - d0) / steps * 1e6, (s1 - s0) / steps * 1e6, (t1 - t0) / steps * 1e6)


def _once(root: Path, mission: Path, path: str) -> Run:
    with tempfile.TemporaryDirectory() as d:
        return asyncio.run(_fly(root, mission, path, Path(d)))


def _med(runs: list[Run], field: str) -> float:
    return statistics.median(getattr(r, field) for r in runs)


FIELDS = (("daemon_step_us", "daemon CPU per step (us)"), ("sitl_step_us", "SITL CPU per step (us)"),
          ("wall_step_us", "wall per step (us)"), ("daemon_start_cpu_s", "daemon start-up CPU (s)"),
          ("sitl_start_cpu_s", "SITL start-up CPU (s)"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--mission", type=Path, default=ROOT / "missions/thesis/alos-scenario1.yaml")
    ap.add_argument("--path", default="hermite", help="the daemon's path (the mission's own, as the tests fly it)")
    ap.add_argument("--against", type=Path, default=None, help="another checkout, run alternately")
    args = ap.parse_args()
    mission = args.mission.resolve()
    warm_demo_kernels()  # the daemon's and SITL's, once (the other checkout's too when its kernels are these)
    here: list[Run] = []
    there: list[Run] = []
    for _ in range(args.repeats):
        here.append(_once(ROOT, mission, args.path))
        if args.against is not None:
            there.append(_once(args.against.resolve(), mission, args.path))
    print(f"{mission.name}, {here[0].steps} steps, medians of {args.repeats} runs (load before: "
          f"{os.getloadavg()[0]:.1f})")
    if args.against is None:
        for field, label in FIELDS:
            print(f"  {label:28s} {_med(here, field):9.1f}")
        return
    print(f"  {'':28s} {'here':>9s} {'against':>9s} {'ratio':>7s}")
    for field, label in FIELDS:
        a, b = _med(here, field), _med(there, field)
        print(f"  {label:28s} {a:9.1f} {b:9.1f} {a / b:7.2f}")


if __name__ == "__main__":
    main()
