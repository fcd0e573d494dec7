"""A campaign's rows summarised per control law (pure: rows in, rows out)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

__all__ = ["SUMMARY_COLUMNS", "summarise_laws", "format_summary"]

#: the per-law table's columns
SUMMARY_COLUMNS = ("law", "cases", "errors", "survived", "completed", "xtrack_rms_median_m", "xtrack_rms_p90_m",
                   "xtrack_max_m", "saturated_mean_s", "rate_limited_mean_s", "fault_estimate_rms_median",
                   "detected", "time_to_detect_median_s")


def _finite(rows: Sequence[dict[str, Any]], key: str) -> np.ndarray:
    x = np.array([float(r[key]) for r in rows], dtype=float)
    return x[np.isfinite(x)]


def _stat(x: np.ndarray, fn: Any) -> float:
    return float(fn(x)) if x.size else math.nan


def summarise_laws(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per law, in the order the laws first appear.

    ``survived``, ``completed`` and ``detected`` are fractions of the cases that ran (error
    rows left out, counted in ``errors``); the cross-track, saturation and estimate figures are
    over the cases where they are defined; ``detected`` is over the faulty cases of a law with
    detection flags (NaN: it has none).
    """
    out = []
    for law in dict.fromkeys(r["law"] for r in rows):
        mine = [r for r in rows if r["law"] == law]
        ran = [r for r in mine if not r["error"]]
        n = len(ran)
        faulty = [r for r in ran if r["fault_kind"] != "none"]
        has_flags = any(r["detects"] for r in ran)
        out.append({
            "law": law, "cases": len(mine), "errors": len(mine) - n,
            "survived": sum(bool(r["survived"]) for r in ran) / n if n else math.nan,
            "completed": sum(bool(r["completed"]) for r in ran) / n if n else math.nan,
            "xtrack_rms_median_m": _stat(_finite(ran, "xtrack_rms_m"), np.median),
            "xtrack_rms_p90_m": _stat(_finite(ran, "xtrack_rms_m"), lambda x: np.percentile(x, 90)),
            "xtrack_max_m": _stat(_finite(ran, "xtrack_max_m"), np.max),
            "saturated_mean_s": _stat(_finite(ran, "saturated_s"), np.mean),
            "rate_limited_mean_s": _stat(_finite(ran, "rate_limited_s"), np.mean),
            "fault_estimate_rms_median": _stat(_finite(ran, "fault_estimate_rms"), np.median),
            "detected": (sum(bool(r["detected"]) and not r["false_alarm"] for r in faulty) / len(faulty)
                         if faulty and has_flags else math.nan),
            "time_to_detect_median_s": _stat(_finite(ran, "time_to_detect_s"), np.median),
        })
    return out


def _cell(v: Any) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def format_summary(table: Sequence[dict[str, Any]]) -> str:
    """The per-law table as aligned text, one line per law under a header."""
    cells = [list(SUMMARY_COLUMNS)] + [[_cell(r[c]) for c in SUMMARY_COLUMNS] for r in table]
    widths = [max(len(row[i]) for row in cells) for i in range(len(SUMMARY_COLUMNS))]
    return "\n".join("  ".join(c.rjust(w) if j else c.ljust(w) for j, (c, w) in enumerate(zip(row, widths)))
                     for row in cells)
