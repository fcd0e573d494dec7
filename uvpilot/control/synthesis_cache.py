"""On-disk cache of LMI synthesis results, so a second start does not solve again.

Each result is stored as ``<key>.npz`` (its arrays) and ``<key>.json`` (its scalars,
the SHA-256 of the npz bytes and the synthesis version). The key is the SHA-256 of
a canonical encoding of everything the result depends on: model matrices,
weights, limits, options and :data:`uvpilot.control.synthesis.SYNTHESIS_VERSION`.
Both files are written to a temporary name and renamed into place, json last, so
a reader sees a whole entry or none. An entry that cannot be read or does not
match its checksum is ignored, solved again and replaced.

Entries live in the user's cache directory, :func:`default_cache_dir`
(``$XDG_CACHE_HOME/uvpilot/synthesis``, else ``~/.cache/uvpilot/synthesis``), unless a
directory is given; never in the working directory.

With ``UVPILOT_SYNTHESIS_CACHED_ONLY=1`` in the environment (``uvpilot run --check-config``
sets it) a request that is not cached raises :class:`DesignNotCached` instead of solving, so
a check says which design a start would solve, and writes nothing.

Example::

    cache = SynthesisCache()                    # ~/.cache/uvpilot/synthesis
    gain = cache.tracking(problem)              # solves, then stores
    gain = SynthesisCache().tracking(problem)   # loads; cache.solves stays 0
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any, Callable, TypeVar

import numpy as np

from uvpilot.control import synthesis as syn
from uvpilot.control.cached_only import CACHED_ONLY_ENV, DesignNotCached

__all__ = ["default_cache_dir", "SynthesisCache", "cache_key", "DesignNotCached", "CACHED_ONLY_ENV"]


_RESULT_TYPES: dict[str, Any] = {
    "TrackingGain": syn.TrackingGain,
    "PolytopicGain": syn.PolytopicGain,
    "ErrorFeedbackGain": syn.ErrorFeedbackGain,
}

R = TypeVar("R")


def default_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/uvpilot/synthesis``, else ``~/.cache/uvpilot/synthesis``.

    Read from the environment at each call, so a process (or a test) that sets
    ``XDG_CACHE_HOME`` gets its own directory. A relative ``XDG_CACHE_HOME`` is
    ignored, as the XDG Base Directory specification says.
    """
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "uvpilot" / "synthesis"


def _feed(h: "hashlib._Hash", value: Any) -> None:
    """Feed a canonical, type-tagged encoding of ``value`` to the hash."""
    if value is None:
        h.update(b"N")
    elif isinstance(value, bool):
        h.update(b"b1" if value else b"b0")
    elif isinstance(value, (int, np.integer)):
        h.update(b"i" + str(int(value)).encode() + b";")
    elif isinstance(value, (float, np.floating)):
        h.update(b"f" + float(value).hex().encode() + b";")  # exact, unlike repr rounding
    elif isinstance(value, str):
        data = value.encode()
        h.update(b"s" + str(len(data)).encode() + b":" + data)
    elif isinstance(value, np.ndarray):
        arr = np.ascontiguousarray(value, dtype=float)
        h.update(b"a" + repr(arr.shape).encode() + b":")
        h.update(arr.tobytes())
    elif isinstance(value, (list, tuple)):
        h.update(b"l" + str(len(value)).encode() + b"[")
        for item in value:
            _feed(h, item)
        h.update(b"]")
    elif isinstance(value, dict):
        h.update(b"d" + str(len(value)).encode() + b"{")
        for k in sorted(value):
            _feed(h, str(k))
            _feed(h, value[k])
        h.update(b"}")
    else:
        raise TypeError(f"cannot hash a {type(value).__name__} into a synthesis cache key")


def cache_key(payload: dict[str, Any]) -> str:
    """SHA-256 (hex) of ``payload`` and the synthesis version."""
    h = hashlib.sha256()
    _feed(h, {"version": syn.SYNTHESIS_VERSION, "payload": payload})
    return h.hexdigest()


def _json_safe(value: Any) -> Any:
    """Metadata with inf/nan spelled as strings, so the json is standard."""
    if isinstance(value, float) and not math.isfinite(value):
        return {"float": repr(value)}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    return value


