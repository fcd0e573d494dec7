"""``QGC WPL 110`` waypoint files (MAVProxy ``wp save``, Mission Planner, QGC) <-> uvpilot Mission.

The format (mavlink.io, "File Formats", mission plain-text file): a header line
``QGC WPL 110``, then one mission item per line, 12 tab-separated fields::

    INDEX  CURRENT  COORD_FRAME  COMMAND  P1  P2  P3  P4  X/LAT  Y/LON  Z  AUTOCONTINUE

- Row INDEX is mission item seq INDEX: MAVProxy's ``wp load`` sends every row,
  row 0 included, and ``wp save`` writes every item it downloaded. What row 0
  means is the vehicle's mission convention (the configuration's
  ``gcs.mode_encoding``, :attr:`.items.ImportDefaults.home_item`; see
  :mod:`uvpilot.mavlink.mission_items`), so ``uvpilot mission validate``, the
  daemon and the file agree on what is flown:

  - ArduPilot's (``ardupilot``, the default): row 0 is the home position, as
    Mission Planner, QGC and MAVProxy write it for ArduPilot: its X/LAT, Y/LON, Z are the
    home latitude, longitude and altitude (AMSL, m), its command
    MAV_CMD_NAV_WAYPOINT (16) or 0 (Mission Planner's; pymavlink reads it as 16),
    its frame MAV_FRAME_GLOBAL (0) or its _INT form (5), the altitude being above
    sea level. It is not flown; rows 1.. are the mission.
  - PX4's (``px4``): there is no home row; rows 0.. are the mission. The
    Mission's home (its NED origin) is then the first waypoint's position at
    altitude 0, or 0, 0, 0 for a local mission.
- The mission rows become the Mission by :func:`uvpilot.mission_formats.items.build_mission`
  (the rules are there); the item number in errors is INDEX.
- INDEX must count 0, 1, 2, ... in order; CURRENT and AUTOCONTINUE are 0 or 1.
  The file names no vehicle, so a waypoint's Z must be 0.
- Reading is as liberal as pymavlink's loader about layout: fields may be
  separated by any whitespace, blank lines and ``#`` comment lines (MAVProxy
  writes comments) are skipped.

Errors name the file, the 1-based line and the column, e.g.
``survey.waypoints:4: X/LAT: expected a latitude in [-90, 90] deg, got nan``.

What is written is the layout of MAVProxy's ``wp save``: the header, then per
item ``%u`` for the integer fields and ``%f`` for the floats, separated by tabs,
with two differences so a file holds a mission exactly: latitudes and
longitudes are written with 7 decimals (``%f`` has 6, 11 cm; MISSION_ITEM_INT
carries 1e-7 deg), and a float32 parameter that ``%f`` would round is written
with the shortest digits that give the same float32. The rows are the items
``uvpilot mission upload`` sends for the convention (``home_item``): with a home
row 0 (CURRENT 1, MAV_FRAME_GLOBAL) or without. Yaw is written 0 (some tools
cannot read ``nan``).

A coordinate is written so that the two ways ground stations turn it into
MISSION_ITEM_INT's degE7 agree: rounded (uvpilot, QGC) and truncated (MAVProxy's
``int(lat * 1e7)``). ``%.7f`` is kept where its float truncates to the same
integer; where it would not (``47.3977419 * 1e7`` is 473977418.99999994), the
coordinate is written a quarter unit further from zero with 9 decimals
(``47.397741925``), which both ways read as the intended integer. MAVProxy's own
``wp save`` writes ``%f``: a file it saves holds positions to 1e-6 deg (11 cm).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import shipped
from uvpilot.errors import MissionError
from uvpilot.mission import Mission
from uvpilot.loading.files import read_mission_text
from uvpilot.mavlink.mission_items import home_position_item
from uvpilot.mission_formats.items import (
    CMD_LOITER_TIME, CMD_WAYPOINT, FileItem, ImportDefaults, build_mission, command_name,
    export_items, has_global_positions, import_defaults, read_home,
)
from uvpilot.models.signals import to_f32

__all__ = ["WPL_HEADER", "WPL_COLUMNS", "is_wpl_text", "parse_wpl", "load_wpl", "dump_wpl", "write_wpl"]

WPL_HEADER = "QGC WPL 110"
WPL_COLUMNS = ("INDEX", "CURRENT", "COORD_FRAME", "COMMAND", "P1", "P2", "P3", "P4", "X/LAT", "Y/LON", "Z",
               "AUTOCONTINUE")
_INT_COLUMNS = (0, 1, 2, 3, 11)
_FIELDS = {"command": "COMMAND", "frame": "COORD_FRAME", "p1": "P1", "p2": "P2", "p3": "P3", "p4": "P4",
           "x": "X/LAT", "y": "Y/LON", "z": "Z", "autocontinue": "AUTOCONTINUE"}
_MP_HOME_COMMAND = 0  # Mission Planner writes home with command 0
#: the frames of a home row: MAV_FRAME_GLOBAL (Mission Planner, QGC, MAVProxy) and the _INT form a download gives
_HOME_FRAMES = (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT)


def is_wpl_text(text: str) -> bool:
    """True when the first line starts ``QGC WPL`` (any version: the reader names a wrong one)."""
    return text.lstrip("\ufeff").startswith("QGC WPL")


def _row(line: str, lineno: int, source: str) -> tuple[list[int], list[float]]:
    cols = line.split()
    if len(cols) != len(WPL_COLUMNS):
        raise MissionError(f"expected {len(WPL_COLUMNS)} tab-separated fields ({' '.join(WPL_COLUMNS)}), "
                           f"got {len(cols)}", file=source, line=lineno)
    ints: list[int] = []
    floats: list[float] = []
    for k, (name, text) in enumerate(zip(WPL_COLUMNS, cols)):
        if k in _INT_COLUMNS:
            try:
                ints.append(int(text))
            except ValueError:
                raise MissionError(f"expected an integer, got {text!r}", file=source, line=lineno,
                                   field=name) from None
        else:
            try:
                floats.append(float(text))
            except ValueError:
                raise MissionError(f"expected a number, got {text!r}", file=source, line=lineno,
                                   field=name) from None
    for k, name in ((1, "CURRENT"), (4, "AUTOCONTINUE")):
        if ints[k] not in (0, 1):
            raise MissionError(f"expected 0 or 1, got {ints[k]}", file=source, line=lineno, field=name)
    return ints, floats


def parse_wpl(text: str, source: str, *, defaults: ImportDefaults | None = None) -> Mission:
    """The Mission in ``QGC WPL 110`` ``text``; ``source`` names it in errors.

    ``defaults`` supplies what the file does not hold (vessel, default speed,
    guidance, control) and the mission convention that says whether row 0 is
    home (``home_item``); None: :func:`import_defaults` of the default config.

    Raises
    ------
    MissionError
        With the file, the line and the column.
    """
    d = defaults or import_defaults()
    lines = text.lstrip("\ufeff").splitlines()
    header = lines[0].strip() if lines else ""
    if header != WPL_HEADER:
        what = "unsupported waypoint file version" if header.startswith("QGC WPL") else "not a waypoint file"
        raise MissionError(f"{what}: expected the header line {WPL_HEADER!r}, got {header!r}", file=source, line=1)
    items: list[FileItem] = []
    home: tuple[float, float, float, int] | None = None
    for lineno, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        (index, _current, frame, command, autocontinue), (p1, p2, p3, p4, x, y, z) = _row(line, lineno, source)
        expected = len(items) + (home is not None)
        if index != expected:
            raise MissionError(f"expected index {expected} (items are numbered 0, 1, 2, ... in order), "
                               f"got {index}", file=source, line=lineno, field="INDEX")
        if index == 0 and d.home_item:
            _check_home_row(source, lineno, command, frame, d)
            home = (x, y, z, lineno)
            continue
        items.append(FileItem(index=index, command=command, frame=frame, params=(p1, p2, p3, p4, x, y, z),
                              autocontinue=bool(autocontinue), fields=_FIELDS, line=lineno))
    if d.home_item and (home is None or not items):
        raise MissionError(f"expected item 0 (home) and at least one waypoint after the header, got "
                           f"{'no items' if home is None else 'home only'}", file=source)
    if not items:
        raise MissionError("expected at least one mission item after the header, got none", file=source)
    is_global = has_global_positions(items)
    if home is None:  # PX4's convention: the NED origin is the first waypoint
        first = next((it for it in items if it.command in (CMD_WAYPOINT, CMD_LOITER_TIME)), None)
        if first is None or not is_global:
            return build_mission(items, None, source=source, defaults=d, boat=False)
        home = (first.params[4], first.params[5], 0.0, first.line or 0)
    lat, lon, alt, home_line = home
    origin = read_home(source, lat, lon, alt, field_lat="X/LAT", field_lon="Y/LON", field_alt="Z",
                       line=int(home_line), is_global=is_global)
    return build_mission(items, origin, source=source, defaults=d, boat=False)


def _check_home_row(source: str, lineno: int, command: int, frame: int, defaults: ImportDefaults) -> None:
    """Row 0 in ArduPilot's convention: a NAV_WAYPOINT (or Mission Planner's 0) in a global frame."""
    config = shipped.shipped_name(defaults.source) or defaults.source
    convention = f"item 0 is home (ArduPilot's convention: gcs.mode_encoding ardupilot in {config})"
    if command not in (CMD_WAYPOINT, _MP_HOME_COMMAND):
        raise MissionError(f"{convention}; expected command 16 (MAV_CMD_NAV_WAYPOINT) or 0, got {command} "
                           f"({command_name(command)}); a file saved from a vehicle with PX4's convention has "
                           f"no home row: read it with a --config whose gcs.mode_encoding is px4",
                           file=source, line=lineno, field="COMMAND")
    if frame not in _HOME_FRAMES:
        raise MissionError(f"{convention}, a position with its altitude above sea level; expected frame 0 "
                           f"(MAV_FRAME_GLOBAL) or 5 (its _INT form), got {frame}", file=source, line=lineno,
                           field="COORD_FRAME")


def load_wpl(path: str | Path, *, defaults: ImportDefaults | None = None) -> Mission:
    """Read a ``QGC WPL 110`` file (see :func:`parse_wpl`)."""
    return parse_wpl(read_mission_text(path), str(path), defaults=defaults)


def _f32_text(v: float) -> str:
    """``%f`` of a float32 value, or its shortest exact digits when ``%f`` would change it."""
    s = "%f" % v
    if to_f32(float(s)) == to_f32(v):
        return s
    return np.format_float_positional(np.float32(v), unique=True, trim="0")


def _deg_text(deg: float) -> str:
    """A degE7 coordinate that rounds and truncates back to the same integer (module docstring)."""
    n = int(round(deg * 1e7))
    s = "%.7f" % (n / 1e7)
    if int(float(s) * 1e7) == n:
        return s
    return "%.9f" % ((n + math.copysign(0.25, n)) / 1e7)


def _line(index: int, current: int, frame: int, command: int, params: tuple[float, float, float, float],
          x: str, y: str, z: float, autocontinue: bool) -> str:
    fields = [str(index), str(current), str(frame), str(command), *(_f32_text(p) for p in params), x, y,
              _f32_text(z), "1" if autocontinue else "0"]
    return "\t".join(fields)


def dump_wpl(mission: Mission, *, home_item: bool = True) -> str:
    """The ``QGC WPL 110`` text of ``mission`` (layout in the module docstring).

    ``home_item``: ArduPilot's convention (row 0 is home), else PX4's (no home row).
    """
    out = [WPL_HEADER]
    if home_item:
        h = home_position_item(mission.home.lat_deg, mission.home.lon_deg, mission.home.alt_m)
        out.append(_line(0, 1, mavlink2.MAV_FRAME_GLOBAL, h.command, (h.param1, h.param2, h.param3, h.param4),
                         _deg_text(h.x / 1e7), _deg_text(h.y / 1e7), h.z, True))
    for k, it in enumerate(export_items(mission), start=len(out) - 1):
        yaw = 0.0 if math.isnan(it.param4) else it.param4
        if it.command in (CMD_WAYPOINT, CMD_LOITER_TIME) and mission.frame == "global":
            x, y = _deg_text(it.x), _deg_text(it.y)
        else:
            x, y = "%f" % it.x, "%f" % it.y
        out.append(_line(k, 1 if k == 0 else 0, it.frame, it.command, (it.param1, it.param2, it.param3, yaw), x, y,
                         it.z, it.autocontinue))
    return "\n".join(out) + "\n"


def write_wpl(mission: Mission, path: str | Path, *, home_item: bool = True) -> None:
    """Write ``mission`` as a ``QGC WPL 110`` file (``home_item``: as :func:`dump_wpl`)."""
    Path(path).write_text(dump_wpl(mission, home_item=home_item), encoding="utf-8")
