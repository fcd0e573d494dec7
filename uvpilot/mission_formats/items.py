"""Mission items read from a ground-station file -> a uvpilot Mission, and back.

Both foreign formats (QGroundControl ``.plan`` JSON and ``QGC WPL 110`` text)
hold a list of MAVLink mission items. The readers turn each into a
:class:`FileItem` that remembers where it came from, and :func:`build_mission`
applies one set of rules to all of them, so both formats accept and refuse the
same things with the same words:

- MAV_CMD_NAV_WAYPOINT (16): x/y are the position, in MAV_FRAME_GLOBAL (0),
  GLOBAL_RELATIVE_ALT (3), GLOBAL_INT (5), GLOBAL_RELATIVE_ALT_INT (6) -> a
  global mission, or MAV_FRAME_LOCAL_NED (1) -> a local one (north, east in m);
  param2 > 0 is the waypoint's acceptance radius (0: the guidance default);
  param1 (hold time, s) becomes the waypoint's ``loiter_s``. param3 (pass
  radius) must be 0 and param4 (yaw) 0 or NaN, and autocontinue 1: a uvpilot
  Waypoint cannot hold them, and dropping them would fly a different mission.
- MAV_CMD_NAV_LOITER_TIME (19): a waypoint with ``loiter_s`` = param1 and
  acceptance radius |param3| (0: default); param2 (heading required) 0 or 1.
- MAV_CMD_NAV_RETURN_TO_LAUNCH (20): the mission's ``return_to_launch``; it
  must be the last item. z must be 0 unless the file says the vehicle
  is a boat (a surface vessel has no altitude to fly; a Mission has no field
  for one).
- MAV_CMD_DO_CHANGE_SPEED (178): param1 speed type 0 or 1, param2 the speed
  (m/s, > 0, or -1 for no change), param3 throttle -2, -1 or 0 (no change). The
  speed holds until the next change, as in MAVLink. The first change before
  the first waypoint is the mission speed; without one, the mission speed is
  the service default (what the daemon flies when an uploaded mission sets no
  speed). A waypoint whose leg flies at another speed gets it as its
  ``speed_mps`` override.
- MAV_CMD_DO_JUMP: refused: a uvpilot mission file cannot hold a jump (the
  daemon flies DO_JUMP when a ground station uploads it over MAVLink);
  every other command: "not supported". Nothing is skipped.

The writer side (:func:`export_items`) is :func:`uvpilot.mavlink.mission_items.mission_to_items`
with x/y as float degrees or metres, the form both files store.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import geo
from uvpilot import shipped
from uvpilot.config import ServiceConfig
from uvpilot.loading.configs import load_config
from uvpilot.control.params import ControlParams
from uvpilot.errors import MissionError
from uvpilot.guidance.params import GuidanceParams
from uvpilot.mavlink.mission_items import home_item_of, mission_to_items
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.mission import MAX_WAYPOINT_DISTANCE_M, Home, Mission, Waypoint, wire_deg, wire_local_m
from uvpilot.models.signals import to_f32

__all__ = [
    "DEFAULT_CONFIG", "CMD_WAYPOINT", "CMD_CHANGE_SPEED", "CMD_LOITER_TIME", "CMD_RTL", "NOT_IN_FILES",
    "GLOBAL_WAYPOINT_FRAMES", "LOCAL_WAYPOINT_FRAMES", "WRITE_GLOBAL_FRAME",
    "ImportDefaults", "FileItem", "ExportItem",
    "import_defaults", "command_name", "has_global_positions", "mission_frame", "build_mission", "read_home",
    "export_items",
]

#: the service configuration whose vessel, speed, guidance and control an imported mission flies with
DEFAULT_CONFIG = shipped.resource_path(shipped.CONFIGS / "usv-sitl.yaml")

CMD_WAYPOINT = mavlink2.MAV_CMD_NAV_WAYPOINT
CMD_CHANGE_SPEED = mavlink2.MAV_CMD_DO_CHANGE_SPEED
CMD_LOITER_TIME = mavlink2.MAV_CMD_NAV_LOITER_TIME
CMD_RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
#: commands a ground station may upload over MAVLink but a mission file cannot hold
NOT_IN_FILES = {
    mavlink2.MAV_CMD_DO_JUMP: "a jump",
}
GLOBAL_WAYPOINT_FRAMES = frozenset({
    mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
})
LOCAL_WAYPOINT_FRAMES = frozenset({mavlink2.MAV_FRAME_LOCAL_NED})
#: frame written for global waypoints: altitude relative to home, x/y as float degrees (QGC's default)
WRITE_GLOBAL_FRAME = mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT

_SPEED_TYPES = (0.0, 1.0)        # airspeed (through-water for a vessel), ground speed
_NO_SPEED_CHANGE = -1.0
_NO_THROTTLE_CHANGE = (-2.0, -1.0, 0.0)  # -1/-2: MAVLink "no change"; 0: ArduPilot's "no change"


@dataclass(frozen=True)
class ImportDefaults:
    """What a .plan or WPL file does not say, taken from a service configuration.

    These are the values the daemon flies an uploaded mission with, so a file
    loaded here flies as it would when a ground station uploads it. ``home_item``
    is the configuration's mission convention (``gcs.mode_encoding: ardupilot``:
    item 0 is home; ``px4``: no home item, see :mod:`uvpilot.mavlink.mission_items`),
    which decides what row 0 of a WPL file is.
    """

    source: str
    kind: VehicleKind
    vessel: str
    speed_mps: float
    guidance: GuidanceParams
    control: ControlParams
    home_item: bool = True


def import_defaults(config: ServiceConfig | str | Path | None = None) -> ImportDefaults:
    """The defaults of ``config`` (a loaded config, a path, or None: :data:`DEFAULT_CONFIG`)."""
    cfg = load_config(str(DEFAULT_CONFIG if config is None else config)) \
        if not isinstance(config, ServiceConfig) else config
    return ImportDefaults(source=cfg.source, kind=cfg.kind, vessel=cfg.vessel,
                          speed_mps=to_f32(cfg.default_speed_mps), guidance=cfg.guidance, control=cfg.control,
                          home_item=home_item_of(cfg.mode_encoding))


def command_name(command: int) -> str:
    """``MAV_CMD_...`` for a command number, or ``unknown`` (a number no dialect defines)."""
    entry = mavlink2.enums["MAV_CMD"].get(command)
    return "unknown" if entry is None or entry.name.endswith("_ENUM_END") else entry.name


@dataclass(frozen=True)
class FileItem:
    """One mission item as a file holds it, and where it is.

    ``params`` are param1..param4, x, y, z as floats (NaN where the file has
    null). ``index`` is the item's number in the file (.plan: its position in
    ``mission.items``; WPL: the INDEX column). ``fields`` names each part for
    errors (keys ``command frame p1 p2 p3 p4 x y z autocontinue``); ``line`` is
    the 1-based line (WPL) or None (.plan, whose errors give a JSON path).
    """

    index: int
    command: int
    frame: int
    params: tuple[float, float, float, float, float, float, float]
    autocontinue: bool
    fields: Mapping[str, str]
    line: int | None = None


def _fail(source: str, item: FileItem, key: str, message: str) -> MissionError:
    return MissionError(message, file=source, line=item.line, field=item.fields[key])


def _item_fail(source: str, item: FileItem, message: str) -> MissionError:
    """An error about the item as a whole: ``FILE[:LINE]: item N: message``."""
    return MissionError(message, file=source, line=item.line, field=f"item {item.index}")


def _check_command(source: str, item: FileItem) -> None:
    if item.command in (CMD_WAYPOINT, CMD_CHANGE_SPEED, CMD_LOITER_TIME, CMD_RTL):
        return
    what = f"command {item.command} ({command_name(item.command)})"
    if item.command in NOT_IN_FILES:
        raise _item_fail(source, item, f"{what}: not supported in a mission file (a uvpilot mission cannot "
                                       f"hold {NOT_IN_FILES[item.command]}; upload it over MAVLink, where the "
                                       f"daemon flies it)")
    raise _item_fail(source, item, f"{what}: not supported; uvpilot flies MAV_CMD_NAV_WAYPOINT (16), "
                                   f"NAV_LOITER_TIME (19), NAV_RETURN_TO_LAUNCH (20) and DO_CHANGE_SPEED (178)")


def _speed_change(source: str, item: FileItem) -> float | None:
    """The new speed of a DO_CHANGE_SPEED item (m/s, float32), or None for "no change"."""
    kind, speed, throttle = item.params[:3]
    if kind not in _SPEED_TYPES:
        raise _fail(source, item, "p1", f"expected speed type 0 (through the water) or 1 (over ground), "
                                        f"got {kind:g}")
    if not (speed == _NO_SPEED_CHANGE or (math.isfinite(speed) and speed > 0)):
        raise _fail(source, item, "p2", f"expected a speed > 0 m/s or -1 (no change), got {speed:g}")
    if throttle not in _NO_THROTTLE_CHANGE:
        raise _fail(source, item, "p3", f"uvpilot controls speed, not throttle; expected -1, -2 or 0 "
                                        f"(no throttle change), got {throttle:g}")
    if speed == _NO_SPEED_CHANGE:
        return None
    v = to_f32(speed)
    if not math.isfinite(v):
        raise _fail(source, item, "p2", f"expected a speed that fits a float32, got {speed:g}")
    return v


def _coordinate(source: str, item: FileItem, key: str, is_global: bool) -> float:
    v = item.params[4] if key == "x" else item.params[5]
    if is_global:
        limit, what = (90.0, "latitude") if key == "x" else (180.0, "longitude")
        if not (math.isfinite(v) and abs(v) <= limit):
            raise _fail(source, item, key, f"expected a {what} in [-{limit:g}, {limit:g}] deg, got {v:g}")
        return wire_deg(v)
    if not math.isfinite(v):
        raise _fail(source, item, key, f"expected a finite {'north' if key == 'x' else 'east'} "
                                       f"coordinate in m, got {v:g}")
    return wire_local_m(v)


def _waypoint(source: str, item: FileItem, is_global: bool, home: Home, boat: bool) -> Waypoint:
    if item.command == CMD_LOITER_TIME:
        hold, heading_required, radius, yaw, _, _, z = item.params
        if heading_required not in (0.0, 1.0):
            raise _fail(source, item, "p2", f"expected heading-required 0 or 1, got {heading_required:g}")
        radius = abs(radius) if math.isfinite(radius) else radius  # the sign is a circling direction
        radius_key = "p3"
        yaw = 0.0  # param4 of a loiter is its exit track, not a yaw; a boat leaves along the next leg
    else:
        hold, radius, pass_radius, yaw, _, _, z = item.params
        radius_key = "p2"
        if pass_radius != 0.0:
            raise _fail(source, item, "p3", f"pass radius {pass_radius:g} m: uvpilot waypoints have no pass "
                                            f"radius; expected 0")
    if not (math.isfinite(hold) and hold >= 0):
        raise _fail(source, item, "p1", f"expected a hold (loiter) time >= 0 s, got {hold:g}")
    if not (math.isfinite(radius) and radius >= 0):
        raise _fail(source, item, radius_key, f"expected an acceptance radius >= 0 m (0: guidance default), "
                                              f"got {radius:g}")
    if not (yaw == 0.0 or math.isnan(yaw)):
        raise _fail(source, item, "p4", f"yaw {yaw:g} deg: uvpilot waypoints hold no heading (the guidance "
                                        f"steers along the path); expected 0 or NaN (null)")
    if not boat and z != 0.0:
        raise _fail(source, item, "z", f"altitude {z:g} m: a USV waypoint is at the surface and a uvpilot "
                                       f"mission has no altitude field; expected 0 (or a file whose vehicle "
                                       f"is a boat, MAV_TYPE_SURFACE_BOAT)")
    if not item.autocontinue:
        raise _fail(source, item, "autocontinue", "uvpilot always continues to the next item; expected "
                                                  "autocontinue 1 (true)")
    a = _coordinate(source, item, "x", is_global)
    b = _coordinate(source, item, "y", is_global)
    if is_global:
        n_m, e_m = geo.ned_from_geodetic(a, b, home.lat_deg, home.lon_deg)
    else:
        n_m, e_m = a, b
    dist_m = math.hypot(float(n_m), float(e_m))
    if dist_m > MAX_WAYPOINT_DISTANCE_M:
        raise _item_fail(source, item, f"waypoint is {dist_m / 1000.0:.3f} km from home; expected within "
                                       f"{MAX_WAYPOINT_DISTANCE_M / 1000.0:g} km")
    r = to_f32(radius)
    return Waypoint(a, b, r if r > 0 else None, None, item.line or 0, to_f32(hold))


def read_home(source: str, lat: float, lon: float, alt: float, *, field_lat: str, field_lon: str,
              field_alt: str, line: int | None = None, is_global: bool = True) -> Home:
    """A Home from a file's home position, checked and rounded as mission.py rounds it."""
    if not (math.isfinite(lat) and abs(lat) <= 90.0):
        raise MissionError(f"expected a home latitude in [-90, 90] deg, got {lat:g}", file=source, line=line,
                           field=field_lat)
    if is_global and abs(lat) == 90.0:
        raise MissionError("a home at a pole has no north/east tangent plane; expected |lat| < 90",
                           file=source, line=line, field=field_lat)
    if not (math.isfinite(lon) and abs(lon) <= 180.0):
        raise MissionError(f"expected a home longitude in [-180, 180] deg, got {lon:g}", file=source, line=line,
                           field=field_lon)
    a = to_f32(alt) if math.isfinite(alt) else alt
    if not math.isfinite(a):
        raise MissionError(f"expected a finite home altitude in m (float32), got {alt:g}", file=source, line=line,
                           field=field_alt)
    return Home(wire_deg(lat), wire_deg(lon), a)


