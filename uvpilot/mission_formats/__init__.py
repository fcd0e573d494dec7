"""Mission files other tools write: QGroundControl ``.plan`` and ``QGC WPL 110``, and YAML output.

- :mod:`.qgc_plan`: QGC plan JSON <-> Mission;
- :mod:`.wpl`: ``QGC WPL 110`` text (MAVProxy, Mission Planner) <-> Mission;
- :mod:`.items`: the shared rules that turn mission items into a Mission;
- :mod:`.yaml_writer`: Mission -> uvpilot YAML;
- :mod:`.calm_world`: the calm-water sim world for a file that has none.

Which reader a file gets (:func:`detect_format`): a ``.plan`` suffix -> plan;
a first line starting ``QGC WPL``, or a ``.waypoints`` suffix -> WPL; anything
else -> YAML. A written file's format comes from its suffix
(:func:`format_of_suffix`) unless given.

A .plan or WPL file holds no vessel, path kind, guidance, control or sim
world; a mission read from one takes the vessel, default speed, guidance
(with its path kind) and control of a service configuration
(:data:`.items.DEFAULT_CONFIG` unless another is given): the values the daemon
flies the same items with when a ground station uploads them. The
configuration's mission convention (``gcs.mode_encoding``: ardupilot keeps home
as item 0, px4 has no home item) says whether a WPL file's row 0 is home, when
read (:attr:`ImportDefaults.home_item`) and when written (``home_item``).
A .plan holds its home apart from its items (``plannedHomePosition``), so it
reads and writes the same in both conventions.
"""

from __future__ import annotations

from pathlib import Path

from uvpilot.mission import Mission
from uvpilot.mission_formats.items import DEFAULT_CONFIG, ImportDefaults, import_defaults
from uvpilot.mission_formats.qgc_plan import dump_plan, parse_plan
from uvpilot.mission_formats.wpl import dump_wpl, is_wpl_text, parse_wpl
from uvpilot.mission_formats.yaml_writer import dump_yaml

__all__ = [
    "FORMATS", "SUFFIX_FORMATS", "DEFAULT_CONFIG", "ImportDefaults", "import_defaults",
    "format_of_suffix", "detect_format", "parse_foreign", "dump_mission", "write_mission",
]

FORMATS = ("yaml", "plan", "wpl")
#: file suffix -> format, for reading (.plan, .waypoints) and for choosing what to write
SUFFIX_FORMATS = {".yaml": "yaml", ".yml": "yaml", ".plan": "plan", ".waypoints": "wpl", ".wpl": "wpl"}


def format_of_suffix(path: str | Path) -> str | None:
    """'yaml' | 'plan' | 'wpl' from the suffix of ``path``, or None for another suffix."""
    return SUFFIX_FORMATS.get(Path(path).suffix.lower())


def detect_format(path: str | Path, text: str) -> str:
    """The reader for a file: '.plan' -> plan; 'QGC WPL' first line or '.waypoints' -> wpl; else yaml."""
    suffix = format_of_suffix(path)
    if suffix == "plan":
        return "plan"
    if is_wpl_text(text) or suffix == "wpl":
        return "wpl"
    return "yaml"


def parse_foreign(text: str, source: str, fmt: str, *, defaults: ImportDefaults | None = None) -> Mission:
    """A Mission from .plan (``fmt`` 'plan') or WPL ('wpl') text; MissionError on any problem."""
    if fmt == "plan":
        return parse_plan(text, source, defaults=defaults)
    if fmt == "wpl":
        return parse_wpl(text, source, defaults=defaults)
    raise ValueError(f"fmt must be 'plan' or 'wpl', got {fmt!r}")


def dump_mission(mission: Mission, fmt: str, *, comment: str | None = None, home_item: bool = True) -> str:
    """``mission`` as text in ``fmt`` ('yaml' | 'plan' | 'wpl'); ``comment`` heads a YAML file.

    ``home_item``: a WPL file's row 0 is home (ArduPilot's convention), else it has no home row.
    """
    if fmt == "yaml":
        return dump_yaml(mission, comment=comment)
    if fmt == "plan":
        return dump_plan(mission)
    if fmt == "wpl":
        return dump_wpl(mission, home_item=home_item)
    raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")


def write_mission(mission: Mission, path: str | Path, fmt: str | None = None, *,
                  comment: str | None = None, home_item: bool = True) -> str:
    """Write ``mission`` to ``path`` in ``fmt`` (default: from the suffix); returns the format written.

    ``home_item`` as :func:`dump_mission`.

    Raises
    ------
    ValueError
        When ``fmt`` is None and the suffix names no format.
    """
    fmt = fmt or format_of_suffix(path)
    if fmt is None:
        raise ValueError(f"cannot tell the format from the suffix of {str(path)!r}; expected one of "
                         f"{', '.join(SUFFIX_FORMATS)} or an explicit format ({', '.join(FORMATS)})")
    Path(path).write_text(dump_mission(mission, fmt, comment=comment, home_item=home_item), encoding="utf-8")
    return fmt
