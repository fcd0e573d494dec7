"""A health check from the daemon's own run summary: the Dockerfile's HEALTHCHECK.

``python -m uvpilot.service.healthcheck [--pid PID] [--config C ...] [--log-dir DIR]`` asks the
daemon for two run summaries ``interval_s`` apart (SIGUSR1: each vehicle writes
``<log dir>/<stamp>[-sys<id>]-stats.json``, :mod:`uvpilot.service.run_stats`) and exits

- 0 when every vehicle wrote both (its event loop answers) and its autopilot link received
  packets between them (the loop is fed: a frame, a HEARTBEAT),
- 1 otherwise (a daemon still starting, which does not catch SIGUSR1 yet, is not signalled), saying which vehicle and why on stdout (Docker keeps it in ``docker inspect``).

Without ``--config`` it reads the daemon's own command line (``/proc/PID/cmdline``: the
``--config`` and ``--log-dir`` it was started with), so the image's HEALTHCHECK holds for any
``docker run ... --config X``. A vehicle without a log directory writes no summary and cannot
be checked this way: it is reported as unhealthy, saying so.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from uvpilot.errors import UvpilotError
from uvpilot.loading.formation_member import load_vehicle_config
from uvpilot.shipped import config_arg

__all__ = ["daemon_arguments", "summary_after", "check", "main"]


def daemon_arguments(cmdline: Sequence[str]) -> tuple[list[str], str | None]:
    """The ``--config`` values and the ``--log-dir`` of a ``uvpilot run`` command line."""
    configs: list[str] = []
    log_dir: str | None = None
    args = list(cmdline)
    for i, a in enumerate(args):
        for name in ("--config", "--log-dir"):
            value = args[i + 1] if a == name and i + 1 < len(args) else \
                a[len(name) + 1:] if a.startswith(name + "=") else None
            if value is None:
                continue
            if name == "--config":
                configs.append(value)
            else:
                log_dir = value
    return configs, log_dir


def summary_after(log_dir: Path, system_id: int, shared: bool, t0_s: float, wait_s: float) -> dict | None:
    """The vehicle's newest run summary written at or after ``t0_s`` (wall clock), waiting up to ``wait_s``."""
    pattern = f"*-sys{system_id}-stats.json" if shared else "*-stats.json"
    deadline = time.monotonic() + wait_s
    while True:
        fresh = [p for p in log_dir.glob(pattern) if p.stat().st_mtime >= t0_s]
        if fresh:
            newest = max(fresh, key=lambda p: p.stat().st_mtime)
            try:
                return json.loads(newest.read_text())  # written atomically: a whole file or the old one
            except (OSError, json.JSONDecodeError):
                pass
        if time.monotonic() >= deadline:
            return None
        time.sleep(0.05)


def handles_sigusr1(pid: int) -> bool:
    """Whether process ``pid`` catches SIGUSR1 (``SigCgt`` of /proc/PID/status), as the running daemon does.

    Before the daemon installs its handler (while it imports, loads and solves its designs) SIGUSR1
    would end it, so the check never sends one then.
    """
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return bool(int(line.split()[1], 16) >> (signal.SIGUSR1 - 1) & 1)
    return False


def _autopilot_rx(summary: dict) -> int:
    return int(summary.get("links", {}).get("autopilot", {}).get("rx_packets", 0))


def check(pid: int, configs: Sequence[str], log_dir: str | None, interval_s: float = 1.0,
          wait_s: float = 5.0) -> list[str]:
    """What is wrong with the daemon ``pid`` hosting ``configs``; empty when it is healthy."""
    cfgs = [load_vehicle_config(config_arg(c)).with_overrides(log_dir=log_dir) for c in configs]
    dirs = [Path(c.log_dir).resolve() if c.log_dir else None for c in cfgs]
    if not handles_sigusr1(pid):
        return [f"process {pid} does not handle SIGUSR1 yet: the daemon is still starting"]
    rounds: list[list[dict | None]] = []
    for k in range(2):
        if k:
            time.sleep(interval_s)
        t0 = time.time() - 0.01  # file times can be a little coarser than the clock
        os.kill(pid, signal.SIGUSR1)
        rounds.append([summary_after(d, c.system_id, dirs.count(d) > 1, t0, wait_s) if d is not None else None
                       for c, d in zip(cfgs, dirs)])
    problems = []
    for c, d, first, second in zip(cfgs, dirs, *rounds):
        who = f"{c.source}: sys{c.system_id}"
        if d is None:
            problems.append(f"{who}: no log directory, so no run summary to check")
        elif first is None or second is None:
            problems.append(f"{who}: no run summary in {d} within {wait_s:g} s of SIGUSR1: the daemon does not answer")
        elif _autopilot_rx(second) <= _autopilot_rx(first):
            problems.append(f"{who}: nothing from the autopilot ({c.autopilot.url}) in {interval_s:g} s")
    return problems


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m uvpilot.service.healthcheck", description=__doc__.splitlines()[0])
    p.add_argument("--pid", type=int, default=1, help="the daemon's process (default 1: a container's entry point)")
    p.add_argument("--config", action="append", default=[],
                   help="the daemon's --config (default: read from its command line)")
    p.add_argument("--log-dir", help="the daemon's --log-dir, if it was given one")
    p.add_argument("--interval-s", type=float, default=1.0, help="time between the two summaries (default 1)")
    args = p.parse_args(argv)
    configs, log_dir = args.config, args.log_dir
    if not configs:
        try:
            cmdline = Path(f"/proc/{args.pid}/cmdline").read_bytes().decode().split("\0")
        except OSError as exc:
            print(f"unhealthy: cannot read the daemon's command line: {exc}")
            return 1
        configs, log_dir = daemon_arguments(cmdline)
    try:
        problems = check(args.pid, configs, log_dir, args.interval_s)
    except (UvpilotError, OSError, ValueError) as exc:
        print(f"unhealthy: {exc}")
        return 1
    for why in problems:
        print(f"unhealthy: {why}")
    if not problems:
        print("healthy: " + ", ".join(configs))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
