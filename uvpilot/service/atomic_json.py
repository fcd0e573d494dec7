"""Write a JSON document so that a power cut leaves the old file or the new one, never half of either."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

__all__ = ["write_json_atomically"]


def write_json_atomically(path: Path, doc: Any, **dump_kwargs: Any) -> None:
    """``doc`` as JSON at ``path``: written to a temporary file beside it, flushed to the disk, renamed over
    ``path``, and the directory's entry flushed too (``dump_kwargs`` go to :func:`json.dump`)."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w") as fh:
        json.dump(doc, fh, **dump_kwargs)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    dir_fd = os.open(path.parent, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