def has_global_positions(items: Sequence[FileItem]) -> bool:
    """True when a waypoint or loiter of ``items`` is not in the local frame (home is then the origin)."""
    return any(it.command in (CMD_WAYPOINT, CMD_LOITER_TIME) and it.frame != mavlink2.MAV_FRAME_LOCAL_NED
               for it in items)


def mission_frame(source: str, items: Sequence[FileItem]) -> str:
    """'global' or 'local', from the waypoint frames; all waypoints must agree."""
    frame: str | None = None
    first: FileItem | None = None
    for item in items:
        if item.command not in (CMD_WAYPOINT, CMD_LOITER_TIME):
            continue
        if item.frame in GLOBAL_WAYPOINT_FRAMES:
            this = "global"
        elif item.frame in LOCAL_WAYPOINT_FRAMES:
            this = "local"
        else:
            name = mavlink2.enums["MAV_FRAME"].get(item.frame)
            raise _fail(source, item, "frame",
                        f"frame {item.frame} ({'unknown' if name is None else name.name}) is not supported; "
                        f"expected 0, 3, 5 or 6 (global: MAV_FRAME_GLOBAL, _RELATIVE_ALT and their _INT "
                        f"forms) or 1 (MAV_FRAME_LOCAL_NED)")
        if frame is None:
            frame, first = this, item
        elif this != frame:
            assert first is not None
            raise _fail(source, item, "frame", f"a {this} waypoint in a {frame} mission (item {first.index} "
                                               f"is {frame}); expected every waypoint in the same kind of frame")
    if frame is None:
        raise MissionError("expected at least one MAV_CMD_NAV_WAYPOINT (16) item, found none", file=source,
                           field="items")
    return frame


