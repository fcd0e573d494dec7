"""The parameters a ground station changed, kept in the vehicle's state directory across restarts.

One JSON file, ``<state dir>/params.json``, holding the values that differ from the
configuration file's (``{"version": 1, "params": {"ALOS_K_O": 50.0, ...}}``): set a parameter
back to the file's value and it leaves the store, so an edit of the configuration is never
hidden by an old copy of the same value. Replaced atomically as the mission store is (write a
temporary file, fsync, rename, fsync the directory): a daemon killed at any instant leaves the
old file or the new one. A file that cannot be read is renamed aside with a ``.bad`` suffix
and reported, never half-applied.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from pathlib import Path

__all__ = ["ParamStore", "PARAM_STORE_VERSION"]

PARAM_STORE_VERSION = 1


class ParamStore:
    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self.path = self.directory / "params.json"

    def save(self, values: Mapping[str, float]) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        doc = {"version": PARAM_STORE_VERSION, "params": {k: float(v) for k, v in values.items()}}
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w") as fh:
            json.dump(doc, fh, indent=1, sort_keys=True)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)
        dir_fd = os.open(self.directory, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)

    def load(self) -> dict[str, float]:
        """The stored values ({} when there is no file). Raises ValueError for a bad file
        (after moving it aside to ``params.json.bad``)."""
        if not self.path.exists():
            return {}
        try:
            doc = json.loads(self.path.read_text())
            if not isinstance(doc, dict) or doc.get("version") != PARAM_STORE_VERSION:
                raise ValueError(f"version {doc.get('version') if isinstance(doc, dict) else None!r}, "
                                 f"expected {PARAM_STORE_VERSION}")
            params = doc["params"]
            if not isinstance(params, dict):
                raise ValueError("params is not a mapping")
            out: dict[str, float] = {}
            for k, v in params.items():
                if not (isinstance(k, str) and isinstance(v, (int, float)) and not isinstance(v, bool)
                        and math.isfinite(v)):
                    raise ValueError(f"entry {k!r}: {v!r} is not a finite number")
                out[k] = float(v)
            return out
        except (ValueError, KeyError, TypeError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            bad = self.path.with_name(self.path.name + ".bad")
            os.replace(self.path, bad)
            raise ValueError(f"{self.path}: unreadable stored parameters ({exc}); moved to {bad.name}") from exc
