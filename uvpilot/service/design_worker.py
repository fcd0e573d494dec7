"""Solving a vehicle's LMI design in a worker process while the vehicle flies its fallback law.

A daemon start whose control law needs a design that is not in the synthesis cache
(:class:`uvpilot.control.synthesis_cache.DesignNotCached`) does not solve it on the event loop:
:meth:`VehicleContext.build <uvpilot.service.daemon.VehicleContext.build>` builds the kind's
pipeline flying its simple law (:meth:`VehicleKind.pipeline_awaiting_design`), and the daemon
starts a :class:`DesignWorker`: a separate process (``spawn``: nothing of the daemon's sockets or
loop is inherited) that builds the configured pipeline, which solves every design it needs into
the same cache directory, and reports back over a pipe. The event loop only waits on the pipe's
file descriptor. When the worker reports success the daemon builds the designed law from the now
warm cache (:func:`cached_only`: never a solve on the loop) and hands it over at the next step
(:meth:`VehicleKind.adopt_design`).

The same worker re-designs a running law when a ground station sets a parameter its design is made
from (SF_DESIGN_SPD): the present design flies on meanwhile (``Daemon._redesign``); and when a fault
estimate has settled (online re-synthesis, :mod:`uvpilot.vehicles.resynthesis`): then the pending
design's ``job`` is the law's own solve (``Daemon._resynthesize``), run in place of a pipeline build.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace
from multiprocessing.connection import Connection
from typing import Any

from uvpilot.control.cached_only import CACHED_ONLY_ENV

__all__ = ["cached_only", "PendingDesign", "DesignWorker", "DesignFailed", "DesignOutcomeFailed"]


@contextmanager
def cached_only() -> Iterator[None]:
    """The synthesis cache answers from disk only while this holds: a design that is not cached raises
    :class:`~uvpilot.control.synthesis_cache.DesignNotCached` instead of being solved."""
    old = os.environ.get(CACHED_ONLY_ENV)
    os.environ[CACHED_ONLY_ENV] = "1"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(CACHED_ONLY_ENV, None)
        else:
            os.environ[CACHED_ONLY_ENV] = old


@dataclass(frozen=True)
class PendingDesign:
    """A vehicle flying ``fallback_law`` because ``reason`` (the design that was not cached).

    ``job``: when given, what the worker runs instead of building ``config``'s pipeline (a picklable
    call that solves a design into the synthesis cache: a law's re-design for a settled fault estimate).
    """

    config: Any  # the ServiceConfig the design is for (with the restored parameters)
    params: Any  # its vessel or airframe
    reason: str
    fallback_law: str
    job: Callable[[], Any] | None = None


class DesignFailed(RuntimeError):
    """The worker could not solve the design (its error text, e.g. a SynthesisError's)."""


@dataclass(frozen=True)
class DesignOutcomeFailed:
    """Why a design did not take over: ``short`` for a STATUSTEXT, ``detail`` for the log."""

    short: str
    detail: str


def _solve(config: Any, params: Any, conn: Connection, job: Callable[[], Any] | None = None) -> None:
    """The worker's whole job: build the configured pipeline (solving and caching its designs), or run ``job``."""
    try:
        t0 = time.perf_counter()
        if job is None:
            config.kind.pipeline(params, config)
        else:
            job()
        conn.send(("ok", time.perf_counter() - t0))
    except Exception as exc:  # reported to the daemon, which keeps flying the fallback law
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


class DesignWorker:
    """One worker process solving ``pending``'s design; :meth:`wait` for it, :meth:`stop` to end it.

    The process is started by :meth:`start` and always ended by :meth:`stop` (terminated if it is
    still solving), so a daemon that stops mid-design leaves no process behind.
    """

    def __init__(self, pending: PendingDesign) -> None:
        self.pending = pending
        self._ctx = multiprocessing.get_context("spawn")
        self._proc: Any | None = None
        self._conn: Connection | None = None

    @property
    def pid(self) -> int | None:
        return None if self._proc is None else self._proc.pid

    def start(self) -> None:
        recv, send = self._ctx.Pipe(duplex=False)
        cfg = self.pending.config
        # the failsafe table is a read-only mapping, which does not pickle; the design does not read it
        cfg = replace(cfg, failsafe=replace(cfg.failsafe, actions=dict(cfg.failsafe.actions)))
        proc = self._ctx.Process(target=_solve, args=(cfg, self.pending.params, send, self.pending.job),
                                 name="uvpilot-design", daemon=True)
        try:
            proc.start()
        finally:
            send.close()  # the child holds its own sending end; EOF here when it exits
        self._proc, self._conn = proc, recv

    async def wait(self) -> float:
        """The worker's solve time in seconds, once it reports; DesignFailed if it failed or died."""
        assert self._conn is not None, "start() first"
        loop = asyncio.get_running_loop()
        ready: asyncio.Future[None] = loop.create_future()
        fd = self._conn.fileno()
        loop.add_reader(fd, lambda: ready.done() or ready.set_result(None))
        try:
            await ready
        finally:
            loop.remove_reader(fd)
        try:
            status, value = self._conn.recv()
        except EOFError:
            code = None if self._proc is None else self._proc.exitcode
            raise DesignFailed(f"the design worker exited without an answer (exit code {code})") from None
        if status != "ok":
            raise DesignFailed(str(value))
        return float(value)

    def stop(self) -> None:
        """End the worker (terminate it if it is still running) and close the pipe."""
        if self._proc is not None:
            if self._proc.is_alive():
                self._proc.terminate()
            self._proc.join()
            self._proc.close()
            self._proc = None
        if self._conn is not None:
            self._conn.close()
            self._conn = None