def _json_restore(value: Any) -> Any:
    if isinstance(value, dict) and set(value) == {"float"}:
        return float(value["float"])
    if isinstance(value, list):
        return [_json_restore(v) for v in value]
    if isinstance(value, dict):
        return {k: _json_restore(v) for k, v in value.items()}
    return value


class SynthesisCache:
    """Synthesis results stored under ``directory``, keyed by :func:`cache_key`.

    Parameters
    ----------
    directory:
        Where entries live; None: :func:`default_cache_dir` (resolved now).
        Created on the first write.

    Attributes
    ----------
    solves, hits:
        How many requests this instance solved and how many it loaded.
    """

    def __init__(self, directory: str | os.PathLike[str] | None = None) -> None:
        self.directory = Path(directory) if directory is not None else default_cache_dir()
        self.solves = 0
        self.hits = 0

    # ---------------------------------------------------------------- typed entry points

    def tracking(self, problem: syn.TrackingProblem) -> syn.TrackingGain:
        """:func:`synthesize_tracking`, cached."""
        return self._get_or_solve(problem.cache_payload(), lambda: syn.synthesize_tracking(problem))

    def polytopic(self, problem: syn.PolytopicProblem) -> syn.PolytopicGain:
        """:func:`synthesize_polytopic`, cached."""
        return self._get_or_solve(problem.cache_payload(), lambda: syn.synthesize_polytopic(problem))

    def error_feedback(self, A: Any, B: Any, *, decay_rate_per_s: float = 0.1,
                       solver: str | None = None) -> syn.ErrorFeedbackGain:
        """:func:`error_feedback_gain`, cached."""
        payload = {"kind": "error_feedback", "A": np.asarray(A, dtype=float), "B": np.asarray(B, dtype=float),
                   "decay_rate_per_s": float(decay_rate_per_s), "solver": solver}
        return self._get_or_solve(
            payload, lambda: syn.error_feedback_gain(A, B, decay_rate_per_s=decay_rate_per_s, solver=solver))

    # ---------------------------------------------------------------- storage

    def paths(self, key: str) -> tuple[Path, Path]:
        """The npz and json files of an entry."""
        return self.directory / f"{key}.npz", self.directory / f"{key}.json"

    def load(self, key: str) -> Any | None:
        """The stored result for ``key``, or None when absent or unreadable."""
        npz_path, json_path = self.paths(key)
        try:
            meta = json.loads(json_path.read_text(encoding="utf-8"))
            data = npz_path.read_bytes()
            if not isinstance(meta, dict) or meta.get("key") != key:
                return None
            if meta.get("version") != syn.SYNTHESIS_VERSION:
                return None
            if hashlib.sha256(data).hexdigest() != meta.get("npz_sha256"):
                return None
            cls = _RESULT_TYPES.get(meta.get("result", {}).get("type", ""))
            if cls is None:
                return None
            with np.load(io.BytesIO(data), allow_pickle=False) as npz:
                arrays = {name: npz[name] for name in npz.files}
            return cls.from_stored(arrays, _json_restore(meta["result"]))
        except (OSError, ValueError, KeyError, TypeError, zipfile.BadZipFile, json.JSONDecodeError):
            return None  # absent or corrupt: the caller solves again and replaces it

    def store(self, key: str, result: Any) -> None:
        """Write ``result`` atomically (tmp file + rename, json last)."""
        self.directory.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, **result.as_arrays())
        data = buf.getvalue()
        meta = {"key": key, "version": syn.SYNTHESIS_VERSION, "npz_sha256": hashlib.sha256(data).hexdigest(),
                "result": _json_safe(result.metadata())}
        npz_path, json_path = self.paths(key)
        self._atomic_write(npz_path, data)
        self._atomic_write(json_path, json.dumps(meta, indent=1, sort_keys=True).encode("utf-8"))

    def _atomic_write(self, path: Path, data: bytes) -> None:
        fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=self.directory)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    def _get_or_solve(self, payload: dict[str, Any], solve: Callable[[], R]) -> R:
        key = cache_key(payload)
        found = self.load(key)
        if found is not None:
            self.hits += 1
            return found  # type: ignore[no-any-return]
        if os.environ.get(CACHED_ONLY_ENV) == "1":
            raise DesignNotCached(str(payload.get("kind", "LMI")), key, self.directory)
        result = solve()
        self.solves += 1
        self.store(key, result)
        return result
