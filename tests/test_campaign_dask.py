"""A campaign on a real dask.distributed cluster on 127.0.0.1 gives the rows of the local run.

The test starts ``dask scheduler`` and two ``dask worker`` processes (no nanny: one process
each), waits for both workers by asking the scheduler until a deadline, runs the same cases
there and locally, and stops every process it started.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from uvpilot.campaign.cases import expand
from uvpilot.campaign.execute import run_cases
from uvpilot.loading.campaign import parse_campaign

DASK = str(Path(sys.executable).with_name("dask"))

SPEC = """\
mission: campaigns/usv-rudder
duration_s: 20
laws: [adaptive-ftc, los-heading]
faults:
  - kind: loe
    actuator: rudder
    value: [0.3, 0.8]
    start_s: {min: 2, max: 10}
current: {speed_mps: 0.4, direction_deg: 60}
sample: {count: 2, seed: 3}
"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _stop(procs: list[subprocess.Popen]) -> None:  # type: ignore[type-arg]
    """The workers first, while their scheduler still answers their goodbye (a worker whose scheduler is gone
    waits to reconnect before it gives up), then the scheduler; SIGKILL for any that does not end in 20 s."""
    for group in (procs[1:], procs[:1]):
        for p in group:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in group:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []  # type: ignore[type-arg]
    common = {"cwd": tmp_path, "start_new_session": True, "stdin": subprocess.DEVNULL}
    try:
        procs.append(subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                       "--no-dashboard"], stdout=(tmp_path / "scheduler.log").open("w"),
                                      stderr=subprocess.STDOUT, **common))
        for i in range(2):
            procs.append(subprocess.Popen([DASK, "worker", address, "--nthreads", "1", "--no-nanny",
                                           "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{i}",
                                           "--local-directory", str(tmp_path / f"w{i}")],
                                          stdout=(tmp_path / f"worker{i}.log").open("w"), stderr=subprocess.STDOUT,
                                          **common))
        _wait_for_workers(address, 2, deadline_s=120.0, procs=procs)
        yield address
    finally:
        _stop(procs)


def _wait_for_workers(address: str, n: int, *, deadline_s: float, procs: list) -> None:  # type: ignore[type-arg]
    """Ask the scheduler how many workers it has until ``n`` have joined or the deadline passes."""
    from dask.distributed import Client

    end = time.monotonic() + deadline_s
    while True:
        dead = [p.args for p in procs if p.poll() is not None]
        assert not dead, f"a dask process exited: {dead}"
        try:
            with Client(address, timeout=5, set_as_default=False) as client:
                while len(client.scheduler_info(n_workers=-1)["workers"]) < n:
                    assert time.monotonic() < end, f"fewer than {n} dask workers joined within {deadline_s} s"
                    time.sleep(0.2)
                return
        except OSError:  # the scheduler is not listening yet
            assert time.monotonic() < end, f"the dask scheduler at {address} did not answer within {deadline_s} s"
            time.sleep(0.2)


def test_the_cases_on_a_dask_cluster_are_the_local_rows(cluster, tmp_path):
    spec = parse_campaign(SPEC, str(tmp_path / "spec.yaml"))
    cases = expand(spec)
    assert len(cases) == 2 * 2 * 2  # sizes x samples x laws
    remote: list[dict] = []
    run_cases(spec.mission, cases, remote.append, dask_address=cluster)
    local: list[dict] = []
    run_cases(spec.mission, cases, local.append, workers=1)
    assert len(remote) == len(cases)
    remote.sort(key=lambda r: r["case_index"])
    assert all(r["error"] == "" for r in local)
    assert json.dumps(remote) == json.dumps(local)  # bit for bit, NaN columns included


def test_uvpilot_campaign_dask_writes_the_tables_of_a_local_run(cluster, tmp_path):
    from uvpilot.cli import main

    spec = tmp_path / "spec.yaml"
    spec.write_text(SPEC, encoding="utf-8")
    on_dask, local = tmp_path / "dask", tmp_path / "local"
    assert main(["campaign", str(spec), "--out", str(on_dask), "--csv", "--dask", cluster]) == 0
    assert main(["campaign", str(spec), "--out", str(local), "--csv", "--workers", "1"]) == 0
    for name in ("cases.csv", "summary.csv"):
        assert (on_dask / name).read_text() == (local / name).read_text()
