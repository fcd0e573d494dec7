"""QGroundControl ``.plan`` files (JSON) <-> uvpilot Mission.

What is read (QGC plan file format, docs.qgroundcontrol.com, "Plan File Format")::

    {"fileType": "Plan", "version": 1, "groundStation": "...",
     "mission": {"version": 2, "firmwareType": <MAV_AUTOPILOT>, "vehicleType": <MAV_TYPE>,
                 "cruiseSpeed": 15, "hoverSpeed": 5, "globalPlanAltitudeMode": 1,
                 "plannedHomePosition": [lat_deg, lon_deg, alt_m_amsl],
                 "items": [{"type": "SimpleItem", "command": 16, "frame": 3,
                            "params": [p1, p2, p3, p4, x, y, z], "autoContinue": true,
                            "doJumpId": 1, "Altitude": 0, "AltitudeMode": 1,
                            "AMSLAltAboveTerrain": null}, ...]},
     "geoFence": {"version": 2, "polygons": [], "circles": []},
     "rallyPoints": {"version": 2, "points": []}}

- ``params`` are MISSION_ITEM param1..4, x, y, z; ``null`` is NaN (QGC writes
  a NaN yaw as null). The items are turned into a Mission by
  :func:`uvpilot.mission_formats.items.build_mission` (the rules are there);
  the item number in errors is the position in ``mission.items`` (0-based).
- ``Altitude``, ``AltitudeMode``, ``AMSLAltAboveTerrain`` are QGC's display
  copies of ``params[6]`` and the frame; ``params`` is what QGC uploads, so it
  is what counts. Other unknown keys are ignored (QGC adds keys over versions).
- ``cruiseSpeed`` / ``hoverSpeed`` are QGC's planning speeds (for its time
  estimates); QGC does not upload them, so the vessel flies its own default
  unless a DO_CHANGE_SPEED item says otherwise. uvpilot does the same: the
  mission speed comes from the items, else from the service configuration.
- ``vehicleType`` 11 (MAV_TYPE_SURFACE_BOAT) lets waypoint altitudes be ignored.
- Geofence polygons/circles and rally points are refused with an error: a
  uvpilot Mission cannot hold them yet, and importing the route without them
  would let the vessel go where the plan forbids (or return where it does not
  say). Remove them from the plan to import its route.
- Complex items (survey, corridor scan, structure scan) are refused: they are
  QGC's own generators, not MAVLink items.

Errors name the file and the JSON path of the offending value, e.g.
``lake.plan: mission.items[2].params[4]: expected a latitude in [-90, 90] deg, got nan``;
a JSON syntax error names the line.

What is written: ``fileType`` Plan, version 1, groundStation ``uvpilot``,
mission version 2 with ``firmwareType`` 0 (MAV_AUTOPILOT_GENERIC) and
``vehicleType`` 11 (MAV_TYPE_SURFACE_BOAT), which is what the uvpilot daemon
announces in its HEARTBEAT, ``cruiseSpeed`` = ``hoverSpeed`` = the mission
speed, the home as ``plannedHomePosition``, the items of
:func:`uvpilot.mission_formats.items.export_items`, and an empty geofence and
rally list. Keys are sorted and indented by 4, as QGC writes them.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, NoReturn

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import MissionError
from uvpilot.mission import Mission
from uvpilot.loading.files import read_mission_text
from uvpilot.mission_formats.items import (
    CMD_LOITER_TIME, CMD_WAYPOINT, FileItem, ImportDefaults, build_mission, export_items, has_global_positions,
    import_defaults, read_home,
)

__all__ = ["PLAN_FILE_TYPE", "PLAN_VERSION", "PLAN_MISSION_VERSION", "parse_plan", "load_plan", "plan_dict",
           "dump_plan", "write_plan"]

PLAN_FILE_TYPE = "Plan"
PLAN_VERSION = 1
PLAN_MISSION_VERSION = 2
_GEOFENCE_VERSION = 2
_RALLY_VERSION = 2
#: QGroundControlQmlGlobal::AltMode: 1 = relative to home (MAV_FRAME_GLOBAL_RELATIVE_ALT)
_ALT_MODE_RELATIVE = 1
_PARAM_NAMES = ("p1", "p2", "p3", "p4", "x", "y", "z")


def _describe(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, dict):
        return "an object"
    if isinstance(v, list):
        return "a list"
    return repr(v)


class _Node:
    """One JSON value and its path (``mission.items[2].params[4]``), with typed readers."""

    def __init__(self, value: Any, path: str, source: str) -> None:
        self.value = value
        self.path = path
        self.source = source

    def fail(self, message: str) -> NoReturn:
        raise MissionError(message, file=self.source, field=self.path or None)

    def child(self, key: str | int) -> "_Node":
        if isinstance(key, int):
            return _Node(self.value[key], f"{self.path}[{key}]", self.source)
        return _Node(self.value.get(key), f"{self.path}.{key}" if self.path else key, self.source)

    def has(self, key: str) -> bool:
        return key in self.value and self.value[key] is not None

    def obj(self) -> "_Node":
        if not isinstance(self.value, dict):
            self.fail(f"expected a JSON object, got {_describe(self.value)}")
        return self

    def key(self, key: str) -> "_Node":
        """A required member."""
        if key not in self.value:
            raise MissionError("missing; expected this key (QGroundControl writes it)", file=self.source,
                               field=f"{self.path}.{key}" if self.path else key)
        return self.child(key)

    def list(self) -> list["_Node"]:
        if not isinstance(self.value, list):
            self.fail(f"expected a list, got {_describe(self.value)}")
        return [self.child(i) for i in range(len(self.value))]

    def number(self, *, null_is_nan: bool = False) -> float:
        v = self.value
        if v is None and null_is_nan:
            return math.nan
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(f"expected a number{' or null' if null_is_nan else ''}, got {_describe(v)}")
        return float(v)

    def integer(self) -> int:
        v = self.value
        if isinstance(v, bool) or not (isinstance(v, int) or (isinstance(v, float) and v.is_integer())):
            self.fail(f"expected an integer, got {_describe(v)}")
        return int(v)

    def boolean(self) -> bool:
        if not isinstance(self.value, bool):
            self.fail(f"expected true or false, got {_describe(self.value)}")
        return bool(self.value)

    def equals(self, expected: Any) -> None:
        if self.value != expected or isinstance(self.value, bool):
            self.fail(f"expected {json.dumps(expected)}, got {_describe(self.value)}")


def _decode(text: str, source: str) -> Any:
    def pairs(kv: list[tuple[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in kv:
            if k in out:
                raise MissionError(f"duplicate key {k!r} in a JSON object; expected each key once", file=source)
            out[k] = v
        return out

    def constant(name: str) -> float:
        raise MissionError(f"{name} is not JSON (a NaN is written null, as QGroundControl does)", file=source)

    try:
        return json.loads(text, object_pairs_hook=pairs, parse_constant=constant)
    except json.JSONDecodeError as exc:
        raise MissionError(f"not valid JSON: {exc.msg} (column {exc.colno})", file=source,
                           line=exc.lineno) from None


def _check_fence(root: _Node) -> None:
    if root.has("geoFence"):
        fence = root.child("geoFence").obj()
        for key, what in (("polygons", "polygon"), ("circles", "circle"), ("polygon", "polygon")):
            shapes = fence.child(key).list() if fence.has(key) else []
            if not shapes:
                continue
            if key == "polygon":  # version 1 files: one inclusion polygon as a bare vertex list
                count, kinds = 1, "inclusion"
            else:
                count = len(shapes)
                flags = [s.value.get("inclusion", True) if isinstance(s.value, dict) else True for s in shapes]
                kinds = ", ".join(sorted({"inclusion" if f else "exclusion" for f in flags}))
            fence.child(key).fail(
                f"{count} geofence {what}{'s' if count > 1 else ''} ({kinds}): uvpilot missions have no "
                f"geofence yet, and importing the route without it would let the vessel go where the plan "
                f"forbids; remove the fence from the plan (QGroundControl: Plan > Fence) to import the route")
    if root.has("rallyPoints"):
        rally = root.child("rallyPoints").obj()
        if rally.has("points") and rally.child("points").list():
            n = len(rally.child("points").value)
            rally.child("points").fail(
                f"{n} rally point{'s' if n > 1 else ''}: uvpilot missions have no rally points yet (they say "
                f"where the vessel may return to); remove them from the plan (QGroundControl: Plan > Rally) "
                f"to import the route")


def _read_item(node: _Node, index: int) -> FileItem:
    node.obj()
    kind = node.key("type")
    if kind.value == "ComplexItem":
        name = node.value.get("complexItemType", "complex")
        kind.fail(f"item {index} is a {name} ComplexItem: QGroundControl generates its waypoints, uvpilot "
                  f"cannot; expected SimpleItem (convert the pattern to waypoints first)")
    kind.equals("SimpleItem")
    params_node = node.key("params")
    params = params_node.list()
    if len(params) != 7:
        params_node.fail(f"expected 7 values [param1, param2, param3, param4, x, y, z], got {len(params)}")
    values = tuple(p.number(null_is_nan=True) for p in params)
    fields = {"command": f"{node.path}.command", "frame": f"{node.path}.frame",
              "autocontinue": f"{node.path}.autoContinue"}
    fields.update({name: f"{node.path}.params[{k}]" for k, name in enumerate(_PARAM_NAMES)})
    if node.has("doJumpId"):
        node.child("doJumpId").integer()
    return FileItem(index=index, command=node.key("command").integer(), frame=node.key("frame").integer(),
                    params=values, autocontinue=node.key("autoContinue").boolean(),  # type: ignore[arg-type]
                    fields=fields)


def parse_plan(text: str, source: str, *, defaults: ImportDefaults | None = None) -> Mission:
    """The Mission in QGC plan JSON ``text``; ``source`` names it in errors.

    ``defaults`` supplies what a plan does not hold (vessel, default speed,
    guidance, control); None: :func:`import_defaults` of the default config.

    Raises
    ------
    MissionError
        With the file and the JSON path (or the line of a JSON syntax error).
    """
    root = _Node(_decode(text, source), "", source).obj()
    root.key("fileType").equals(PLAN_FILE_TYPE)
    root.key("version").equals(PLAN_VERSION)
    _check_fence(root)
    mission = root.key("mission").obj()
    mission.key("version").equals(PLAN_MISSION_VERSION)
    mission.key("firmwareType").integer()
    boat = mission.key("vehicleType").integer() == mavlink2.MAV_TYPE_SURFACE_BOAT
    for key in ("cruiseSpeed", "hoverSpeed"):
        if mission.has(key):
            mission.child(key).number()
    item_list = mission.key("items")
    nodes = item_list.list()
    if not nodes:
        item_list.fail("expected at least one mission item, got an empty list")
    items = [_read_item(n, i) for i, n in enumerate(nodes)]
    home = None
    if mission.has("plannedHomePosition"):
        hp_node = mission.child("plannedHomePosition")
        hp = hp_node.list()
        if len(hp) != 3:
            hp_node.fail(f"expected [latitude_deg, longitude_deg, altitude_m], got {len(hp)} values")
        lat, lon, alt = (h.number() for h in hp)
        is_global = has_global_positions(items)
        home = read_home(source, lat, lon, alt, field_lat=hp[0].path, field_lon=hp[1].path, field_alt=hp[2].path,
                         is_global=is_global)
    return build_mission(items, home, source=source, defaults=defaults or import_defaults(), boat=boat)


def load_plan(path: str | Path, *, defaults: ImportDefaults | None = None) -> Mission:
    """Read a ``.plan`` file (see :func:`parse_plan`)."""
    return parse_plan(read_mission_text(path), str(path), defaults=defaults)


def _json_float(v: float) -> float | None:
    return None if math.isnan(v) else float(v)


def plan_dict(mission: Mission) -> dict[str, Any]:
    """The QGC plan of ``mission`` as a JSON-ready dict (layout in the module docstring)."""
    items: list[dict[str, Any]] = []
    for k, it in enumerate(export_items(mission)):
        d: dict[str, Any] = {
            "autoContinue": it.autocontinue, "command": it.command, "doJumpId": k + 1, "frame": it.frame,
            "params": [_json_float(v) for v in (it.param1, it.param2, it.param3, it.param4, it.x, it.y, it.z)],
            "type": "SimpleItem",
        }
        if it.command in (CMD_WAYPOINT, CMD_LOITER_TIME):
            d.update({"AMSLAltAboveTerrain": None, "Altitude": it.z, "AltitudeMode": _ALT_MODE_RELATIVE})
        items.append(d)
    speed = float(mission.speed_mps)
    return {
        "fileType": PLAN_FILE_TYPE,
        "geoFence": {"circles": [], "polygons": [], "version": _GEOFENCE_VERSION},
        "groundStation": "uvpilot",
        "mission": {
            "cruiseSpeed": speed,
            "firmwareType": mavlink2.MAV_AUTOPILOT_GENERIC,
            "globalPlanAltitudeMode": _ALT_MODE_RELATIVE,
            "hoverSpeed": speed,
            "items": items,
            "plannedHomePosition": [mission.home.lat_deg, mission.home.lon_deg, float(mission.home.alt_m)],
            "vehicleType": mavlink2.MAV_TYPE_SURFACE_BOAT,
            "version": PLAN_MISSION_VERSION,
        },
        "rallyPoints": {"points": [], "version": _RALLY_VERSION},
        "version": PLAN_VERSION,
    }


def dump_plan(mission: Mission) -> str:
    """The ``.plan`` text of ``mission`` (sorted keys, indent 4, trailing newline)."""
    return json.dumps(plan_dict(mission), indent=4, sort_keys=True, allow_nan=False) + "\n"


def write_plan(mission: Mission, path: str | Path) -> None:
    """Write ``mission`` as a QGC ``.plan`` file."""
    Path(path).write_text(dump_plan(mission), encoding="utf-8")
