"""Where the daemon keeps what outlives a run when a configuration names a relative directory.

A relative ``log: {dir}`` or ``state: {dir}`` of a service configuration is taken under the
user's state directory, ``$XDG_STATE_HOME/uvpilot`` (else ``~/.local/state/uvpilot``), as
the XDG Base Directory specification places logs and state, never under the working
directory (a shipped configuration's own folder may not even be writable). An absolute
directory is used as it is; a directory given on the command line (``--log-dir``) is the
user's own, taken from the working directory.

What a daemon keeps there belongs to one vehicle and is named after it
(:func:`vehicle_state_name`, ``usv-sys1``: its kind and system id), so configurations that
name one directory (two daemons started one after the other, or a copied configuration) never
read each other's state: a boat's stored mission is never restored into a quadrotor.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["state_home", "resolve_state_dir", "vehicle_state_name"]


def state_home() -> Path:
    """``$XDG_STATE_HOME/uvpilot``, else ``~/.local/state/uvpilot`` (a relative XDG_STATE_HOME is ignored)."""
    xdg = os.environ.get("XDG_STATE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".local" / "state"
    return base / "uvpilot"


def resolve_state_dir(directory: str) -> str:
    """``directory`` when absolute (``~`` expanded), else under :func:`state_home`."""
    p = Path(directory).expanduser()
    return str(p if p.is_absolute() else state_home() / p)


def vehicle_state_name(kind_name: str, system_id: int) -> str:
    """``<kind>-sys<id>``: the stem of a vehicle's own files in a state directory (``usv-sys1``)."""
    return f"{kind_name}-sys{int(system_id)}"
