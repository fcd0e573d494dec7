"""A campaign's cases run on local processes or on a Dask cluster, each finished row journalled at once.

The results directory holds ``campaign.json`` (the spec's fingerprint: one directory, one
campaign) and ``journal.jsonl`` (one JSON row a line, appended and flushed as each case
finishes). A rerun with the same directory skips the cases whose ids the journal holds,
so an interrupted campaign continues where it stopped; a different spec is refused. The
rows come back in the campaign's order whatever order the cases finished in, and are the
same wherever they ran: a case is a pure function of the base mission and its parameters.
"""

from __future__ import annotations

import json
import os
import signal
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from uvpilot.campaign.run_case import run_case, vehicle_params
from uvpilot.campaign.spec import CampaignSpec, Case
from uvpilot.errors import MissionError

__all__ = ["MARKER", "JOURNAL", "prepare_directory", "Journal", "run_cases", "default_workers"]

MARKER = "campaign.json"
JOURNAL = "journal.jsonl"


def default_workers() -> int:
    """Every core this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def prepare_directory(out_dir: Path, spec: CampaignSpec, marker: dict[str, Any] | None) -> None:
    """Make ``out_dir`` this campaign's: refuse one that holds another spec's results, else mark it.

    ``marker`` is the directory's marker as read (:func:`uvpilot.loading.campaign.read_marker`).
    """
    if marker is not None and marker["fingerprint"] != spec.fingerprint:
        raise MissionError(f"{out_dir} holds the results of another campaign ({marker.get('spec', '?')}, or this "
                           f"spec or its base mission before an edit); give another --out or remove the directory",
                           file=str(out_dir / MARKER))
    out_dir.mkdir(parents=True, exist_ok=True)
    if marker is None:
        (out_dir / MARKER).write_text(json.dumps({"spec": spec.source, "fingerprint": spec.fingerprint}) + "\n",
                                      encoding="utf-8")


class Journal:
    """Appends each finished row to ``journal.jsonl`` and flushes it, so a stop loses no finished case."""

    def __init__(self, out_dir: Path) -> None:
        self._f = (out_dir / JOURNAL).open("a", encoding="utf-8")

    def append(self, row: dict[str, Any]) -> None:
        self._f.write(json.dumps(row) + "\n")
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self) -> None:
        self._f.close()


def run_cases(mission: Any, cases: Iterable[Case], on_row: Callable[[dict[str, Any]], None], *,
              workers: int = 1, dask_address: str | None = None) -> None:
    """Fly every case and hand each row to ``on_row`` as it finishes (in finishing order).

    ``dask_address``: on the dask.distributed cluster there (``tcp://HOST:PORT``); else on
    ``workers`` local processes (1: in this process). On KeyboardInterrupt no new case starts,
    the local cases in flight finish and are handed on, and the interrupt goes on up.
    """
    todo = list(cases)
    if not todo:
        return
    if dask_address is not None:
        _run_dask(mission, todo, on_row, dask_address)
        return
    params = vehicle_params(mission)  # read once here, not once a case in the workers
    if workers <= 1:
        for case in todo:
            on_row(run_case(mission, case, params))
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=_ignore_interrupts) as pool:
            futures = [pool.submit(run_case, mission, case, params) for case in todo]
            seen: set[int] = set()
            try:
                for fut in as_completed(futures):
                    seen.add(id(fut))
                    on_row(fut.result())
            except KeyboardInterrupt:
                # Ctrl-C: nothing new starts; the cases in flight finish and are kept (a second Ctrl-C
                # stops at once), so the rerun starts from a clean journal
                for fut in futures:
                    fut.cancel()
                for fut in futures:
                    if id(fut) not in seen and not fut.cancelled():
                        on_row(fut.result())
                raise


def _ignore_interrupts() -> None:
    """A worker leaves Ctrl-C (sent to the terminal's whole process group) to the parent, which stops them."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_dask(mission: Any, todo: list[Case], on_row: Callable[[dict[str, Any]], None], address: str) -> None:
    from dask.distributed import Client
    from dask.distributed import as_completed as dask_completed

    with Client(address, set_as_default=False) as client:
        shared = client.scatter(mission, broadcast=True)
        params = vehicle_params(mission)
        futures = [client.submit(run_case, shared, case, params, key=f"uvpilot-case-{case.case_id}-{case.index}",
                                 pure=False) for case in todo]
        try:
            for fut in dask_completed(futures, loop=client.loop):
                on_row(fut.result())
        finally:
            client.cancel(futures)