def build_mission(items: Sequence[FileItem], home: Home | None, *, source: str, defaults: ImportDefaults,
                  boat: bool) -> Mission:
    """The Mission the items describe (rules in the module docstring).

    Parameters
    ----------
    items:
        The mission items after home, in file order.
    home:
        The file's home position; None when it has none (allowed for a local
        mission only: home is then 0, 0, 0 as in a YAML mission).
    source:
        The file, for errors and ``Mission.source``.
    defaults:
        Vessel, speed, guidance and control the file does not carry.
    boat:
        True when the file says the vehicle is a surface boat: z is then ignored.

    Raises
    ------
    MissionError
        Naming the file, the line (WPL) or JSON path (.plan), and the item.
    """
    for item in items:
        _check_command(source, item)
    rtl = [item for item in items if item.command == CMD_RTL]
    if rtl and (len(rtl) > 1 or items[-1] is not rtl[0]):
        raise _item_fail(source, rtl[0], "MAV_CMD_NAV_RETURN_TO_LAUNCH (20) must be the last item "
                                         "(the mission ends at the launch point)")
    items = [item for item in items if item.command != CMD_RTL]
    frame = mission_frame(source, items)
    if home is None:
        if frame == "global":
            raise MissionError("a global mission needs a home position (the origin of the local NED frame)",
                               file=source, field="home")
        home = Home(0.0, 0.0, 0.0)
    mission_speed: float | None = None
    in_force: float | None = None
    legs: list[tuple[Waypoint, float | None]] = []
    for item in items:
        if item.command == CMD_CHANGE_SPEED:
            v = _speed_change(source, item)
            if v is not None:
                if mission_speed is None and not legs:
                    mission_speed = v
                in_force = v
            continue
        legs.append((_waypoint(source, item, frame == "global", home, boat), in_force))
    speed = defaults.speed_mps if mission_speed is None else mission_speed
    waypoints = tuple(
        wp if leg_speed is None or leg_speed == speed else Waypoint(wp.a, wp.b, wp.acceptance_radius_m, leg_speed,
                                                                    wp.line, wp.loiter_s)
        for wp, leg_speed in legs
    )
    return Mission(source=source, kind=defaults.kind, vessel=defaults.vessel, frame=frame, home=home,
                   speed_mps=speed, guidance=defaults.guidance, control=defaults.control, waypoints=waypoints,
                   sim=None, return_to_launch=bool(rtl))


