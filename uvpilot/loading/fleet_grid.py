"""A fleet file's ``grid:`` entry: many vehicles flying one mission, each from its own place on a grid.

One entry of a fleet's ``vehicles:`` list may be a grid instead of one vehicle::

    vehicles:
      - grid:
          name: boat              # the vehicles are boat-0001 ... boat-1000 (as many digits as the count has)
          count: 1000
          columns: 40             # optional: the grid's width (default: the square's, ceil(sqrt(count)))
          spacing_m: 80           # between neighbours, north and east; or {north_m: 80, east_m: 60}
          system_ids_from: 1      # optional: consecutive system ids from this one (all must be <= 255)
          mission: fleet/square.yaml   # a mission file (relative to the fleet file) or inline, frame local

Vehicle ``i`` (0-based, row ``i // columns``, column ``i % columns``) flies the mission moved north by
``row * spacing north`` and east by ``column * spacing east`` (:meth:`uvpilot.mission.Mission.moved`):
its waypoints and its sim start, so a return to launch goes back to its own start. Its sim's seed is
the mission's plus ``i``, so no two vehicles draw the same noise. The mission is read once.

This module reads the entry's own keys (:func:`read_grid`) and says where each vehicle goes
(:func:`grid_places`); :mod:`uvpilot.loading.fleet` reads the mission and builds the vehicles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from uvpilot.yaml_source import Section, YamlMap

__all__ = ["GRID_KEYS", "GridSpec", "GridPlace", "read_grid", "grid_places"]

GRID_KEYS = ("name", "count", "columns", "spacing_m", "system_ids_from", "mission")
#: MAVLink's system ids are 1..255
_MAX_SYSTEM_ID = 255


@dataclass(frozen=True)
class GridSpec:
    """A grid entry's keys: ``name`` is the prefix of its vehicles' names; ``first_system_id`` None: no ids."""

    name: str
    count: int
    columns: int
    spacing_north_m: float
    spacing_east_m: float
    first_system_id: int | None = None


@dataclass(frozen=True)
class GridPlace:
    """Vehicle ``index`` of a grid: its name, its system id (or None) and its offset from the mission's place."""

    index: int
    name: str
    system_id: int | None
    north_m: float
    east_m: float


def read_grid(sec: Section) -> GridSpec:
    """The entry's keys but ``mission``; errors at the key's line (MissionError)."""
    name = sec.string("name")
    count = sec.integer("count", ge=1)
    columns = sec.integer("columns", math.isqrt(count - 1) + 1, ge=1)
    spacing = sec.item("spacing_m")
    if isinstance(spacing.value, YamlMap):
        both = spacing.section(("north_m", "east_m"))
        north, east = both.number("north_m", gt=0), both.number("east_m", gt=0)
    else:
        north = east = spacing.number(gt=0)
    first = None
    if sec.has("system_ids_from"):
        if count > _MAX_SYSTEM_ID:
            sec.fail_key("system_ids_from", f"a grid of {count} vehicles cannot have system ids (MAVLink's are "
                                            f"1..{_MAX_SYSTEM_ID}); leave the key out to fly it in one process")
        first = sec.integer("system_ids_from", ge=1, le=_MAX_SYSTEM_ID + 1 - count)
    return GridSpec(name=name, count=count, columns=columns, spacing_north_m=north, spacing_east_m=east,
                    first_system_id=first)


def grid_places(spec: GridSpec) -> list[GridPlace]:
    """Each vehicle of the grid, row by row from the mission's own place (row 0, column 0)."""
    width = len(str(spec.count))
    return [GridPlace(index=i, name=f"{spec.name}-{i + 1:0{width}d}",
                      system_id=None if spec.first_system_id is None else spec.first_system_id + i,
                      north_m=(i // spec.columns) * spec.spacing_north_m,
                      east_m=(i % spec.columns) * spec.spacing_east_m)
            for i in range(spec.count)]
