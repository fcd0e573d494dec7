"""Parameter files as ground stations write them: MAVProxy's ``NAME VALUE`` and QGroundControl's table.

- MAVProxy / ArduPilot (``param save``): one ``NAME VALUE`` a line (a comma may stand for the
  space), ``#`` starts a comment.
- QGroundControl (``.params``): ``#`` comment lines, then tab-separated
  ``sysid compid name value type`` with ``type`` a MAV_PARAM_TYPE number (9 REAL32, 6 INT32).

:func:`read_param_file` detects which (a line of five fields whose first two are whole numbers is
QGC's) and returns the values by name, in file order; a line that is neither, a value that is no
finite number, a name over 16 characters or given twice is a
:class:`uvpilot.errors.MissionError` ``FILE:LINE: ...``. The writers return the text; they do no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from uvpilot.errors import MissionError
from uvpilot.loading.files import read_text

__all__ = ["PARAM_FILE_FORMATS", "read_param_file", "parse_param_text", "mavproxy_text", "qgc_text",
           "format_value"]

PARAM_FILE_FORMATS = ("mavproxy", "qgc")
_NAME_MAX = 16


def format_value(value: float, is_int: bool) -> str:
    """The shortest text that reads back to the same float32 (what travelled), or the integer."""
    if is_int:
        return str(int(value))
    return np.format_float_positional(np.float32(value), trim="-")


def mavproxy_text(values: Mapping[str, float], ints: frozenset[str] = frozenset()) -> str:
    """``NAME VALUE`` lines, sorted by name as MAVProxy saves them."""
    return "".join(f"{n:<16} {format_value(v, n in ints)}\n" for n, v in sorted(values.items()))


def qgc_text(values: Mapping[str, float], types: Mapping[str, int], system_id: int, component_id: int) -> str:
    """QGroundControl's tab-separated table, in the order given."""
    head = (f"# Onboard parameters for Vehicle {system_id}\n#\n"
            "# Stack: uvpilot\n#\n# Vehicle-Id Component-Id Name Value Type\n")
    rows = [f"{system_id}\t{component_id}\t{n}\t{format_value(v, types[n] == 6)}\t{types[n]}\n"
            for n, v in values.items()]
    return head + "".join(rows)


def _number(text: str, path: str, line: int) -> float:
    try:
        v = float(text)
    except ValueError:
        raise MissionError(f"expected a number, got {text[:40]!r}", file=path, line=line) from None
    if not math.isfinite(v):
        raise MissionError(f"expected a finite number, got {text[:40]!r}", file=path, line=line)
    return v


def parse_param_text(text: str, path: str) -> tuple[str, dict[str, float]]:
    """(format, values by name) of a parameter file's text (see the module docstring)."""
    rows: list[tuple[int, list[str]]] = []
    for i, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if line:
            rows.append((i, line.replace(",", " ").split() if "\t" not in line else line.split("\t")))
    qgc = any(len(f) == 5 and f[0].strip().isdigit() and f[1].strip().isdigit() for _, f in rows)
    fmt = "qgc" if qgc else "mavproxy"
    values: dict[str, float] = {}
    for i, fields in rows:
        fields = [f.strip() for f in fields]
        if qgc:
            if len(fields) != 5:
                raise MissionError(f"expected sysid, compid, name, value, type (tab-separated), got "
                                   f"{len(fields)} fields", file=path, line=i)
            name, value_text = fields[2], fields[3]
            if not fields[4].isdigit():
                raise MissionError(f"expected a MAV_PARAM_TYPE number, got {fields[4][:20]!r}", file=path, line=i)
        else:
            if len(fields) != 2:
                raise MissionError(f"expected NAME VALUE, got {len(fields)} fields", file=path, line=i)
            name, value_text = fields
        if not name or len(name) > _NAME_MAX:
            raise MissionError(f"expected a parameter name of 1 to {_NAME_MAX} characters, got {name[:40]!r}",
                               file=path, line=i)
        if name in values:
            raise MissionError(f"parameter {name} is given twice", file=path, line=i)
        values[name] = _number(value_text, path, i)
    return fmt, values


def read_param_file(path: str | Path) -> tuple[str, dict[str, float]]:
    """(format, values by name) of a MAVProxy or QGC parameter file."""
    return parse_param_text(read_text(path), str(path))
