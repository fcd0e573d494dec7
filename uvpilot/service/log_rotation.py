"""Size-based rotation of the daemon's log files: tlogs, the GNC CSV and the text log.

A log file that would grow past ``log.max_bytes`` (:class:`uvpilot.config.LogRotation`) is
closed and renamed to its first part, the parts before it move up one, the one beyond
``log.keep`` is deleted, and writing goes on in a fresh file of the original name::

    20261224-021500-autopilot.tlog      the live file
    20261224-021500-autopilot.1.tlog    the newest full part
    ...
    20261224-021500-autopilot.5.tlog    the oldest kept (with keep: 5)

The part number goes before the suffix, so every part keeps the name a tool recognises
(pymavlink opens a ``.tlog`` as a telemetry log by its suffix). Each part is whole: a tlog
rotates between records, a CSV between rows and starts again with its header, so every
part reads on its own. A part that would hold nothing (a single record larger than
``max_bytes``) is not made: that record goes into the file as it is.
"""

from __future__ import annotations

import logging
import logging.handlers
import os
from pathlib import Path

from uvpilot.config import LogRotation
from uvpilot.mavlink.tlog import FLUSH_INTERVAL_S, TlogWriter

__all__ = ["part_path", "shift_parts", "rotation_due", "RotatingTlogWriter", "rotating_text_handler"]

_TLOG_STAMP_BYTES = 8


def part_path(path: Path, i: int) -> Path:
    """The ``i``-th rotated part of ``path``: ``NAME.i.SUFFIX`` (``i`` >= 1, 1 the newest)."""
    return path.with_name(f"{path.stem}.{i}{path.suffix}")


def shift_parts(path: Path, keep: int) -> None:
    """Make room for a new part 1: delete part ``keep``, move each part up one, ``path`` becomes part 1."""
    part_path(path, keep).unlink(missing_ok=True)
    for i in range(keep - 1, 0, -1):
        src = part_path(path, i)
        if src.exists():
            os.replace(src, part_path(path, i + 1))
    if path.exists():
        os.replace(path, part_path(path, 1))


def rotation_due(rotation: LogRotation, size_bytes: int, adding_bytes: int) -> bool:
    """Whether a file of ``size_bytes`` must rotate before ``adding_bytes`` more (never when it is empty)."""
    return size_bytes > 0 and size_bytes + adding_bytes > rotation.max_bytes


class RotatingTlogWriter(TlogWriter):
    """A :class:`~uvpilot.mavlink.tlog.TlogWriter` that rotates between records by size."""

    def __init__(self, path: str | os.PathLike[str], rotation: LogRotation,
                 flush_interval_s: float = FLUSH_INTERVAL_S) -> None:
        super().__init__(path, flush_interval_s)
        self.rotation = rotation
        self.size_bytes = 0
        self.rotations = 0

    def write(self, packet: bytes, t_usec: int | None = None) -> None:
        adding = _TLOG_STAMP_BYTES + len(packet)
        if not self.closed and rotation_due(self.rotation, self.size_bytes, adding):
            self._rotate()
        super().write(packet, t_usec)
        self.size_bytes += adding

    def _rotate(self) -> None:
        self.close()  # flushed and closed: the part is whole
        shift_parts(self.path, self.rotation.keep)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed by close()
        self.size_bytes = 0
        self.rotations += 1


def rotating_text_handler(path: Path, rotation: LogRotation) -> logging.Handler:
    """A logging handler writing ``path``, rotated by size into the same ``NAME.i.SUFFIX`` parts."""
    handler = logging.handlers.RotatingFileHandler(path, maxBytes=rotation.max_bytes, backupCount=rotation.keep,
                                                   encoding="utf-8")

    def namer(default: str) -> str:  # the stdlib's NAME.SUFFIX.i, as NAME.i.SUFFIX
        base, _, index = default.rpartition(".")
        return str(part_path(Path(base), int(index)))

    handler.namer = namer
    handler.setFormatter(logging.Formatter("%(asctime)s %(name)s %(levelname)s %(message)s"))
    return handler
