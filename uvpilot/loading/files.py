"""Reading a text file for a loader, with the error a user can act on (file named, nothing echoed).

Every file a loader reads (missions, fleets, configurations, vessels, airframes, LPV tables,
scenario files) goes through :func:`read_text`: at most :data:`MAX_FILE_BYTES`, UTF-8, and an
error that names the file and says what is wrong without quoting what is in it (a path given
by mistake, ``vessel: /etc/passwd``, must not print that file).
"""

from __future__ import annotations

from pathlib import Path

from uvpilot.errors import ConfigError, MissionError

__all__ = ["MAX_FILE_BYTES", "read_mission_text", "read_text", "read_config_text"]

#: the largest file a loader reads: the biggest shipped file is a few kB; a mission of 10,000
#: waypoints is about 0.4 MB
MAX_FILE_BYTES = 4 * 1024 * 1024


def read_text(path: str | Path, error: type[MissionError] = MissionError) -> str:
    """The UTF-8 text of ``path``; ``error`` (naming the file) when it cannot be read as such or is too large."""
    p = Path(path)
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise error(f"the file is {size / 1e6:.1f} MB; uvpilot reads files of at most "
                        f"{MAX_FILE_BYTES / 1e6:.1f} MB", file=str(path))
        with p.open("rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)   # a file that grows while read is cut here, not read without end
    except OSError as exc:
        raise error(f"cannot read the file: {exc.strerror or exc}", file=str(path)) from None
    if len(data) > MAX_FILE_BYTES:
        raise error(f"the file is over {MAX_FILE_BYTES / 1e6:.1f} MB; uvpilot reads files of at most that",
                    file=str(path))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"the file is not UTF-8 text ({exc.reason} at byte {exc.start})", file=str(path)) from None


def read_mission_text(path: str | Path) -> str:
    """The text of a mission file; MissionError (naming the file) when it cannot be read."""
    return read_text(path, MissionError)


def read_config_text(path: str | Path) -> str:
    """The text of a configuration, vessel or airframe file; ConfigError (naming the file) when it cannot be read."""
    return read_text(path, ConfigError)
