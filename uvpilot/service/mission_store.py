"""The accepted mission and its current item, kept on disk so a restart reports the same mission.

One JSON file, replaced atomically (write a temporary file, fsync, rename, fsync the
directory), so a daemon killed at any instant leaves either the old or the new file,
never half of one. A file that cannot be read back (truncated by a disk fault, edited by
hand, from a newer version) is renamed aside with a ``.bad`` suffix and reported; it is
never silently flown.

The file also keeps the uploaded geofence (the FENCE mission type) under ``"fence"``; a
file written before fences were stored has no such key and reads back with no fence.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import asdict, dataclass, fields
from pathlib import Path

from uvpilot.mavlink.mission_item import MissionItem

__all__ = ["StoredMission", "MissionStore", "STORE_VERSION"]

STORE_VERSION = 1
_ITEM_FIELDS = tuple(f.name for f in fields(MissionItem))


@dataclass(frozen=True)
class StoredMission:
    items: tuple[MissionItem, ...]
    current_seq: int
    fence: tuple[MissionItem, ...] = ()


def _encode_float(v: float) -> float | str:
    return v if math.isfinite(v) else repr(v)  # JSON has no NaN; keep it as "nan"


def _decode_float(v: float | str) -> float:
    return float(v)


def _encode_item(it: MissionItem) -> dict[str, object]:
    return {k: (_encode_float(v) if isinstance(v, float) else v) for k, v in asdict(it).items()}


def _decode_item(i: int, raw: dict[str, object]) -> MissionItem:
    if set(raw) != set(_ITEM_FIELDS):
        raise ValueError(f"item {i} has fields {sorted(raw)}")
    kw = {k: (_decode_float(v) if k.startswith("param") or k == "z" else v)  # type: ignore[arg-type]
          for k, v in raw.items()}
    return MissionItem(**kw)  # type: ignore[arg-type]


class MissionStore:
    def __init__(self, directory: str | os.PathLike[str]) -> None:
        self.directory = Path(directory)
        self.path = self.directory / "mission.json"

    def save(self, items: tuple[MissionItem, ...], current_seq: int, fence: tuple[MissionItem, ...] = ()) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        doc = {
            "version": STORE_VERSION,
            "current_seq": int(current_seq),
            "items": [_encode_item(it) for it in items],
            "fence": [_encode_item(it) for it in fence],
        }
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w") as fh:
            json.dump(doc, fh, separators=(",", ":"))
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, self.path)
        dir_fd = os.open(self.directory, os.O_RDONLY)
        try:
            os.fsync(dir_fd)
        finally:
            os.close(dir_fd)

    def load(self) -> StoredMission | None:
        """The stored mission, or None when there is none. Raises ValueError for a bad file
        (after moving it aside to ``mission.json.bad``)."""
        if not self.path.exists():
            return None
        try:
            doc = json.loads(self.path.read_text())
            if doc.get("version") != STORE_VERSION:
                raise ValueError(f"version {doc.get('version')!r}, expected {STORE_VERSION}")
            items = [_decode_item(i, raw) for i, raw in enumerate(doc["items"])]
            fence = tuple(_decode_item(i, raw) for i, raw in enumerate(doc.get("fence", [])))
            current = int(doc["current_seq"])
            if items and not 0 <= current < len(items):
                raise ValueError(f"current_seq {current} outside 0..{len(items) - 1}")
            return StoredMission(tuple(items), current, fence)
        except (ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
            bad = self.path.with_name(self.path.name + ".bad")
            os.replace(self.path, bad)
            raise ValueError(f"{self.path}: unreadable stored mission ({exc}); moved to {bad.name}") from exc

    def clear(self) -> None:
        self.save((), 0)
