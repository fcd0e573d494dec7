"""The daemon's GNC signal table: CSV rows appended as the loop runs, flushed every second.

Same columns as ``uvpilot.sitl.trace.TRACE_COLUMNS``, then the pipeline's fault-telemetry names
(its ``fault_estimates()``: estimates and decisions, docs/mavlink.md "Fault telemetry"); in the
daemon the position and heading columns hold the navigation solution (the daemon has no ground
truth).

With a ``rotation`` (``log.max_bytes``, ``log.keep``) the file is rotated between rows when it
would grow past its size, each part starting with the header (:mod:`uvpilot.service.log_rotation`).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import IO, Sequence

from uvpilot.config import LogRotation
from uvpilot.service.log_rotation import shift_parts
from uvpilot.sitl.trace import TRACE_COLUMNS

__all__ = ["GncCsvLog"]


class _CountingText:
    """A text sink that counts what passes through it (ASCII: characters are bytes)."""

    def __init__(self, fh: IO[str]) -> None:
        self.fh = fh
        self.chars = 0

    def write(self, text: str) -> int:
        self.chars += len(text)
        return self.fh.write(text)


class GncCsvLog:
    def __init__(self, path: str | Path, extra_columns: Sequence[str] = (), rotation: LogRotation | None = None) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rotation = rotation
        self.rotations = 0
        self.names = tuple(n for n, _ in TRACE_COLUMNS) + tuple(c for c in extra_columns
                                                                if c not in dict(TRACE_COLUMNS))
        self._open()
        self._last_flush_s = -math.inf

    def _open(self) -> None:
        self._fh: IO[str] | None = self.path.open("w", newline="")
        self._sink = _CountingText(self._fh)
        self._w = csv.writer(self._sink)
        self._w.writerow(self.names)
        self._header_chars = self._sink.chars

    def write(self, row: dict[str, float], now_s: float) -> None:
        if self._fh is None:
            return
        cells = ["" if not math.isfinite(v := float(row.get(n, math.nan))) else repr(v) for n in self.names]
        if self.rotation is not None and self._sink.chars > self._header_chars:
            # a row's length: its cells, the commas between them and the line end csv writes
            adding = sum(len(c) for c in cells) + len(cells) - 1 + 2
            if self._sink.chars + adding > self.rotation.max_bytes:
                self._rotate()
        self._w.writerow(cells)
        if now_s - self._last_flush_s >= 1.0:
            self._fh.flush()
            self._last_flush_s = now_s

    def _rotate(self) -> None:
        assert self._fh is not None and self.rotation is not None
        self._fh.close()
        shift_parts(self.path, self.rotation.keep)
        self._open()
        self.rotations += 1

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
