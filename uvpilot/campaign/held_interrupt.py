"""Ctrl-C held off while a few lines run, then raised: :func:`held_interrupt`.

Blocking SIGINT with ``signal.pthread_sigmask`` holds it off only in the calling thread. A process
with other threads (a ``ProcessPoolExecutor`` has one that manages its queue) gets the signal on
one of those instead, and Python still raises KeyboardInterrupt in the main thread at its next
instruction, inside the lines that were meant to be whole. This module replaces the Python-level
handler instead, which is where KeyboardInterrupt is raised.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType

__all__ = ["held_interrupt"]


@contextmanager
def held_interrupt() -> Iterator[None]:
    """Run the block whole: a SIGINT that arrives in it is noted and raised again when it ends (so
    the handler that was in place, KeyboardInterrupt by default, acts on it then). Main thread only,
    as ``signal.signal`` is."""
    pending: list[int] = []

    def note(signum: int, frame: FrameType | None) -> None:
        pending.append(signum)

    previous = signal.signal(signal.SIGINT, note)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if pending:
            signal.raise_signal(signal.SIGINT)
