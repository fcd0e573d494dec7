"""``uvpilot thesis-report``: run the thesis scenarios and set our numbers beside the thesis's.

Each section's scenario runner provides ``report_rows()``: one row per table entry or
claim, ``{section, scenario, metric, controller, thesis, ours}``. The thesis column is a
number where the thesis prints one, otherwise its claim in words. Nothing is tuned to
match: where ours differ, the row says so in ``ours`` and the README explains why.
"""

from __future__ import annotations

import importlib
import json
import math
from types import MappingProxyType
from typing import Any, Iterable, Mapping, TextIO

__all__ = ["SECTIONS", "collect_rows", "print_rows"]

#: section -> module with report_rows()
SECTIONS: Mapping[str, str] = MappingProxyType({
    "3.2": "uvpilot.experiments.sf_scenario",
    "4.1": "uvpilot.experiments.quad_fuzzy_scenario",
    "4.2": "uvpilot.experiments.quad_aftc_scenario",
    "4.3": "uvpilot.experiments.aftc_scenario",
    "4.4": "uvpilot.experiments.lpv_scenario",
    "4.4.5": "uvpilot.experiments.quad_lpv_scenario",
})
COLUMNS = ("section", "scenario", "metric", "controller", "thesis", "ours")


def collect_rows(sections: Iterable[str]) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = []
    for sec in sections:
        if sec not in SECTIONS:
            raise ValueError(f"unknown section {sec!r}; known: {', '.join(SECTIONS)}")
        module = importlib.import_module(SECTIONS[sec])
        for row in module.report_rows():
            missing = [c for c in COLUMNS if c not in row]
            if missing:
                raise ValueError(f"section {sec} produced a row without {missing}: {row}")
            rows.append({c: row[c] for c in COLUMNS})
    return rows


def _cell(v: Any) -> str:
    if v is None:
        return "-"  # the thesis states no number
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)


def print_rows(rows: list[dict[str, Any]], out: TextIO, *, as_json: bool) -> None:
    if as_json:
        for r in rows:
            out.write(json.dumps(r, default=str) + "\n")
        return
    cells = [[_cell(r[c]) for c in COLUMNS] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) if cells else len(c) for i, c in enumerate(COLUMNS)]
    out.write("  ".join(c.ljust(w) for c, w in zip(COLUMNS, widths)).rstrip() + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for row in cells:
        out.write("  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() + "\n")
