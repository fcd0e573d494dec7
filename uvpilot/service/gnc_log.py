"""The daemon's GNC signal table: CSV rows appended as the loop runs, flushed every second.

Same columns as ``uvpilot.sitl.trace.TRACE_COLUMNS``, then the pipeline's fault-telemetry names
(its ``fault_estimates()``: estimates and decisions, docs/mavlink.md "Fault telemetry"); in the
daemon the position and heading columns hold the navigation solution (the daemon has no ground
truth).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import IO, Sequence

from uvpilot.sitl.trace import TRACE_COLUMNS

__all__ = ["GncCsvLog"]


class GncCsvLog:
    def __init__(self, path: str | Path, extra_columns: Sequence[str] = ()) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh: IO[str] | None = self.path.open("w", newline="")
        self._w = csv.writer(self._fh)
        self.names = tuple(n for n, _ in TRACE_COLUMNS) + tuple(c for c in extra_columns
                                                                if c not in dict(TRACE_COLUMNS))
        self._w.writerow(self.names)
        self._last_flush_s = -math.inf

    def write(self, row: dict[str, float], now_s: float) -> None:
        if self._fh is None:
            return
        self._w.writerow(["" if not math.isfinite(v := float(row.get(n, math.nan))) else repr(v) for n in self.names])
        if now_s - self._last_flush_s >= 1.0:
            self._fh.flush()
            self._last_flush_s = now_s

    def close(self) -> None:
        if self._fh is not None:
            self._fh.close()
            self._fh = None
