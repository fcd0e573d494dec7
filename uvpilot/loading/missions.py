"""Mission files -> :class:`uvpilot.mission.Mission`: YAML (the vehicle kind reads its own part),
QGroundControl ``.plan`` and ``QGC WPL 110`` files.

A load either returns a complete Mission or raises :class:`uvpilot.errors.MissionError`
naming the file, the 1-based line, the dotted field and what was expected (the schema is
in :mod:`uvpilot.mission`).
"""

from __future__ import annotations

from pathlib import Path

from uvpilot.errors import MissionError
from uvpilot.loading.files import read_mission_text
from uvpilot.loading.kinds import read_vehicle
from uvpilot.mission import MISSION_KEYS, Mission
from uvpilot.mission_formats import detect_format, import_defaults, parse_foreign
from uvpilot.yaml_source import Item, YamlMap, describe, load_yaml

__all__ = ["load_mission", "parse_mission", "mission_from_item", "read_mission_text"]


def mission_from_item(item: Item, base_dir: Path | None) -> Mission:
    """The mission in one YAML mapping: a whole file, or a fleet member's inline ``mission:``.

    Errors name the mapping's own dotted path (``vehicles[1].mission.speed_mps``).
    """
    if not isinstance(item.value, YamlMap):
        if not item.path:
            item.fail(f"expected a mapping of keys at the top level, got {describe(item.value)}")
        item.fail(f"expected a mission (a mapping with vehicle, waypoints, ...), got {describe(item.value)}")
    if "vehicles" in item.value and "vehicle" not in item.value:
        line = item.value.key_lines.get("vehicles", item.line)
        raise MissionError("this is a fleet file (a list of vehicles, each with its mission), not one mission: "
                           "uvpilot sim and uvpilot sitl --world fly it", file=item.source, line=line,
                           field="vehicles")
    root = item.section(MISSION_KEYS)
    return read_vehicle(root).read_mission(root, item.source, base_dir)


def parse_mission(text: str, source: str, *, base_dir: str | Path | None = None) -> Mission:
    """Parse a mission from YAML text.

    Parameters
    ----------
    text:
        The YAML.
    source:
        Name used in error messages and kept in ``Mission.source``.
    base_dir:
        Directory that a relative vessel path is taken from; default: the
        directory of ``source`` when that is a file, else the working directory.

    Raises
    ------
    MissionError
        Anything wrong, with file, line and field.
    """
    if base_dir is None and Path(source).is_file():
        base_dir = Path(source).parent
    value = load_yaml(text, source)
    return mission_from_item(Item(value, getattr(value, "line", 1), "", source, MissionError),
                             None if base_dir is None else Path(base_dir))


def load_mission(path: str | Path, *, config: str | Path | None = None) -> Mission:
    """Read and validate a mission file: YAML, a QGroundControl ``.plan`` or a ``QGC WPL 110`` file.

    The format comes from the file (:func:`uvpilot.mission_formats.detect_format`:
    ``.plan`` suffix, a ``QGC WPL`` first line or ``.waypoints`` suffix, else
    YAML). A .plan or WPL mission flies with the vessel, default speed,
    guidance and control of the service configuration ``config`` (default the
    shipped ``config/usv-sitl.yaml``), as the daemon flies the same items uploaded by a
    ground station; ``config`` is not read for YAML.

    Raises
    ------
    MissionError
        Anything wrong, with file, line (or JSON path) and field.
    """
    source = str(path)
    text = read_mission_text(path)
    fmt = detect_format(source, text)
    if fmt == "yaml":
        return parse_mission(text, source)
    return parse_foreign(text, source, fmt, defaults=import_defaults(config))
