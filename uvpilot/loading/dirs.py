"""Where the daemon keeps what outlives a run when a configuration names a relative directory.

A relative ``log: {dir}`` or ``state: {dir}`` of a service configuration is taken under the
user's state directory, ``$XDG_STATE_HOME/uvpilot`` (else ``~/.local/state/uvpilot``), as
the XDG Base Directory specification places logs and state, never under the working
directory (a shipped configuration's own folder may not even be writable). An absolute
directory is used as it is; a directory given on the command line (``--log-dir``) is the
user's own, taken from the working directory.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["state_home", "resolve_state_dir"]


def state_home() -> Path:
    """``$XDG_STATE_HOME/uvpilot``, else ``~/.local/state/uvpilot`` (a relative XDG_STATE_HOME is ignored)."""
    xdg = os.environ.get("XDG_STATE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".local" / "state"
    return base / "uvpilot"


def resolve_state_dir(directory: str) -> str:
    """``directory`` when absolute (``~`` expanded), else under :func:`state_home`."""
    p = Path(directory).expanduser()
    return str(p if p.is_absolute() else state_home() / p)
