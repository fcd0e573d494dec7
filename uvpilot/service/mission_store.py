"""The accepted mission and its current item, kept on disk so a restart reports the same mission.

One JSON file per vehicle, ``mission-<kind>-sys<id>.json`` in the state directory
(:func:`uvpilot.loading.dirs.vehicle_state_name`), replaced atomically (write a temporary
file, fsync, rename, fsync the directory), so a daemon killed at any instant leaves either
the old or the new file, never half of one.

The file records the vehicle it was saved for (kind, system id, and whether item 0 is
home: the configuration's mission convention, ``gcs.mode_encoding``) and when (UTC). A
restore checks it (:meth:`MissionStore.load`): a mission saved for another vehicle, in the
other convention, or holding items this kind does not fly (the upload's own rules,
:func:`uvpilot.mavlink.mission_items.items_misfit`) is moved aside with a ``.misfit``
suffix and reported; a file that cannot be read back (truncated by a disk fault, edited by
hand, from another version) is moved aside with ``.bad``. Neither is ever flown, and
neither is deleted (a name already taken gets ``.1``, ``.2``, ...). A ``mission.json``
written before stored missions named their vehicle (version 1) cannot be told to be this
vehicle's, so it is set aside the same way when this vehicle has no file of its own.

The file also keeps the uploaded geofence (the FENCE mission type) under ``"fence"``.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from uvpilot.loading.dirs import vehicle_state_name
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import home_item_of, items_misfit

__all__ = ["StoreOwner", "StoredMission", "StoredMissionError", "MissionStore", "STORE_VERSION", "LEGACY_NAME"]

STORE_VERSION = 2
#: the one file of every vehicle before version 2 (it named no vehicle)
LEGACY_NAME = "mission.json"
_ITEM_FIELDS = tuple(f.name for f in fields(MissionItem))


@dataclass(frozen=True)
class StoreOwner:
    """The vehicle a stored mission is for: its kind's name, its system id, its mission convention."""

    kind: str
    system_id: int
    home_item: bool  # item 0 is home (ArduPilot's convention, gcs.mode_encoding: ardupilot)

    @classmethod
    def of(cls, config: Any) -> "StoreOwner":
        """The owner of a service configuration's missions."""
        return cls(config.kind.name, int(config.system_id), home_item_of(config.mode_encoding))

    def __str__(self) -> str:
        return f"{self.kind} sysid {self.system_id}"

    @property
    def convention(self) -> str:
        return "item 0 home (ArduPilot's)" if self.home_item else "no home item (PX4's)"


@dataclass(frozen=True)
class StoredMission:
    items: tuple[MissionItem, ...]
    current_seq: int
    fence: tuple[MissionItem, ...] = ()
    owner: StoreOwner | None = None
    saved_utc: str = ""  # ISO 8601, seconds, "Z"

    def describe(self) -> str:
        """``12-item mission saved 2026-12-24T01:02:03Z for usv sysid 1``."""
        return f"{len(self.items)}-item mission saved {self.saved_utc or 'at an unknown time'} for " \
               f"{self.owner if self.owner is not None else 'an unnamed vehicle'}"


class StoredMissionError(ValueError):
    """A stored mission that was not restored; it has been moved to ``moved_to``.

    The text says why, with the file's path; ``summary`` says it without the directory (a STATUSTEXT's).
    """

    def __init__(self, path: Path, what: str, moved_to: Path) -> None:
        super().__init__(f"{path}: {what}; moved to {moved_to.name}")
        self.moved_to = moved_to
        self.summary = f"{what}; set aside as {moved_to.name}"


def _encode_float(v: float) -> float | str:
    return v if math.isfinite(v) else repr(v)  # JSON has no NaN; keep it as "nan"


def _encode_item(it: MissionItem) -> dict[str, object]:
    return {k: (_encode_float(v) if isinstance(v, float) else v) for k, v in asdict(it).items()}


def _decode_item(i: int, raw: dict[str, object]) -> MissionItem:
    if set(raw) != set(_ITEM_FIELDS):
        raise ValueError(f"item {i} has fields {sorted(raw)}")
    kw = {k: (float(v) if k.startswith("param") or k == "z" else v)  # type: ignore[arg-type]
          for k, v in raw.items()}
    return MissionItem(**kw)  # type: ignore[arg-type]


def _decode_owner(raw: object) -> StoreOwner:
    if not isinstance(raw, dict) or set(raw) != {"kind", "system_id", "home_item"}:
        raise ValueError(f"vehicle {raw!r}, expected kind, system_id and home_item")
    kind, sysid, home = raw["kind"], raw["system_id"], raw["home_item"]
    if not (isinstance(kind, str) and isinstance(sysid, int) and not isinstance(sysid, bool)
            and isinstance(home, bool)):
        raise ValueError(f"vehicle {raw!r}, expected a kind name, an integer system id and true/false")
    return StoreOwner(kind, sysid, home)


