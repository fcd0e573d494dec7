"""FENCE mission items: the checks an uploaded geofence must pass, and items <-> :class:`Geofence`.

The geofence travels as a mission of type MAV_MISSION_TYPE_FENCE made of these commands:

- MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001): one vertex; param1 = vertex count
  of its polygon, param2 = inclusion group;
- MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION (5002): one vertex; param1 = vertex count;
- MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION (5003): param1 = radius (m), param2 = inclusion group;
- MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION (5004): param1 = radius (m);
- MAV_CMD_NAV_FENCE_RETURN_POINT (5000): at most one; kept with the fence, but uvpilot's
  return flies home, not to it.

A polygon is ``param1`` consecutive vertex items of one command, count, group and frame;
a polygon needs at least 3 vertices. x/y are latitude/longitude (degrees * 1e7) in the
global frames or north/east (metres * 1e4) in MAV_FRAME_LOCAL_NED.

References
----------
MAVLink mission protocol, "Mission Types", https://mavlink.io/en/services/mission.html;
MAV_CMD_NAV_FENCE_* in common.xml, https://mavlink.io/en/messages/common.html
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import geo
from uvpilot.guidance.geofence import CircleZone, Geofence, PolygonZone
from uvpilot.mavlink.mission_item import MissionItem

__all__ = [
    "FENCE_FRAMES", "POLYGON_COMMANDS", "CIRCLE_COMMANDS", "FENCE_COMMANDS",
    "check_fence_item", "check_fence", "needs_origin", "fence_from_items",
    "polygon_items", "circle_item",
]

_FENCE = mavlink2.MAV_MISSION_TYPE_FENCE
_ACCEPTED = mavlink2.MAV_MISSION_ACCEPTED
_POLY_IN = mavlink2.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
_POLY_EX = mavlink2.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
_CIRCLE_IN = mavlink2.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION
_CIRCLE_EX = mavlink2.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION
_RETURN = mavlink2.MAV_CMD_NAV_FENCE_RETURN_POINT

_GLOBAL = frozenset({mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT})
#: frames a fence item may use
FENCE_FRAMES = _GLOBAL | {mavlink2.MAV_FRAME_LOCAL_NED}
POLYGON_COMMANDS = frozenset({_POLY_IN, _POLY_EX})
CIRCLE_COMMANDS = frozenset({_CIRCLE_IN, _CIRCLE_EX})
FENCE_COMMANDS = POLYGON_COMMANDS | CIRCLE_COMMANDS | {_RETURN}


def _is_count(v: float) -> bool:
    return math.isfinite(v) and v == int(v)


def check_fence_item(item: MissionItem) -> int:
    """The MAV_MISSION_RESULT for one uploaded fence item on its own.

    UNSUPPORTED for a command that is not a fence command, UNSUPPORTED_FRAME for a frame
    outside :data:`FENCE_FRAMES`, INVALID_PARAM1 for a vertex count that is not an
    integer >= 3 or a radius that is not finite and > 0, INVALID_PARAM2 for an inclusion
    group that is not an integer >= 0, INVALID_PARAM5_X / PARAM6_Y for a latitude or
    longitude outside [-90, 90] / [-180, 180].
    """
    if item.command not in FENCE_COMMANDS:
        return mavlink2.MAV_MISSION_UNSUPPORTED
    if item.frame not in FENCE_FRAMES:
        return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    if item.frame in _GLOBAL:
        if abs(item.x) > 90 * 10**7:
            return mavlink2.MAV_MISSION_INVALID_PARAM5_X
        if abs(item.y) > 180 * 10**7:
            return mavlink2.MAV_MISSION_INVALID_PARAM6_Y
    if item.command in POLYGON_COMMANDS and not (_is_count(item.param1) and item.param1 >= 3):
        return mavlink2.MAV_MISSION_INVALID_PARAM1
    if item.command in CIRCLE_COMMANDS and not (math.isfinite(item.param1) and item.param1 > 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM1
    if item.command in (_POLY_IN, _CIRCLE_IN) and not (_is_count(item.param2) and item.param2 >= 0):
        return mavlink2.MAV_MISSION_INVALID_PARAM2
    return _ACCEPTED


def check_fence(items: Sequence[MissionItem]) -> tuple[int, str]:
    """(MAV_MISSION_RESULT, why) for a whole fence: every item, then the polygon runs.

    Each polygon must be exactly ``param1`` consecutive vertices of one command with the
    same count, group and frame (INVALID_PARAM1 otherwise, UNSUPPORTED_FRAME for mixed
    frames); a second return point is MAV_MISSION_INVALID.
    """
    for item in items:
        result = check_fence_item(item)
        if result != _ACCEPTED:
            return result, f"item {item.seq} refused"
    i, returns = 0, 0
    while i < len(items):
        first = items[i]
        if first.command == _RETURN:
            returns += 1
            if returns > 1:
                return mavlink2.MAV_MISSION_INVALID, f"item {first.seq}: a second return point"
        if first.command not in POLYGON_COMMANDS:
            i += 1
            continue
        n = int(first.param1)
        run = items[i:i + n]
        if len(run) < n:
            return mavlink2.MAV_MISSION_INVALID_PARAM1, f"item {first.seq}: polygon of {n} has {len(run)} vertices"
        for v in run:
            same_group = first.command != _POLY_IN or v.param2 == first.param2
            if v.command != first.command or v.param1 != first.param1 or not same_group:
                return mavlink2.MAV_MISSION_INVALID_PARAM1, f"item {v.seq}: not vertex of the polygon at {first.seq}"
            if v.frame != first.frame:
                return mavlink2.MAV_MISSION_UNSUPPORTED_FRAME, f"item {v.seq}: polygon frames differ"
        i += n
    return _ACCEPTED, ""


def needs_origin(items: Sequence[MissionItem]) -> bool:
    """True when some zone is in a global frame (its conversion needs the NED origin)."""
    return any(it.frame in _GLOBAL and it.command != _RETURN for it in items)


def _ne(item: MissionItem, origin: tuple[float, float] | None) -> tuple[float, float]:
    if item.frame in _GLOBAL:
        if origin is None:
            raise ValueError("a global-frame fence needs the NED origin")
        n, e = geo.ned_from_geodetic(item.x / 1e7, item.y / 1e7, origin[0], origin[1])
        return float(n), float(e)
    return item.x / 1e4, item.y / 1e4


def fence_from_items(items: Sequence[MissionItem], origin: tuple[float, float] | None = None) -> Geofence:
    """The zones of a checked fence (see :func:`check_fence`) in local NED about ``origin``.

    Raises
    ------
    ValueError
        If the fence does not pass :func:`check_fence`, or has a global zone and no origin.
    """
    result, why = check_fence(items)
    if result != _ACCEPTED:
        raise ValueError(f"invalid fence: {why}")
    zones: list[PolygonZone | CircleZone] = []
    i = 0
    while i < len(items):
        it = items[i]
        group = int(it.param2) if it.command in (_POLY_IN, _CIRCLE_IN) else 0
        if it.command in POLYGON_COMMANDS:
            n = int(it.param1)
            vertices = np.array([_ne(v, origin) for v in items[i:i + n]])
            zones.append(PolygonZone(vertices, inclusion=it.command == _POLY_IN, group=group))
            i += n
            continue
        if it.command in CIRCLE_COMMANDS:
            north, east = _ne(it, origin)
            zones.append(CircleZone(north, east, float(it.param1), inclusion=it.command == _CIRCLE_IN, group=group))
        i += 1
    return Geofence(tuple(zones))


def _xy(a: float, b: float, frame: int) -> tuple[int, int]:
    scale = 1e7 if frame in _GLOBAL else 1e4
    return int(round(a * scale)), int(round(b * scale))


def polygon_items(vertices: Sequence[tuple[float, float]], *, inclusion: bool, frame: int, first_seq: int,
                  group: int = 0) -> list[MissionItem]:
    """FENCE items of one polygon: vertices (lat, lon) in degrees or (north, east) in m by ``frame``."""
    cmd = _POLY_IN if inclusion else _POLY_EX
    out = []
    for k, (a, b) in enumerate(vertices):
        x, y = _xy(a, b, frame)
        out.append(MissionItem(first_seq + k, frame, cmd, 0, 1, float(len(vertices)),
                               float(group) if inclusion else 0.0, 0.0, 0.0, x, y, 0.0, _FENCE))
    return out


def circle_item(centre: tuple[float, float], radius_m: float, *, inclusion: bool, frame: int, seq: int,
                group: int = 0) -> MissionItem:
    """One FENCE circle item: centre (lat, lon) in degrees or (north, east) in m by ``frame``."""
    x, y = _xy(centre[0], centre[1], frame)
    return MissionItem(seq, frame, _CIRCLE_IN if inclusion else _CIRCLE_EX, 0, 1, float(radius_m),
                       float(group) if inclusion else 0.0, 0.0, 0.0, x, y, 0.0, _FENCE)
