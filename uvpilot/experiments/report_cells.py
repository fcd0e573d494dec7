"""How a thesis-report value is shown in a table cell (the text report, the Markdown, and the verdicts read it)."""

from __future__ import annotations

import math
from typing import Any

__all__ = ["cell_text"]


def cell_text(v: Any) -> str:
    """A report value as its table cell: "-" where the thesis states no number, floats to 4 digits."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.4g}"
    return str(v)
