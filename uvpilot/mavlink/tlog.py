"""Telemetry log (.tlog) writer: the format MAVProxy and QGroundControl write.

Each record is the packet's time as an 8-byte big-endian count of
microseconds since the Unix epoch, followed by the raw MAVLink packet bytes.
pymavlink's ``mavutil.mavlink_connection("x.tlog")`` and ``mavlogdump.py``
read it back.
"""

from __future__ import annotations

import asyncio
import os
import struct
import time
from pathlib import Path
from types import TracebackType

__all__ = ["TlogWriter", "FLUSH_INTERVAL_S"]

#: buffered records reach the file at most this long after they were written
FLUSH_INTERVAL_S = 1.0

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append MAVLink packets with timestamps to a .tlog file.

    Parameters
    ----------
    path:
        File to create (truncated if it exists); parent directories must exist.
    flush_interval_s:
        Longest time a written record may sit in the buffer. Writes flush when
        the last flush is older than this; inside a running asyncio loop a timer
        also flushes a quiet buffer, so the file is never more than this behind.

    Notes
    -----
    ``write`` never blocks on the network and raises ``ValueError`` after
    ``close``. Use as a context manager to close it.
    """

    def __init__(self, path: str | os.PathLike[str], flush_interval_s: float = FLUSH_INTERVAL_S) -> None:
        if not flush_interval_s > 0:
            raise ValueError(f"flush_interval_s must be > 0, got {flush_interval_s}")
        self.path = Path(path)
        self.flush_interval_s = flush_interval_s
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by close()
        self._last_flush_s = time.monotonic()
        self._dirty = False
        self._timer: asyncio.TimerHandle | None = None
        self.records = 0

    @property
    def closed(self) -> bool:
        return self._file.closed

    def write(self, packet: bytes, t_usec: int | None = None) -> None:
        """Append one packet stamped ``t_usec`` (Unix time in us; now if None)."""
        if self._file.closed:
            raise ValueError(f"write to closed tlog {self.path}")
        if t_usec is None:
            t_usec = time.time_ns() // 1000
        if not 0 <= t_usec < 2**64:
            raise ValueError(f"t_usec must fit an unsigned 64-bit integer, got {t_usec}")
        self._file.write(_STAMP.pack(t_usec))
        self._file.write(packet)
        self.records += 1
        self._dirty = True
        now = time.monotonic()
        if now - self._last_flush_s >= self.flush_interval_s:
            self.flush()
        elif self._timer is None:
            self._arm_timer()

    def _arm_timer(self) -> None:
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            return  # no loop (plain script): the next write or close() flushes
        self._timer = loop.call_later(self.flush_interval_s, self._on_timer)

    def _on_timer(self) -> None:
        self._timer = None
        if not self._file.closed and self._dirty:
            self.flush()

    def flush(self) -> None:
        """Push buffered records to the operating system."""
        if self._file.closed:
            return
        self._file.flush()
        self._dirty = False
        self._last_flush_s = time.monotonic()

    def close(self) -> None:
        """Flush and close; further writes raise ValueError. Idempotent."""
        if self._timer is not None:
            self._timer.cancel()
            self._timer = None
        if not self._file.closed:
            self._file.flush()
            self._file.close()

    def __enter__(self) -> "TlogWriter":
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