def _utc_text(t_s: float) -> str:
    return datetime.fromtimestamp(t_s, tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


class MissionStore:
    """One vehicle's stored mission in ``directory``.

    Parameters
    ----------
    directory:
        The vehicle's state directory (it may be shared: the file is named after the vehicle).
    owner:
        The vehicle this store saves for and restores into.
    accept:
        The kind's per-item check (``kind.accept_item()``; None: the boat's default), used on restore.
    clock:
        Seconds since the epoch, for the saved time (injected in tests).
    """

    def __init__(self, directory: str | os.PathLike[str], owner: StoreOwner,
                 accept: Callable[[MissionItem], int] | None = None, *,
                 clock: Callable[[], float] = time.time) -> None:
        self.directory = Path(directory)
        self.owner = owner
        self.path = self.directory / f"mission-{vehicle_state_name(owner.kind, owner.system_id)}.json"
        self._accept = accept
        self._clock = clock

    @classmethod
    def for_config(cls, config: Any) -> "MissionStore":
        """The store of a service configuration's vehicle in its ``state_dir``."""
        return cls(config.state_dir, StoreOwner.of(config), config.kind.accept_item())

    def save(self, items: tuple[MissionItem, ...], current_seq: int, fence: tuple[MissionItem, ...] = ()) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        doc = {
            "version": STORE_VERSION,
            "vehicle": asdict(self.owner),
            "saved_utc": _utc_text(self._clock()),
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
        """This vehicle's stored mission, or None when there is none.

        Raises
        ------
        StoredMissionError
            For a file that cannot be read (moved to ``<name>.bad``) or a mission that does
            not fit this vehicle (moved to ``<name>.misfit``); the message names the file,
            what it holds and why it was not restored.
        """
        path = self.path
        legacy = self.directory / LEGACY_NAME
        if not path.exists():
            if not legacy.exists():
                return None
            path = legacy
        try:
            stored = self._read(path)
        except (ValueError, KeyError, TypeError, json.JSONDecodeError) as exc:
            bad = self._set_aside(path, ".bad")
            raise StoredMissionError(path, f"unreadable stored mission ({exc})", bad) from exc
        why = self._misfit(stored)
        if why is not None:
            aside = self._set_aside(path, ".misfit")
            raise StoredMissionError(path, f"stored {stored.describe()} not restored into {self.owner}: {why}", aside)
        return stored

    def clear(self) -> None:
        self.save((), 0)

    # ------------------------------------------------------------------ helpers
    @staticmethod
    def _read(path: Path) -> StoredMission:
        doc = json.loads(path.read_text())
        if not isinstance(doc, dict):
            raise ValueError("expected a JSON object")
        version = doc.get("version")
        if version == 1:  # before stored missions named their vehicle: read, to be reported and set aside
            owner, saved = None, ""
        elif version == STORE_VERSION:
            owner = _decode_owner(doc["vehicle"])
            saved = doc["saved_utc"]
            if not isinstance(saved, str):
                raise ValueError(f"saved_utc {saved!r}, expected a UTC time")
        else:
            raise ValueError(f"version {version!r}, expected {STORE_VERSION}")
        items = tuple(_decode_item(i, raw) for i, raw in enumerate(doc["items"]))
        fence = tuple(_decode_item(i, raw) for i, raw in enumerate(doc.get("fence", [])))
        current = int(doc["current_seq"])
        if items and not 0 <= current < len(items):
            raise ValueError(f"current_seq {current} outside 0..{len(items) - 1}")
        return StoredMission(items, current, fence, owner, saved)

    def _misfit(self, stored: StoredMission) -> str | None:
        """Why ``stored`` is not this vehicle's to fly, or None."""
        rec = stored.owner
        if rec is None:
            return "the file (version 1) does not say which vehicle it was saved for"
        if (rec.kind, rec.system_id) != (self.owner.kind, self.owner.system_id):
            return f"it was saved for {rec}"
        if rec.home_item != self.owner.home_item:
            return f"it was saved with {rec.convention} mission items, this vehicle's gcs.mode_encoding has " \
                   f"{self.owner.convention}"
        if not stored.items:
            return None
        why = items_misfit(stored.items, self._accept, home_item=self.owner.home_item)
        return None if why is None else f"a {self.owner.kind} does not fly its {why}"

    @staticmethod
    def _set_aside(path: Path, suffix: str) -> Path:
        """Rename ``path`` to ``<name><suffix>`` (or ``.1``, ``.2``, ... after it when taken); never overwrite."""
        target = path.with_name(path.name + suffix)
        k = 0
        while target.exists():
            k += 1
            target = path.with_name(f"{path.name}{suffix}.{k}")
        os.replace(path, target)
        return target
