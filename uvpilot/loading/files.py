"""Reading a text file for a loader, with the error a user can act on (file named, nothing echoed)."""

from __future__ import annotations

from pathlib import Path

from uvpilot.errors import MissionError

__all__ = ["read_mission_text", "read_text"]


def read_text(path: str | Path, error: type[MissionError] = MissionError) -> str:
    """The UTF-8 text of ``path``; ``error`` (naming the file) when it cannot be read as such."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise error(f"cannot read the file: {exc.strerror or exc}", file=str(path)) from None
    except UnicodeDecodeError as exc:
        raise error(f"the file is not UTF-8 text ({exc.reason})", file=str(path)) from None


def read_mission_text(path: str | Path) -> str:
    """The text of a mission file; MissionError (naming the file) when it cannot be read as UTF-8."""
    return read_text(path, MissionError)
