"""A plain-text progress bar for a campaign: cases done, the rate and the time left, on one line.

The clock is passed in (``time.monotonic`` from the command line), so the arithmetic is
testable with a stepped clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TextIO

__all__ = ["Progress", "progress_line"]

_WIDTH = 30


def _duration(s: float) -> str:
    if not math.isfinite(s):
        return "?"
    s = int(round(s))
    h, rem = divmod(s, 3600)
    m, sec = divmod(rem, 60)
    return f"{h}:{m:02d}:{sec:02d}" if h else f"{m}:{sec:02d}"


def progress_line(done: int, total: int, elapsed_s: float, skipped: int = 0) -> str:
    """``[#####.....] 12/40 cases, 2.3 cases/s, 0:12 left``; the rate counts only the cases run now
    (``skipped`` of the ``done`` were finished by an earlier run)."""
    ran = done - skipped
    rate = ran / elapsed_s if elapsed_s > 0 and ran > 0 else math.nan
    left = (total - done) / rate if rate > 0 else math.nan
    filled = _WIDTH * done // total if total else _WIDTH
    bar = "#" * filled + "." * (_WIDTH - filled)
    rate_text = "?" if math.isnan(rate) else f"{rate:.2f}"
    return f"[{bar}] {done}/{total} cases, {rate_text} cases/s, {_duration(left)} left"


class Progress:
    """Rewrites one stderr line per finished case (a newline at :meth:`close`)."""

    def __init__(self, total: int, stream: TextIO, clock: Callable[[], float], skipped: int = 0) -> None:
        self.total = total
        self.stream = stream
        self.clock = clock
        self.skipped = skipped
        self.done = skipped
        self._t0 = clock()
        self._show()

    def _show(self) -> None:
        self.stream.write("\rcampaign: " + progress_line(self.done, self.total, self.clock() - self._t0, self.skipped))
        self.stream.flush()

    def advance(self) -> None:
        self.done += 1
        self._show()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
