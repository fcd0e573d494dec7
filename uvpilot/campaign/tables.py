"""A campaign's rows and per-law summary written as Parquet (pyarrow) or CSV, each file replaced whole."""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["write_rows"]


def _replace(path: Path, write: Any) -> Path:
    tmp = path.with_name(path.name + ".tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _csv_value(v: Any) -> Any:
    if isinstance(v, float) and math.isnan(v):
        return ""
    return v


def write_rows(rows: Sequence[dict[str, Any]], columns: Sequence[str], path_stem: Path, *, as_csv: bool) -> Path:
    """``rows`` (``columns`` in order) to ``path_stem`` + ``.csv`` or ``.parquet``; returns the file."""
    if as_csv:
        def write(p: Path) -> None:
            with p.open("w", newline="", encoding="utf-8") as f:
                w = csv.writer(f)
                w.writerow(columns)
                for r in rows:
                    w.writerow([_csv_value(r[c]) for c in columns])

        return _replace(path_stem.with_suffix(".csv"), write)

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({c: [r[c] for r in rows] for c in columns})
    return _replace(path_stem.with_suffix(".parquet"), lambda p: pq.write_table(table, p))
