"""uvpilot Mission <-> MAVLink mission items, and the check applied to uploaded items.

Item 0 has two meanings in the wild, and a vehicle follows one of them
(``home_item`` below; the daemon takes it from ``gcs.mode_encoding``,
:func:`home_item_of`):

- ArduPilot's (``mode_encoding: ardupilot``, ``home_item=True``, the default):
  item 0 is the home position, a MAV_CMD_NAV_WAYPOINT in a global frame
  (x, y the home latitude and longitude, z its altitude). It is stored and
  downloaded back exactly as it was uploaded, and never flown: the mission
  starts at item 1, and a DO_JUMP to item 0 continues at item 1. ArduPilot
  itself answers a download of item 0 with its current home; uvpilot keeps the
  uploaded one, so a ground station's upload and download (MAVProxy's ``wp
  load`` then ``wp save``) give the same file, and the vehicle's own home is
  told in HOME_POSITION (a return to launch flies to where the vehicle was
  armed, in both conventions). Mission Planner, QGroundControl (talking to
  ArduPilot) and MAVProxy's WPL files send their home row as item 0 this way.
- PX4's (``mode_encoding: px4``, ``home_item=False``): there is no home item;
  item 0 is the first mission item and is flown (MAVSDK and QGroundControl
  talking to PX4 upload this way).

Layout written by :func:`mission_to_items` (and read back by :func:`items_to_route`):

- with ``home_item``: item 0 the home (:func:`home_position_item`), then the items below from seq 1;
- MAV_CMD_DO_CHANGE_SPEED, param1 = 1 (ground speed), param2 = the
  mission speed (m/s), param3 = -1 (throttle unchanged);
- one MAV_CMD_NAV_WAYPOINT per waypoint, param2 = acceptance radius (m, 0 =
  guidance default), in MAV_FRAME_GLOBAL_INT (x, y = round(deg * 1e7)) or
  MAV_FRAME_LOCAL_NED (x, y = round(m * 1e4)), z = 0;
- a DO_CHANGE_SPEED before every waypoint that has its own speed, and one
  back to the mission speed before the next waypoint that has none (a MAVLink
  speed change holds until the next change; a Mission override holds for one leg);
- a waypoint with ``loiter_s`` > 0 is a MAV_CMD_NAV_LOITER_TIME instead
  (param1 = loiter_s, param3 = acceptance radius, 0 = default);
- a mission with ``return_to_launch`` ends with MAV_CMD_NAV_RETURN_TO_LAUNCH.

Items flown (:func:`accept_item` refuses everything else at upload):

- NAV_WAYPOINT (16): param1 hold time (s, a loiter at the waypoint), param2
  acceptance radius (m, 0 = default), param3 pass radius must be 0, param4 yaw
  NaN or 0 (the vessel keeps the guidance heading; it cannot hold a yaw while
  transiting, so another value is refused with INVALID_PARAM4).
- NAV_LOITER_TIME (19): param1 loiter time (s), param3 |radius| (m) is the
  station radius (its sign, the circling direction, means nothing to a boat).
- NAV_RETURN_TO_LAUNCH (20): a leg to the launch point (where the vehicle was
  armed); the mission completes there and the vehicle keeps station. It must
  be the last item.
- DO_JUMP (177): param1 target seq, param2 repeat count >= 0; the jump is taken
  param2 times, so its body is flown param2 + 1 times (ArduPilot and PX4 count
  the same way); jump counters are not reset by an enclosing loop. Repeat -1
  (forever) is refused with INVALID_PARAM2: a route is expanded when the mission
  starts, and a GCS can restart a finished survey. A jump to itself, past the
  end, or backwards over no position item is refused with INVALID_SEQUENCE.
- DO_CHANGE_SPEED (178): param2 speed (m/s, -1 = no change), the surge speed
  commanded on the following legs.

Missions of a kind with altitude (``mission.kind.has_altitude``, a quadrotor's) carry altitude: waypoints and loiters
are in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT with z = up (m above home) or
MAV_FRAME_LOCAL_NED with z = -up; a take-off is MAV_CMD_NAV_TAKEOFF (22) right
after item 0, z the altitude in the same convention (its x, y are 0 and not used:
the climb is vertical where the vehicle is), and a landing is MAV_CMD_NAV_LAND (21)
last, x, y, z = 0 (it descends vertically where the vehicle is; param1 abort
altitude and param2 precision-land mode must be 0). :func:`accept_quad_item` checks them
(MAV_FRAME_GLOBAL_INT, an altitude above mean sea level, is refused with
UNSUPPORTED_FRAME; a waypoint below home with INVALID_PARAM7) and
:func:`items_to_quad_route` turns them into a :class:`QuadRoute` (a
NAV_RETURN_TO_LAUNCH flies to the launch point at the altitude of the point before).

References
----------
MAVLink common messages, MAV_CMD_NAV_WAYPOINT (16), MAV_CMD_DO_CHANGE_SPEED (178);
mission protocol "Frames & Positional Information", https://mavlink.io/en/services/mission.html
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import geo
from uvpilot.guidance.quad_reference import QuadRoute
from uvpilot.guidance.route import Route
from uvpilot.mavlink.mission_item import MissionItem

__all__ = [
    "HOME_SEQ",
    "home_item_of",
    "home_position_item",
    "accept_home_item",
    "WAYPOINT_FRAMES",
    "SPEED_TYPE_AIR",
    "SPEED_TYPE_GROUND",
    "mission_to_items",
    "waypoint_seqs",
    "MAX_ROUTE_WAYPOINTS",
    "MissionSequenceError",
    "items_to_route",
    "flight_order",
    "accept_item",
    "check_sequence",
    "UploadCheck",
    "items_misfit",
    "QUAD_FRAMES",
    "accept_quad_item",
    "items_to_quad_route",
]

#: frames a NAV_WAYPOINT may use
WAYPOINT_FRAMES = frozenset({
    mavlink2.MAV_FRAME_GLOBAL_INT,
    mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    mavlink2.MAV_FRAME_LOCAL_NED,
})
_GLOBAL = frozenset({mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
#: DO_CHANGE_SPEED param1: 0 airspeed (through-water speed for a vessel), 1 ground speed
SPEED_TYPE_AIR = 0
SPEED_TYPE_GROUND = 1
#: DO_CHANGE_SPEED param2/param3 value meaning "no change"
_NO_CHANGE = -1.0

_WP = mavlink2.MAV_CMD_NAV_WAYPOINT
_LOITER = mavlink2.MAV_CMD_NAV_LOITER_TIME
_RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
_JUMP = mavlink2.MAV_CMD_DO_JUMP
_SPEED = mavlink2.MAV_CMD_DO_CHANGE_SPEED
_TAKEOFF = mavlink2.MAV_CMD_NAV_TAKEOFF
_LAND = mavlink2.MAV_CMD_NAV_LAND
_POSITIONED = frozenset({_WP, _LOITER})
#: frames a quadrotor's positioned items may use (altitude relative to home)
QUAD_FRAMES = frozenset({mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink2.MAV_FRAME_LOCAL_NED})
_NAV = frozenset({_WP, _LOITER, _RTL})
#: the seq of the home item in ArduPilot's convention
HOME_SEQ = 0
#: ``gcs.mode_encoding`` values whose missions carry a home item 0 (ArduPilot's convention)
_HOME_ITEM_ENCODINGS = frozenset({"ardupilot"})
#: longest route a mission may expand to (DO_JUMP repeats included), waypoints
MAX_ROUTE_WAYPOINTS = 10_000
#: items visited while expanding, a bound on nested-jump blow-up
_MAX_VISITS = 200_000


class MissionSequenceError(ValueError):
    """A mission whose items cannot be put in flight order; ``result`` is the MAV_MISSION_RESULT."""

    def __init__(self, message: str, result: int) -> None:
        super().__init__(message)
        self.result = result


def home_item_of(mode_encoding: str) -> bool:
    """Whether a vehicle announcing ``mode_encoding`` ('ardupilot' | 'px4') keeps its home as mission item 0."""
    return mode_encoding in _HOME_ITEM_ENCODINGS


def home_position_item(lat_deg: float, lon_deg: float, alt_m: float) -> MissionItem:
    """ArduPilot's item 0: NAV_WAYPOINT at the home position, MAV_FRAME_GLOBAL_INT, current.

    The frame is what MAV_FRAME_GLOBAL (Mission Planner's and MAVProxy's home row,
    altitude above mean sea level) becomes in the integer encoding.
    """
    return MissionItem(seq=HOME_SEQ, frame=mavlink2.MAV_FRAME_GLOBAL_INT, command=_WP, current=1, autocontinue=1,
                       param1=0.0, param2=0.0, param3=0.0, param4=0.0, x=int(round(lat_deg * 1e7)),
                       y=int(round(lon_deg * 1e7)), z=float(alt_m))


def accept_home_item(item: MissionItem) -> int:
    """The check of item 0 in ArduPilot's convention; a MAV_MISSION_RESULT.

    A NAV_WAYPOINT (MAVProxy turns Mission Planner's command 0 into 16 before
    sending) in MAV_FRAME_GLOBAL (stored as GLOBAL_INT: a home's altitude is above
    sea level, as ArduPilot, Mission Planner and QGC send it) with |lat| <= 90 deg,
    |lon| <= 180 deg and a finite altitude; its parameters are not used. Anything
    else is refused (UNSUPPORTED, UNSUPPORTED_FRAME, INVALID_PARAM5_X/6_Y/7) rather
    than stored unflown: a mission written for PX4's convention, whose item 0 is its
    first real item (a DO_CHANGE_SPEED, or MAVSDK's waypoint in the relative-altitude
    frame), would otherwise lose that item without a word.
    """
    if item.mission_type != mavlink2.MAV_MISSION_TYPE_MISSION or item.command != _WP:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.frame != mavlink2.MAV_FRAME_GLOBAL_INT:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if abs(item.x) > 900_000_000:
        return mavlink2.MAV_MISSION_INVALID_PARAM5_X
    if abs(item.y) > 1_800_000_000:
        return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    if not math.isfinite(item.z):
        return mavlink2.MAV_MISSION_INVALID_PARAM7
    return mavlink2.MAV_MISSION_ACCEPTED


def _speed_item(seq: int, speed_mps: float) -> MissionItem:
    return MissionItem(seq=seq, frame=mavlink2.MAV_FRAME_MISSION, command=_SPEED, current=0, autocontinue=1,
                       param1=float(SPEED_TYPE_GROUND), param2=speed_mps, param3=_NO_CHANGE, param4=0.0,
                       x=0, y=0, z=0.0)


def _layout(mission: Any) -> list[tuple[str, Any]]:
    """The item sequence as (kind, payload): ("speed", m/s) or ("wp", waypoint)."""
    out: list[tuple[str, Any]] = [("speed", float(mission.speed_mps))]
    if getattr(mission, "takeoff_alt_m", None) is not None:
        out.append(("takeoff", float(mission.takeoff_alt_m)))
    in_force = float(mission.speed_mps)
    for wp in mission.waypoints:
        if wp.speed_mps is not None:
            out.append(("speed", float(wp.speed_mps)))
            in_force = float(wp.speed_mps)
        elif in_force != float(mission.speed_mps):
            out.append(("speed", float(mission.speed_mps)))
            in_force = float(mission.speed_mps)
        loiter = getattr(wp, "loiter_s", None)
        out.append(("loiter", wp) if loiter else ("wp", wp))
    if getattr(mission, "return_to_launch", False):
        out.append(("rtl", None))
    if getattr(mission, "land", False):
        out.append(("land", None))
    return out


def mission_to_items(mission: Any, *, home_item: bool = True) -> list[MissionItem]:
    """The MAVLink mission items of a uvpilot Mission (layout in the module docstring).

    Item 0 is marked current. ``mission`` needs ``frame`` ('local' | 'global'),
    ``speed_mps``, ``home`` and ``waypoints`` (each with ``a``, ``b``,
    ``acceptance_radius_m``, ``speed_mps``); see :class:`uvpilot.mission.Mission`.
    With ``home_item`` (ArduPilot's convention) item 0 is the mission's home.

    Raises
    ------
    ValueError
        For an unknown frame or a coordinate that does not fit the int32 encoding.
    """
    quad = mission.kind.has_altitude
    if mission.frame == "global":
        frame, scale = (mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT if quad else mavlink2.MAV_FRAME_GLOBAL_INT), 1e7
    elif mission.frame == "local":
        frame, scale = mavlink2.MAV_FRAME_LOCAL_NED, 1e4
    else:
        raise ValueError(f"mission frame must be 'local' or 'global', got {mission.frame!r}")
    sign = -1.0 if frame == mavlink2.MAV_FRAME_LOCAL_NED else 1.0  # LOCAL_NED z is down

    def z_of(wp: Any) -> float:
        up = getattr(wp, "up_m", None)
        return 0.0 if up is None else sign * float(up)

    items: list[MissionItem] = []
    if home_item:
        h = mission.home
        items.append(home_position_item(h.lat_deg, h.lon_deg, h.alt_m))
    for kind, payload in _layout(mission):
        seq = len(items)
        if kind == "speed":
            items.append(_speed_item(seq, payload))
            continue
        if kind == "takeoff":
            items.append(MissionItem(seq=seq, frame=frame, command=_TAKEOFF, current=0, autocontinue=1,
                                     param1=0.0, param2=0.0, param3=0.0, param4=math.nan, x=0, y=0,
                                     z=sign * payload))
            continue
        if kind == "land":
            items.append(MissionItem(seq=seq, frame=frame, command=_LAND, current=0, autocontinue=1,
                                     param1=0.0, param2=0.0, param3=0.0, param4=math.nan, x=0, y=0, z=0.0))
            continue
        if kind == "rtl":
            items.append(MissionItem(seq=seq, frame=mavlink2.MAV_FRAME_MISSION, command=_RTL, current=0,
                                     autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                                     x=0, y=0, z=0.0))
            continue
        radius = 0.0 if payload.acceptance_radius_m is None else float(payload.acceptance_radius_m)
        x, y = int(round(payload.a * scale)), int(round(payload.b * scale))
        if kind == "loiter":
            items.append(MissionItem(
                seq=seq, frame=frame, command=_LOITER, current=0, autocontinue=1,
                param1=float(payload.loiter_s), param2=0.0, param3=radius, param4=0.0, x=x, y=y, z=z_of(payload),
            ))
            continue
        items.append(MissionItem(
            seq=seq, frame=frame, command=_WP, current=0, autocontinue=1,
            param1=0.0, param2=radius, param3=0.0, param4=math.nan,  # NaN yaw: keep the guidance heading
            x=x, y=y, z=z_of(payload),
        ))
    first = items[0]
    items[0] = MissionItem(first.seq, first.frame, first.command, 1, first.autocontinue, first.param1,
                           first.param2, first.param3, first.param4, first.x, first.y, first.z)
    return items


def waypoint_seqs(mission: Any, *, home_item: bool = True) -> tuple[int, ...]:
    """The item seq of each route waypoint in :func:`mission_to_items` (a Route's ``mission_seq``).

    The return-to-launch item, when there is one, is the last route waypoint (home).
    """
    first = 1 if home_item else 0
    return tuple(seq for seq, (kind, _) in enumerate(_layout(mission), start=first) if kind != "speed")


def flight_order(items: Sequence[MissionItem], first_seq: int = 0, *, home_item: bool = True) -> list[int]:
    """The item indices in the order they are executed from ``first_seq``, DO_JUMPs taken.

    DO_JUMP items themselves are left out; the walk stops after a
    NAV_RETURN_TO_LAUNCH. Each DO_JUMP is taken param2 times in the whole walk.
    With ``home_item`` item 0 is never executed: a walk from it, or a jump to it,
    goes on at item 1.

    Raises
    ------
    MissionSequenceError
        INVALID_SEQUENCE for a jump target outside the mission or a start past
        its end; NO_SPACE when the walk exceeds ``MAX_ROUTE_WAYPOINTS`` position
        items (or 200 000 visits).
    """
    n = len(items)
    if not 0 <= first_seq < n:
        raise MissionSequenceError(f"no mission item {first_seq} ({n} items)", mavlink2.MAV_MISSION_INVALID_SEQUENCE)
    taken: dict[int, int] = {}
    order: list[int] = []
    n_nav = visits = 0
    i = first_seq
    while i < n:
        if home_item and i == HOME_SEQ:
            i += 1
            continue
        visits += 1
        if visits > _MAX_VISITS:
            raise MissionSequenceError("the DO_JUMP loops expand beyond 200000 item visits",
                                       mavlink2.MAV_MISSION_NO_SPACE)
        it = items[i]
        if it.command == _JUMP:
            target = int(it.param1)
            if not 0 <= target < n:
                raise MissionSequenceError(f"item {it.seq}: DO_JUMP to item {target}, the mission has {n}",
                                           mavlink2.MAV_MISSION_INVALID_SEQUENCE)
            if taken.get(i, 0) < int(it.param2):
                taken[i] = taken.get(i, 0) + 1
                i = target
            else:
                i += 1
            continue
        order.append(i)
        if it.command in _NAV:
            n_nav += 1
            if n_nav > MAX_ROUTE_WAYPOINTS:
                raise MissionSequenceError(f"the mission expands to more than {MAX_ROUTE_WAYPOINTS} waypoints",
                                           mavlink2.MAV_MISSION_NO_SPACE)
        if it.command == _RTL:
            break
        i += 1
    return order


def items_to_route(items: Sequence[MissionItem], origin_lat_deg: float, origin_lon_deg: float,
                   default_speed_mps: float, *, home_ne: tuple[float, float] | None = None,
                   first_seq: int = 0, home_item: bool = True) -> Route:
    """The Route a list of mission items describes (inverse of :func:`mission_to_items`).

    Global waypoints are placed in NED about the origin with
    :func:`uvpilot.geo.ned_from_geodetic` at x / 1e7, y / 1e7 degrees; local
    ones at x / 1e4, y / 1e4 metres. The items are walked in flight order
    (:func:`flight_order`, from ``first_seq``), so a DO_JUMP repeats its
    waypoints with their own seqs in ``mission_seq``. Each leg flies at the
    speed of the last DO_CHANGE_SPEED executed before it (those before
    ``first_seq`` count; ``default_speed_mps`` before any); a NAV_WAYPOINT's
    param2 > 0 is its acceptance radius and param1 its loiter time; a
    NAV_LOITER_TIME's param1 is its loiter time and |param3| > 0 its radius.
    A NAV_RETURN_TO_LAUNCH adds a last waypoint at ``home_ne`` (its seq) and
    sets ``hold_at_end``. With ``home_item`` item 0 is the home position
    (:func:`accept_home_item` checks it), not flown.

    Raises
    ------
    ValueError
        Naming the item seq, for an item :func:`accept_item` refuses, a jump
        :func:`flight_order` cannot follow (a :class:`MissionSequenceError`), a
        return to launch without ``home_ne``, or no waypoint at all.
    """
    speed = _checked_start_speed(items, accept_item, default_speed_mps, first_seq, home_item)
    kinds: list[bool] = []  # True: global waypoint
    a: list[float] = []
    b: list[float] = []
    speeds: list[float] = []
    radii: list[float | None] = []
    loiters: list[float] = []
    seqs: list[int] = []
    rtl_seq: int | None = None
    for item, speed in _flown(items, first_seq, speed, home_item):
        if item.command == _RTL:
            rtl_seq = item.seq
            break
        is_global = item.frame in _GLOBAL
        scale = 1e7 if is_global else 1e4
        kinds.append(is_global)
        a.append(item.x / scale)
        b.append(item.y / scale)
        speeds.append(speed)
        radius = item.param2 if item.command == _WP else abs(item.param3)
        radii.append(radius if radius > 0 else None)
        loiters.append(float(item.param1))
        seqs.append(item.seq)
    if not seqs and rtl_seq is None:
        raise ValueError("the mission has no NAV_WAYPOINT item")
    north = np.array(a, dtype=float)
    east = np.array(b, dtype=float)
    g = np.array(kinds, dtype=bool)
    if g.any():
        # one vectorised call, as Mission.waypoints_ne() makes, so both give the same floats
        n_g, e_g = geo.ned_from_geodetic(north[g], east[g], origin_lat_deg, origin_lon_deg)
        north[g], east[g] = n_g, e_g
    wps = np.column_stack((north, east)).reshape(-1, 2)
    if rtl_seq is not None:
        if home_ne is None:
            raise ValueError(f"mission item {rtl_seq}: NAV_RETURN_TO_LAUNCH needs a home position")
        wps = np.vstack((wps, np.array(home_ne, dtype=float).reshape(1, 2)))
        speeds.append(speed)
        radii.append(None)
        loiters.append(0.0)
        seqs.append(rtl_seq)
    return Route(wps, tuple(speeds), tuple(radii), tuple(seqs),
                 tuple(loiters) if any(loiters) else (), rtl_seq is not None)


def _checked_start_speed(items: Sequence[MissionItem], accept: Callable[[MissionItem], int],
                         default_speed_mps: float, first_seq: int, home_item: bool) -> float:
    """Check every item with ``accept`` (ValueError naming the first refused); the speed in force at ``first_seq``.

    With ``home_item`` item 0 is checked by :func:`accept_home_item` instead.
    """
    for item in items:
        result = accept_home_item(item) if home_item and item.seq == HOME_SEQ else accept(item)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            name = mavlink2.enums["MAV_MISSION_RESULT"][result].name
            raise ValueError(f"mission item {item.seq} (command {item.command}, frame {item.frame}): {name}")
    speed = float(default_speed_mps)
    for item in items[:first_seq]:
        if item.command == _SPEED and item.param2 != _NO_CHANGE:
            speed = item.param2
    return speed


def _flown(items: Sequence[MissionItem], first_seq: int, speed_mps: float,
           home_item: bool) -> Iterator[tuple[MissionItem, float]]:
    """The items in :func:`flight_order` but DO_CHANGE_SPEED, each with the speed in force there."""
    for i in flight_order(items, first_seq, home_item=home_item):
        item = items[i]
        if item.command == _SPEED:
            if item.param2 != _NO_CHANGE:
                speed_mps = item.param2
            continue
        yield item, speed_mps


def _finite(v: float) -> bool:
    return math.isfinite(v)


def _position_result(item: MissionItem) -> int:
    """Frame and position checks shared by NAV_WAYPOINT and NAV_LOITER_TIME."""
    if item.frame not in WAYPOINT_FRAMES:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if item.frame in _GLOBAL:
        if abs(item.x) > 900_000_000:
            return mavlink2.MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > 1_800_000_000:
            return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    if not _finite(item.z):
        return mavlink2.MAV_MISSION_INVALID_PARAM7
    return mavlink2.MAV_MISSION_ACCEPTED


def _is_count(v: float) -> bool:
    return _finite(v) and v >= 0 and v == int(v)


def accept_item(item: MissionItem) -> int:
    """Whether uvpilot can fly an uploaded item on its own; a MAV_MISSION_RESULT.

    ACCEPTED for the items of the module docstring. Otherwise
    MAV_MISSION_UNSUPPORTED (other commands or mission types),
    MAV_MISSION_UNSUPPORTED_FRAME, or MAV_MISSION_INVALID_PARAMn:

    - NAV_WAYPOINT: param1 hold time finite >= 0; param2 acceptance radius finite
      >= 0; param3 pass radius 0; param4 yaw NaN or 0; |lat| <= 90 deg,
      |lon| <= 180 deg in global frames; z finite.
    - NAV_LOITER_TIME: param1 finite >= 0; param2 (heading required) 0 or 1;
      param3 finite; param4 finite or NaN; position as NAV_WAYPOINT.
    - NAV_RETURN_TO_LAUNCH: any frame, parameters unused.
    - DO_JUMP: param1 an integer >= 0; param2 an integer >= 0 (-1, forever, is refused).
    - DO_CHANGE_SPEED: param1 speed type 0 (air/through-water) or 1 (ground);
      param2 > 0 and finite, or -1 (no change); param3 throttle -2, -1 or in [0, 100].

    Whole-mission rules (jump targets, nothing after a return to launch) are
    :func:`check_sequence`'s.
    """
    if item.mission_type != mavlink2.MAV_MISSION_TYPE_MISSION:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    c = item.command
    if c == _SPEED:
        if item.param1 not in (SPEED_TYPE_AIR, SPEED_TYPE_GROUND):
            return mavlink2.MAV_MISSION_INVALID_PARAM1
        if not (item.param2 == _NO_CHANGE or (_finite(item.param2) and item.param2 > 0)):
            return mavlink2.MAV_MISSION_INVALID_PARAM2
        if not (item.param3 in (-2.0, -1.0) or 0.0 <= item.param3 <= 100.0):
            return mavlink2.MAV_MISSION_INVALID_PARAM3
        return mavlink2.MAV_MISSION_ACCEPTED
    if c == _RTL:
        return mavlink2.MAV_MISSION_ACCEPTED
    if c == _JUMP:
        if not _is_count(item.param1) or item.param1 > 0xFFFF:
            return mavlink2.MAV_MISSION_INVALID_PARAM1
        if not _is_count(item.param2):
            return mavlink2.MAV_MISSION_INVALID_PARAM2
        return mavlink2.MAV_MISSION_ACCEPTED
    if c == _LOITER:
        if item.frame not in WAYPOINT_FRAMES:
            return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
        if not (_finite(item.param1) and item.param1 >= 0):
            return mavlink2.MAV_MISSION_INVALID_PARAM1
        if item.param2 not in (0.0, 1.0):
            return mavlink2.MAV_MISSION_INVALID_PARAM2
        if not _finite(item.param3):
            return mavlink2.MAV_MISSION_INVALID_PARAM3
        if math.isinf(item.param4):
            return mavlink2.MAV_MISSION_INVALID_PARAM4
        return _position_result(item)
    if c != _WP:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.frame not in WAYPOINT_FRAMES:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if not (_finite(item.param1) and item.param1 >= 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM1
    if not (_finite(item.param2) and item.param2 >= 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM2
    if item.param3 != 0.0:
        return mavlink2.MAV_MISSION_INVALID_PARAM3
    if not (math.isnan(item.param4) or item.param4 == 0.0):
        return mavlink2.MAV_MISSION_INVALID_PARAM4
    return _position_result(item)


def check_sequence(items: Sequence[MissionItem], count: int | None = None, *, home_item: bool = True) -> int:
    """Whole-mission rules for the last of ``items`` (items 0..k, each accepted alone).

    INVALID_SEQUENCE when an item follows a NAV_RETURN_TO_LAUNCH, or the last
    item is a DO_JUMP to itself, to an item >= ``count`` (when the count is
    known), or backwards over no position item (the home item of ``home_item``
    is not one: a jump to it lands on item 1). When ``items`` is the whole
    mission (k = count - 1), its flight order must exist within the size limits
    (:func:`flight_order`; NO_SPACE beyond them).
    """
    last = items[-1]
    if any(it.command == _RTL for it in items[:-1]):
        return mavlink2.MAV_MISSION_INVALID_SEQUENCE
    if last.command == _JUMP:
        target = int(last.param1)
        if home_item and target == HOME_SEQ:
            target = HOME_SEQ + 1
        if target == last.seq:
            return mavlink2.MAV_MISSION_INVALID_SEQUENCE
        if target < last.seq and not any(it.command in _NAV for it in items[target:last.seq]):
            return mavlink2.MAV_MISSION_INVALID_SEQUENCE
        if target > last.seq and count is not None and target >= count:
            return mavlink2.MAV_MISSION_INVALID_SEQUENCE
    if count is not None and len(items) == count:
        try:
            flight_order(items, home_item=home_item)
        except MissionSequenceError as exc:
            return exc.result
    return mavlink2.MAV_MISSION_ACCEPTED


class UploadCheck:
    """The daemon's item check: :func:`accept_item` plus :func:`check_sequence` on the upload so far.

    Feed every MISSION_COUNT and MISSION_ITEM(_INT) the mission server is given
    to :meth:`note` first, so the check knows the announced count of the peer
    whose items it is judging; call the instance as the server's
    ``accept_item``. With ``home_item`` (ArduPilot's convention) item 0 is
    judged by :func:`accept_home_item`. Pure: no I/O, no clock.
    """

    def __init__(self, accept: Any = None, *, home_item: bool = True) -> None:
        self._accept = accept_item if accept is None else accept  # accept_quad_item for a quadrotor
        self.home_item = home_item
        self._counts: dict[tuple[int, int], int] = {}
        self._peer: tuple[int, int] | None = None
        self._items: list[MissionItem] = []

    def note(self, msg: Any, src_system: int, src_component: int) -> None:
        """Remember a peer's MISSION_COUNT, and whose item is being judged next."""
        mtype = msg.get_type()
        if int(getattr(msg, "mission_type", mavlink2.MAV_MISSION_TYPE_MISSION)) != mavlink2.MAV_MISSION_TYPE_MISSION:
            return
        if mtype == "MISSION_COUNT":
            self._counts[(src_system, src_component)] = int(msg.count)
        elif mtype in ("MISSION_ITEM", "MISSION_ITEM_INT"):
            self._peer = (src_system, src_component)

    def __call__(self, item: MissionItem) -> int:
        result = accept_home_item(item) if self.home_item and item.seq == HOME_SEQ else self._accept(item)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            return result
        del self._items[item.seq:]  # seq 0 starts a new upload
        if len(self._items) != item.seq:
            return mavlink2.MAV_MISSION_INVALID_SEQUENCE
        count = self._counts.get(self._peer) if self._peer is not None else None
        result = check_sequence([*self._items, item], count, home_item=self.home_item)
        if result == mavlink2.MAV_MISSION_ACCEPTED:
            self._items.append(item)
        return result


def items_misfit(items: Sequence[MissionItem], accept: Callable[[MissionItem], int] | None = None, *,
                 home_item: bool = True) -> str | None:
    """Why a vehicle could not fly ``items`` (a whole mission, e.g. one read back from disk), or None.

    The upload's rules, all at once: each item by ``accept`` (the kind's check, default
    :func:`accept_item`; item 0 by :func:`accept_home_item` with ``home_item``), then
    :func:`check_sequence` on every prefix.
    """
    check = accept_item if accept is None else accept
    n = len(items)
    for k, item in enumerate(items):
        if item.seq != k:
            return f"item {k} has seq {item.seq}"
        result = accept_home_item(item) if home_item and k == HOME_SEQ else check(item)
        if result == mavlink2.MAV_MISSION_ACCEPTED:
            result = check_sequence(items[:k + 1], n, home_item=home_item)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            name = mavlink2.enums["MAV_MISSION_RESULT"][result].name
            return f"item {k} (command {item.command}, frame {item.frame}): {name}"
    return None


def _up_of(item: MissionItem) -> float:
    """Altitude above home of a quadrotor item (LOCAL_NED z is down)."""
    return -float(item.z) if item.frame == mavlink2.MAV_FRAME_LOCAL_NED else float(item.z)


def accept_quad_item(item: MissionItem) -> int:
    """:func:`accept_item` for a quadrotor: altitude frames, NAV_TAKEOFF, no waypoint below home.

    NAV_TAKEOFF (22): frame GLOBAL_RELATIVE_ALT_INT or LOCAL_NED, param4 yaw NaN or 0,
    altitude (z, or -z in LOCAL_NED) finite and > 0. NAV_WAYPOINT and NAV_LOITER_TIME:
    :func:`accept_item`'s checks, then frame GLOBAL_RELATIVE_ALT_INT or LOCAL_NED and
    altitude >= 0 (INVALID_PARAM7).
    """
    if item.mission_type != mavlink2.MAV_MISSION_TYPE_MISSION:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.command == _LAND:
        if item.frame not in QUAD_FRAMES:
            return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
        if item.param1 != 0.0:
            return mavlink2.MAV_MISSION_INVALID_PARAM1
        if item.param2 != 0.0:
            return mavlink2.MAV_MISSION_INVALID_PARAM2
        if not (math.isnan(item.param4) or item.param4 == 0.0):
            return mavlink2.MAV_MISSION_INVALID_PARAM4
        if not math.isfinite(item.z):
            return mavlink2.MAV_MISSION_INVALID_PARAM7
        return mavlink2.MAV_MISSION_ACCEPTED
    if item.command == _TAKEOFF:
        if item.frame not in QUAD_FRAMES:
            return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
        if not (math.isnan(item.param4) or item.param4 == 0.0):
            return mavlink2.MAV_MISSION_INVALID_PARAM4
        up = _up_of(item)
        if not (math.isfinite(up) and up > 0):
            return mavlink2.MAV_MISSION_INVALID_PARAM7
        return mavlink2.MAV_MISSION_ACCEPTED
    result = accept_item(item)
    if result != mavlink2.MAV_MISSION_ACCEPTED or item.command not in _POSITIONED:
        return result
    if item.frame not in QUAD_FRAMES:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if not _up_of(item) >= 0:
        return mavlink2.MAV_MISSION_INVALID_PARAM7
    return mavlink2.MAV_MISSION_ACCEPTED


def items_to_quad_route(items: Sequence[MissionItem], origin_lat_deg: float, origin_lon_deg: float,
                        default_speed_mps: float, *, home_ne: tuple[float, float] | None = None,
                        first_seq: int = 0, home_item: bool = True) -> QuadRoute:
    """The QuadRoute of a quadrotor's items (inverse of :func:`mission_to_items` for a quadrotor mission).

    As :func:`items_to_route`, with the altitude of each item, NAV_TAKEOFF as a
    vertical climb where the vehicle is, and NAV_RETURN_TO_LAUNCH as a leg to
    ``home_ne`` at the altitude of the point before it; ``home_item`` as there.

    Raises
    ------
    ValueError
        Naming the item seq, for an item :func:`accept_quad_item` refuses, a jump
        that cannot be followed, a return to launch without ``home_ne``, or no point at all.
    """
    speed = _checked_start_speed(items, accept_quad_item, default_speed_mps, first_seq, home_item)
    pts: list[list[float]] = []
    kinds: list[str] = []
    speeds: list[float] = []
    radii: list[float | None] = []
    hover: list[float] = []
    seqs: list[int] = []
    is_global: list[bool] = []
    rtl = False
    for item, speed in _flown(items, first_seq, speed, home_item):
        if item.command == _JUMP:
            continue
        if item.command == _RTL:
            if home_ne is None:
                raise ValueError(f"mission item {item.seq}: NAV_RETURN_TO_LAUNCH needs a home position")
            pts.append([float(home_ne[0]), float(home_ne[1]), math.nan])
            kinds.append("rtl")
            radii.append(None)
            hover.append(0.0)
            rtl = True
        elif item.command == _LAND:
            pts.append([math.nan, math.nan, math.nan])
            kinds.append("land")
            radii.append(None)
            hover.append(0.0)
        elif item.command == _TAKEOFF:
            pts.append([math.nan, math.nan, _up_of(item)])
            kinds.append("takeoff")
            radii.append(None)
            hover.append(0.0)
        else:
            glob = item.frame != mavlink2.MAV_FRAME_LOCAL_NED
            scale = 1e7 if glob else 1e4
            pts.append([item.x / scale, item.y / scale, _up_of(item)])
            kinds.append("waypoint")
            radius = item.param2 if item.command == _WP else abs(item.param3)
            radii.append(radius if radius > 0 else None)
            hover.append(float(item.param1))
        is_global.append(kinds[-1] == "waypoint" and item.frame != mavlink2.MAV_FRAME_LOCAL_NED)
        speeds.append(speed)
        seqs.append(item.seq)
        if rtl or kinds[-1] == "land":
            break  # nothing is flown after a return to launch or a landing
    if not seqs:
        raise ValueError("the mission has no NAV_TAKEOFF or NAV_WAYPOINT item")
    arr = np.array(pts, dtype=float).reshape(-1, 3)
    g = np.array(is_global, dtype=bool)
    if g.any():
        # one vectorised call, as Mission.waypoints_ne() makes, so both give the same floats
        n_g, e_g = geo.ned_from_geodetic(arr[g, 0], arr[g, 1], origin_lat_deg, origin_lon_deg)
        arr[g, 0], arr[g, 1] = n_g, e_g
    return QuadRoute(arr, tuple(kinds), tuple(speeds), tuple(radii), tuple(seqs),
                     tuple(hover) if any(hover) else (), rtl)
