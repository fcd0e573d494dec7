"""uvpilot Mission <-> MAVLink mission items, and the check applied to uploaded items.

Layout written by :func:`mission_to_items` (and read back by :func:`items_to_route`):

- item 0: MAV_CMD_DO_CHANGE_SPEED, param1 = 1 (ground speed), param2 = the
  mission speed (m/s), param3 = -1 (throttle unchanged);
- one MAV_CMD_NAV_WAYPOINT per waypoint, param2 = acceptance radius (m, 0 =
  guidance default), in MAV_FRAME_GLOBAL_INT (x, y = round(deg * 1e7)) or
  MAV_FRAME_LOCAL_NED (x, y = round(m * 1e4)), z = 0;
- a DO_CHANGE_SPEED before every waypoint that has its own speed, and one
  back to the mission speed before the next waypoint that has none (a MAVLink
  speed change holds until the next change; a Mission override holds for one leg).

References
----------
MAVLink common messages, MAV_CMD_NAV_WAYPOINT (16), MAV_CMD_DO_CHANGE_SPEED (178);
mission protocol "Frames & Positional Information", https://mavlink.io/en/services/mission.html
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import geo
from uvpilot.guidance.route import Route
from uvpilot.mavlink.mission_item import MissionItem

__all__ = [
    "WAYPOINT_FRAMES",
    "SPEED_TYPE_AIR",
    "SPEED_TYPE_GROUND",
    "mission_to_items",
    "waypoint_seqs",
    "items_to_route",
    "accept_item",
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
_SPEED = mavlink2.MAV_CMD_DO_CHANGE_SPEED


def _speed_item(seq: int, speed_mps: float) -> MissionItem:
    return MissionItem(seq=seq, frame=mavlink2.MAV_FRAME_MISSION, command=_SPEED, current=0, autocontinue=1,
                       param1=float(SPEED_TYPE_GROUND), param2=speed_mps, param3=_NO_CHANGE, param4=0.0,
                       x=0, y=0, z=0.0)


def _layout(mission: Any) -> list[tuple[str, Any]]:
    """The item sequence as (kind, payload): ("speed", m/s) or ("wp", waypoint)."""
    out: list[tuple[str, Any]] = [("speed", float(mission.speed_mps))]
    in_force = float(mission.speed_mps)
    for wp in mission.waypoints:
        if wp.speed_mps is not None:
            out.append(("speed", float(wp.speed_mps)))
            in_force = float(wp.speed_mps)
        elif in_force != float(mission.speed_mps):
            out.append(("speed", float(mission.speed_mps)))
            in_force = float(mission.speed_mps)
        out.append(("wp", wp))
    return out


def mission_to_items(mission: Any) -> list[MissionItem]:
    """The MAVLink mission items of a uvpilot Mission (layout in the module docstring).

    Item 0 is marked current. ``mission`` needs ``frame`` ('local' | 'global'),
    ``speed_mps`` and ``waypoints`` (each with ``a``, ``b``,
    ``acceptance_radius_m``, ``speed_mps``); see :class:`uvpilot.mission.Mission`.

    Raises
    ------
    ValueError
        For an unknown frame or a coordinate that does not fit the int32 encoding.
    """
    if mission.frame == "global":
        frame, scale = mavlink2.MAV_FRAME_GLOBAL_INT, 1e7
    elif mission.frame == "local":
        frame, scale = mavlink2.MAV_FRAME_LOCAL_NED, 1e4
    else:
        raise ValueError(f"mission frame must be 'local' or 'global', got {mission.frame!r}")
    items: list[MissionItem] = []
    for kind, payload in _layout(mission):
        seq = len(items)
        if kind == "speed":
            items.append(_speed_item(seq, payload))
            continue
        radius = 0.0 if payload.acceptance_radius_m is None else float(payload.acceptance_radius_m)
        items.append(MissionItem(
            seq=seq, frame=frame, command=_WP, current=0, autocontinue=1,
            param1=0.0, param2=radius, param3=0.0, param4=math.nan,  # NaN yaw: keep the guidance heading
            x=int(round(payload.a * scale)), y=int(round(payload.b * scale)), z=0.0,
        ))
    first = items[0]
    items[0] = MissionItem(first.seq, first.frame, first.command, 1, first.autocontinue, first.param1,
                           first.param2, first.param3, first.param4, first.x, first.y, first.z)
    return items


def waypoint_seqs(mission: Any) -> tuple[int, ...]:
    """The item seq of each waypoint in :func:`mission_to_items` (a Route's ``mission_seq``)."""
    return tuple(seq for seq, (kind, _) in enumerate(_layout(mission)) if kind == "wp")


def items_to_route(items: Sequence[MissionItem], origin_lat_deg: float, origin_lon_deg: float,
                   default_speed_mps: float) -> Route:
    """The Route a list of mission items describes (inverse of :func:`mission_to_items`).

    Global waypoints are placed in NED about the origin with
    :func:`uvpilot.geo.ned_from_geodetic` at x / 1e7, y / 1e7 degrees; local
    ones at x / 1e4, y / 1e4 metres. Each leg flies at the speed of the last
    DO_CHANGE_SPEED before it (``default_speed_mps`` before any); a
    NAV_WAYPOINT's param2 > 0 is its acceptance radius. ``mission_seq`` holds
    each waypoint's item seq.

    Raises
    ------
    ValueError
        Naming the item seq, for a command other than NAV_WAYPOINT or
        DO_CHANGE_SPEED, an unsupported frame or value, or no waypoint at all.
    """
    speed = float(default_speed_mps)
    kinds: list[bool] = []  # True: global waypoint
    a: list[float] = []
    b: list[float] = []
    speeds: list[float] = []
    radii: list[float | None] = []
    seqs: list[int] = []
    for item in items:
        result = accept_item(item)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            name = mavlink2.enums["MAV_MISSION_RESULT"][result].name
            raise ValueError(f"mission item {item.seq} (command {item.command}, frame {item.frame}): {name}")
        if item.command == _SPEED:
            if item.param2 != _NO_CHANGE:
                speed = item.param2
            continue
        is_global = item.frame in _GLOBAL
        scale = 1e7 if is_global else 1e4
        kinds.append(is_global)
        a.append(item.x / scale)
        b.append(item.y / scale)
        speeds.append(speed)
        radii.append(item.param2 if item.param2 > 0 else None)
        seqs.append(item.seq)
    if not seqs:
        raise ValueError("the mission has no NAV_WAYPOINT item")
    north = np.array(a, dtype=float)
    east = np.array(b, dtype=float)
    g = np.array(kinds, dtype=bool)
    if g.any():
        # one vectorised call, as Mission.waypoints_ne() makes, so both give the same floats
        n_g, e_g = geo.ned_from_geodetic(north[g], east[g], origin_lat_deg, origin_lon_deg)
        north[g], east[g] = n_g, e_g
    return Route(np.column_stack((north, east)), tuple(speeds), tuple(radii), tuple(seqs))


def _finite(v: float) -> bool:
    return math.isfinite(v)


def accept_item(item: MissionItem) -> int:
    """Whether uvpilot can fly an uploaded item; a MAV_MISSION_RESULT.

    ACCEPTED for NAV_WAYPOINT in GLOBAL_INT / GLOBAL_RELATIVE_ALT_INT /
    LOCAL_NED and for DO_CHANGE_SPEED (any frame: it has no position).
    Otherwise MAV_MISSION_UNSUPPORTED (other commands or mission types),
    MAV_MISSION_UNSUPPORTED_FRAME, or MAV_MISSION_INVALID_PARAMn for NaN or
    out-of-range values:

    - NAV_WAYPOINT: param1 hold time finite >= 0; param2 acceptance radius finite
      >= 0; param3 pass radius finite; param4 yaw finite or NaN ("unchanged");
      |lat| <= 90 deg, |lon| <= 180 deg in global frames; z finite.
    - DO_CHANGE_SPEED: param1 speed type 0 (air/through-water) or 1 (ground);
      param2 > 0 and finite, or -1 (no change); param3 throttle -2, -1 or in [0, 100].
    """
    if item.mission_type != mavlink2.MAV_MISSION_TYPE_MISSION:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.command == _SPEED:
        if item.param1 not in (SPEED_TYPE_AIR, SPEED_TYPE_GROUND):
            return mavlink2.MAV_MISSION_INVALID_PARAM1
        if not (item.param2 == _NO_CHANGE or (_finite(item.param2) and item.param2 > 0)):
            return mavlink2.MAV_MISSION_INVALID_PARAM2
        if not (item.param3 in (-2.0, -1.0) or 0.0 <= item.param3 <= 100.0):
            return mavlink2.MAV_MISSION_INVALID_PARAM3
        return mavlink2.MAV_MISSION_ACCEPTED
    if item.command != _WP:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.frame not in WAYPOINT_FRAMES:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if not (_finite(item.param1) and item.param1 >= 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM1
    if not (_finite(item.param2) and item.param2 >= 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM2
    if not _finite(item.param3):
        return mavlink2.MAV_MISSION_INVALID_PARAM3
    if math.isinf(item.param4):
        return mavlink2.MAV_MISSION_INVALID_PARAM4
    if item.frame in _GLOBAL:
        if abs(item.x) > 900_000_000:
            return mavlink2.MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > 1_800_000_000:
            return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    if not _finite(item.z):
        return mavlink2.MAV_MISSION_INVALID_PARAM7
    return mavlink2.MAV_MISSION_ACCEPTED