@dataclass(frozen=True)
class ExportItem:
    """One item to write: MAVLink command and frame, param1..4, x/y as float deg or m, z."""

    command: int
    frame: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: float
    y: float
    z: float
    autocontinue: bool = True


def export_items(mission: Mission) -> list[ExportItem]:
    """The items of ``mission`` as a file stores them (home not included).

    The same sequence as :func:`uvpilot.mavlink.mission_items.mission_to_items`
    (a leading DO_CHANGE_SPEED with the mission speed, one per leg speed
    change, the waypoints), with global waypoints in MAV_FRAME_GLOBAL_RELATIVE_ALT
    (float degrees, z = 0 at home level) and local ones in MAV_FRAME_LOCAL_NED
    (float metres). A waypoint's yaw is NaN (unchanged).

    A quadrotor mission is refused (MissionError): the files are written as a surface
    boat's (vehicleType 11) and read back as USV missions, whose items have no take-off,
    landing or altitude, so the file would not mean the mission; its YAML is the file
    to keep (``uvpilot mission upload`` sends the take-off, altitudes and landing).
    """
    if mission.kind.has_altitude:
        raise MissionError(f"a {mission.kind.name} mission is kept as YAML: .plan and WPL files are written and read as a "
                           "USV's (surface boat, no take-off, landing or altitude), so this one would not read "
                           "back; `uvpilot mission upload` sends it over MAVLink as it is", file=mission.source,
                           field="vehicle")
    out: list[ExportItem] = []
    for it in mission_to_items(mission, home_item=False):
        if it.command in (CMD_CHANGE_SPEED, CMD_RTL):
            out.append(ExportItem(it.command, mavlink2.MAV_FRAME_MISSION, it.param1, it.param2, it.param3,
                                  it.param4, 0.0, 0.0, 0.0, bool(it.autocontinue)))
            continue
        if mission.frame == "global":
            frame, x, y = WRITE_GLOBAL_FRAME, it.x / 1e7, it.y / 1e7
        else:
            frame, x, y = mavlink2.MAV_FRAME_LOCAL_NED, it.x / 1e4, it.y / 1e4
        out.append(ExportItem(it.command, frame, it.param1, it.param2, it.param3, it.param4, x, y, it.z,
                              bool(it.autocontinue)))
    return out
