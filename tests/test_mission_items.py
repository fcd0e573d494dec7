"""MissionItem encoding, Mission <-> items conversion and the upload check."""

from __future__ import annotations

import dataclasses
import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.mission_item import ItemEncodingError, MissionItem
from uvpilot.mavlink.mission_items import (UploadCheck, accept_home_item, accept_item, check_sequence, flight_order,
                                           home_item_of, home_position_item, items_to_route, mission_to_items,
                                           waypoint_seqs)
from uvpilot.loading.missions import parse_mission
from uvpilot.models.signals import to_f32

ACC = mavlink2.MAV_MISSION_ACCEPTED
WP = mavlink2.MAV_CMD_NAV_WAYPOINT
SPEED = mavlink2.MAV_CMD_DO_CHANGE_SPEED

LOCAL_YAML = """
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
waypoints:
  - [40.1234, 24.0]
  - {north_m: 30, east_m: 90.5, acceptance_radius_m: 3, speed_mps: 1.1}
  - [-12.5, 60.25]
  - {north_m: 0, east_m: 0, speed_mps: 0.8}
  - {north_m: 5, east_m: 5, speed_mps: 0.8}
"""

GLOBAL_YAML = """
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4}
speed_mps: 1.1
waypoints:
  - [31.3004, 121.4003]
  - {lat_deg: 31.3010, lon_deg: 121.4011, speed_mps: 0.7, acceptance_radius_m: 3.3}
  - [31.30021234, 121.40190001]
"""


def item(seq: int = 0, frame: int = mavlink2.MAV_FRAME_GLOBAL_INT, command: int = WP, **kw: float) -> MissionItem:
    fields = dict(current=0, autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=math.nan,
                  x=313000000, y=1214000000, z=0.0)
    fields.update(kw)
    return MissionItem(seq, frame, command, **fields)  # type: ignore[arg-type]


# ----------------------------------------------------------------- MissionItem
def test_item_rounds_floats_to_float32_and_nan_equals_nan() -> None:
    a = item(param2=1.1)
    assert a.param2 == 1.100000023841858  # nearest float32 to 1.1
    b = MissionItem.from_msg(a.to_msg(1, 1))
    assert b == a and hash(b) == hash(a) and math.isnan(b.param4)
    assert item(param2=1.2) != a
    zero, minus_zero = item(param3=0.0), item(param3=-0.0)
    assert zero == minus_zero and hash(zero) == hash(minus_zero)


@pytest.mark.parametrize("field, value", [("seq", -1), ("seq", 65536), ("frame", 256), ("x", 2**31),
                                          ("y", 1.5), ("current", True)])
def test_item_rejects_values_outside_wire_types(field: str, value: object) -> None:
    kw = dataclasses.asdict(item())
    kw[field] = value
    with pytest.raises(ValueError, match=field):
        MissionItem(**kw)


def test_from_float_mission_item_encodes_by_frame() -> None:
    glob = mavlink2.MAVLink_mission_item_message(1, 1, 3, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT, WP, 0, 1,
                                                 0.0, 2.0, 0.0, 0.0, 31.25, -121.5, 4.0)
    it = MissionItem.from_msg(glob)
    # a float global frame becomes its _INT twin with x, y = deg * 1e7
    assert (it.frame, it.x, it.y, it.z) == (mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 312500000, -1215000000, 4.0)
    loc = mavlink2.MAVLink_mission_item_message(1, 1, 0, mavlink2.MAV_FRAME_LOCAL_NED, WP, 0, 1,
                                                0.0, 0.0, 0.0, 0.0, 12.5, -0.25, 0.0)
    it = MissionItem.from_msg(loc)
    assert (it.frame, it.x, it.y) == (mavlink2.MAV_FRAME_LOCAL_NED, 125000, -2500)  # m * 1e4
    back = it.to_float_msg(1, 1)
    assert (back.x, back.y, back.frame) == (12.5, -0.25, mavlink2.MAV_FRAME_LOCAL_NED)


@pytest.mark.parametrize("sent, stored", [(mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT,
                                           mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT),
                                          (mavlink2.MAV_FRAME_GLOBAL, mavlink2.MAV_FRAME_GLOBAL_INT),
                                          (mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                           mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)])
def test_mission_item_int_in_a_plain_global_frame_is_stored_as_its_int_twin(sent: int, stored: int) -> None:
    """MAVProxy sends Mission Planner's frame-3 rows as MISSION_ITEM_INT frame 3 (x, y still deg * 1e7)."""
    msg = mavlink2.MAVLink_mission_item_int_message(1, 1, 1, sent, WP, 0, 1, 0.0, 0.0, 0.0, 0.0,
                                                    312500000, -1215000000, 0.0)
    it = MissionItem.from_msg(msg)
    assert (it.frame, it.x, it.y) == (stored, 312500000, -1215000000)
    assert accept_item(it) == mavlink2.MAV_MISSION_ACCEPTED


@pytest.mark.parametrize("x, y, result", [(math.nan, 0.0, mavlink2.MAV_MISSION_INVALID_PARAM5_X),
                                          (0.0, math.inf, mavlink2.MAV_MISSION_INVALID_PARAM6_Y),
                                          (300.0, 0.0, mavlink2.MAV_MISSION_INVALID_PARAM5_X)])
def test_from_float_item_with_unencodable_position(x: float, y: float, result: int) -> None:
    # 300 deg * 1e7 = 3e9 > int32 max 2147483647
    msg = mavlink2.MAVLink_mission_item_message(1, 1, 0, mavlink2.MAV_FRAME_GLOBAL, WP, 0, 1,
                                                0.0, 0.0, 0.0, 0.0, x, y, 0.0)
    with pytest.raises(ItemEncodingError) as err:
        MissionItem.from_msg(msg)
    assert err.value.result == result


# ----------------------------------------------------------------- Mission -> items
def test_local_mission_layout() -> None:
    m = parse_mission(LOCAL_YAML, "<local>")
    items = mission_to_items(m, home_item=False)
    rows = [(it.seq, it.command, it.frame, it.current, it.param1, it.param2, it.x, it.y) for it in items]
    L, M = mavlink2.MAV_FRAME_LOCAL_NED, mavlink2.MAV_FRAME_MISSION
    assert rows == [
        (0, SPEED, M, 1, 1.0, 1.5, 0, 0),                   # mission speed, ground speed type
        (1, WP, L, 0, 0.0, 0.0, 401234, 240000),            # 40.1234 m * 1e4
        (2, SPEED, M, 0, 1.0, to_f32(1.1), 0, 0),              # own speed for the next leg
        (3, WP, L, 0, 0.0, 3.0, 300000, 905000),            # acceptance radius 3 m
        (4, SPEED, M, 0, 1.0, 1.5, 0, 0),                   # back to the mission speed
        (5, WP, L, 0, 0.0, 0.0, -125000, 602500),
        (6, SPEED, M, 0, 1.0, to_f32(0.8), 0, 0),
        (7, WP, L, 0, 0.0, 0.0, 0, 0),
        (8, SPEED, M, 0, 1.0, to_f32(0.8), 0, 0),              # own speed given again: written again
        (9, WP, L, 0, 0.0, 0.0, 50000, 50000),
    ]
    assert all(it.param3 == -1.0 for it in items if it.command == SPEED)  # throttle unchanged
    assert all(accept_item(it) == ACC for it in items)
    assert waypoint_seqs(m, home_item=False) == (1, 3, 5, 7, 9)


@pytest.mark.parametrize("home_item", [True, False], ids=["ardupilot", "px4"])
@pytest.mark.parametrize("text", [LOCAL_YAML, GLOBAL_YAML], ids=["local", "global"])
def test_items_to_route_inverts_mission_to_items_exactly(text: str, home_item: bool) -> None:
    m = parse_mission(text, "<m>")
    items = mission_to_items(m, home_item=home_item)
    route = items_to_route(items, m.home.lat_deg, m.home.lon_deg, default_speed_mps=9.0, home_item=home_item)
    # Mission.route() numbers waypoints 0..N-1; the MAVLink items put speed changes (and the home) in between
    assert route == dataclasses.replace(m.route(), mission_seq=waypoint_seqs(m, home_item=home_item))
    assert (items[0].command == mavlink2.MAV_CMD_NAV_WAYPOINT) == home_item  # ArduPilot's home, never flown


def test_global_items_use_degE7_and_the_flat_earth_map() -> None:
    m = parse_mission(GLOBAL_YAML, "<g>")
    items = mission_to_items(m, home_item=False)
    wps = [it for it in items if it.command == WP]
    assert [(it.frame, it.x, it.y) for it in wps] == [
        (mavlink2.MAV_FRAME_GLOBAL_INT, 313004000, 1214003000),
        (mavlink2.MAV_FRAME_GLOBAL_INT, 313010000, 1214011000),
        (mavlink2.MAV_FRAME_GLOBAL_INT, 313002123, 1214019000),  # 31.30021234 -> 1e-7 deg resolution
    ]
    # at the equator 1e-3 deg of latitude is R_M(0) = a (1 - e^2) = 6335439.327 m times 1.7453293e-5 rad = 110.574276 m
    one = [item(0, x=10000, y=0)]
    route = items_to_route(one, 0.0, 0.0, 1.0, home_item=False)
    assert route.waypoints_ne[0, 0] == pytest.approx(110.574276, abs=1e-6)
    assert route.waypoints_ne[0, 1] == 0.0


def test_items_to_route_speeds_and_defaults() -> None:
    items = [
        item(0, mavlink2.MAV_FRAME_LOCAL_NED, x=10000, y=0),                       # default speed
        item(1, mavlink2.MAV_FRAME_MISSION, SPEED, param1=1.0, param2=2.0, param3=-1.0, x=0, y=0),
        item(2, mavlink2.MAV_FRAME_LOCAL_NED, x=20000, y=0, param2=4.0),
        item(3, mavlink2.MAV_FRAME_MISSION, SPEED, param1=1.0, param2=-1.0, param3=50.0, x=0, y=0),
        item(4, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, x=0, y=0),             # -1: speed unchanged
    ]
    route = items_to_route(items, 0.0, 0.0, default_speed_mps=0.75, home_item=False)
    assert route.speeds_mps == (0.75, 2.0, 2.0)
    assert route.acceptance_radii_m == (None, 4.0, None)
    assert route.mission_seq == (0, 2, 4)
    assert route.waypoints_ne.tolist() == [[1.0, 0.0], [2.0, 0.0], [0.0, 0.0]]


@pytest.mark.parametrize("bad, match", [
    (item(2, command=mavlink2.MAV_CMD_NAV_LOITER_UNLIM), "item 2 .*UNSUPPORTED"),
    (item(2, frame=mavlink2.MAV_FRAME_GLOBAL), "item 2 .*UNSUPPORTED_FRAME"),
    (item(2, frame=mavlink2.MAV_FRAME_MISSION, command=SPEED, param1=1.0, param2=0.0, param3=-1.0), "item 2 .*PARAM2"),
])
def test_items_to_route_names_the_bad_item(bad: MissionItem, match: str) -> None:
    items = [item(0), item(1), bad]
    with pytest.raises(ValueError, match=match):
        items_to_route(items, 31.3, 121.4, 1.0, home_item=False)


def test_items_to_route_needs_a_waypoint() -> None:
    with pytest.raises(ValueError, match="no NAV_WAYPOINT"):
        items_to_route([item(0, mavlink2.MAV_FRAME_MISSION, SPEED, param1=1.0, param2=2.0, param3=-1.0)],
                       0.0, 0.0, 1.0, home_item=False)


# ----------------------------------------------------------------- accept_item
G, R, L = (mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink2.MAV_FRAME_LOCAL_NED)


@pytest.mark.parametrize("it, expected", [
    (item(frame=G), ACC),
    (item(frame=R, param2=5.0, param4=0.0), ACC),
    (item(frame=R, param2=5.0, param4=90.0), mavlink2.MAV_MISSION_INVALID_PARAM4),  # a boat cannot hold a yaw
    (item(param3=2.0), mavlink2.MAV_MISSION_INVALID_PARAM3),  # pass radius not flown
    (item(frame=L, x=-2**31, y=2**31 - 1), ACC),                      # any int32 in a local frame
    (item(frame=mavlink2.MAV_FRAME_GLOBAL), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(frame=mavlink2.MAV_FRAME_LOCAL_ENU), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(command=mavlink2.MAV_CMD_NAV_LAND), mavlink2.MAV_MISSION_UNSUPPORTED),
    (item(mission_type=mavlink2.MAV_MISSION_TYPE_FENCE), mavlink2.MAV_MISSION_UNSUPPORTED),
    (item(param1=math.nan), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(param1=-1.0), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(param2=-0.5), mavlink2.MAV_MISSION_INVALID_PARAM2),
    (item(param3=math.inf), mavlink2.MAV_MISSION_INVALID_PARAM3),
    (item(param4=-math.inf), mavlink2.MAV_MISSION_INVALID_PARAM4),
    (item(x=900_000_001), mavlink2.MAV_MISSION_INVALID_PARAM5_X),     # 90.0000001 deg
    (item(y=-1_800_000_001), mavlink2.MAV_MISSION_INVALID_PARAM6_Y),
    (item(z=math.nan), mavlink2.MAV_MISSION_INVALID_PARAM7),
    (item(frame=mavlink2.MAV_FRAME_MISSION, command=SPEED, param1=1.0, param2=1.5, param3=-1.0), ACC),
    (item(frame=G, command=SPEED, param1=0.0, param2=-1.0, param3=40.0), ACC),
    (item(command=SPEED, param1=2.0, param2=1.5, param3=-1.0), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(command=SPEED, param1=1.0, param2=math.nan, param3=-1.0), mavlink2.MAV_MISSION_INVALID_PARAM2),
    (item(command=SPEED, param1=1.0, param2=1.0, param3=101.0), mavlink2.MAV_MISSION_INVALID_PARAM3),
])
def test_accept_item(it: MissionItem, expected: int) -> None:
    assert accept_item(it) == expected


# ----------------------------------------------------------------- loiter, RTL, DO_JUMP
LOITER = mavlink2.MAV_CMD_NAV_LOITER_TIME
RTL = mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH
JUMP = mavlink2.MAV_CMD_DO_JUMP
L = mavlink2.MAV_FRAME_LOCAL_NED
M = mavlink2.MAV_FRAME_MISSION


def wp(seq: int, n_m: float, e_m: float, **kw: float) -> MissionItem:
    return item(seq, L, WP, x=int(round(n_m * 1e4)), y=int(round(e_m * 1e4)), **kw)


def jump(seq: int, target: int, repeat: int) -> MissionItem:
    return item(seq, M, JUMP, param1=float(target), param2=float(repeat), param4=0.0, x=0, y=0)


@pytest.mark.parametrize("it, expected", [
    (item(command=LOITER, param1=20.0, param3=-4.0, param4=0.0), ACC),
    (item(command=LOITER, param1=-1.0), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(command=LOITER, param1=math.nan), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(command=LOITER, param1=5.0, param2=0.5), mavlink2.MAV_MISSION_INVALID_PARAM2),
    (item(command=LOITER, param1=5.0, param3=math.nan), mavlink2.MAV_MISSION_INVALID_PARAM3),
    (item(frame=M, command=LOITER, param1=5.0), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (item(frame=M, command=RTL, x=0, y=0), ACC),
    (jump(3, 1, 2), ACC),
    (jump(3, 1, -1), mavlink2.MAV_MISSION_INVALID_PARAM2),   # forever: refused, see the module docstring
    (jump(3, 1, 1.5), mavlink2.MAV_MISSION_INVALID_PARAM2),  # type: ignore[arg-type]
    (jump(3, -2, 1), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(frame=M, command=JUMP, param1=math.nan, param2=1.0), mavlink2.MAV_MISSION_INVALID_PARAM1),
    (item(command=mavlink2.MAV_CMD_NAV_LOITER_UNLIM), mavlink2.MAV_MISSION_UNSUPPORTED),
    (item(command=mavlink2.MAV_CMD_DO_SET_SERVO), mavlink2.MAV_MISSION_UNSUPPORTED),
])
def test_accept_new_items(it: MissionItem, expected: int) -> None:
    assert accept_item(it) == expected


def test_do_jump_expansion_by_hand() -> None:
    # 0 speed 1.0, 1 wp A, 2 wp B, 3 jump->1 x2, 4 wp C: A B A B A B C (body flown 2 + 1 times)
    items = [item(0, M, SPEED, param1=1.0, param2=1.0, param3=-1.0, x=0, y=0),
             wp(1, 10, 0), wp(2, 10, 10), jump(3, 1, 2), wp(4, 0, 10)]
    route = items_to_route(items, 0.0, 0.0, 1.5, home_item=False)
    assert route.mission_seq == (1, 2, 1, 2, 1, 2, 4)
    assert route.waypoints_ne.tolist() == [[10, 0], [10, 10]] * 3 + [[0, 10]]
    assert route.speeds_mps == (1.0,) * 7
    # starting at item 2 (DO_SET_MISSION_CURRENT 2): B, then the jump still runs twice
    assert items_to_route(items, 0.0, 0.0, 1.5, first_seq=2, home_item=False).mission_seq == (2, 1, 2, 1, 2, 4)


def test_nested_jumps_keep_their_counters_as_ardupilot_does() -> None:
    # 0 A, 1 B, 2 jump->1 x1, 3 jump->0 x1: A B B | A B (inner exhausted) = A B B A B
    items = [wp(0, 10, 0), wp(1, 20, 0), jump(2, 1, 1), jump(3, 0, 1)]
    assert items_to_route(items, 0.0, 0.0, 1.5, home_item=False).mission_seq == (0, 1, 1, 0, 1)


def test_loiter_and_rtl_items_to_route() -> None:
    items = [wp(0, 10, 0, param1=3.0), item(1, L, LOITER, param1=20.0, param3=-4.0, param4=0.0, x=200000, y=0),
             item(2, M, RTL, x=0, y=0)]
    route = items_to_route(items, 0.0, 0.0, 1.5, home_ne=(1.0, -2.0), home_item=False)
    assert route.mission_seq == (0, 1, 2) and route.hold_at_end
    assert route.loiter_s == (3.0, 20.0, 0.0)
    assert route.acceptance_radii_m == (None, 4.0, None)
    assert route.waypoints_ne[-1].tolist() == [1.0, -2.0]
    with pytest.raises(ValueError, match="item 2: NAV_RETURN_TO_LAUNCH needs a home"):
        items_to_route(items, 0.0, 0.0, 1.5, home_item=False)


def _check(items: list[MissionItem]) -> int:
    """The daemon's check, item by item as the mission server calls it, with the count announced."""
    check = UploadCheck(home_item=False)
    count = mavlink2.MAVLink_mission_count_message(1, 1, len(items), 0)
    count._header.srcSystem, count._header.srcComponent = 255, 190
    check.note(count, 255, 190)
    msg = mavlink2.MAVLink_mission_item_int_message(1, 1, 0, 0, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0)
    check.note(msg, 255, 190)
    for it in items:
        result = check(it)
        if result != ACC:
            return result
    return ACC


@pytest.mark.parametrize("items, expected", [
    ([wp(0, 10, 0), wp(1, 20, 0), jump(2, 0, 2)], ACC),
    ([wp(0, 10, 0), jump(1, 1, 2)], mavlink2.MAV_MISSION_INVALID_SEQUENCE),               # to itself
    ([wp(0, 10, 0), jump(1, 5, 1), wp(2, 20, 0)], mavlink2.MAV_MISSION_INVALID_SEQUENCE),  # past the end
    ([wp(0, 10, 0), jump(1, 2, 1), wp(2, 20, 0)], ACC),                                    # forward skip
    ([item(0, M, SPEED, param1=1.0, param2=1.0, param3=-1.0, x=0, y=0), wp(1, 5, 0),
      item(2, M, SPEED, param1=1.0, param2=2.0, param3=-1.0, x=0, y=0), jump(3, 2, 3)],
     mavlink2.MAV_MISSION_INVALID_SEQUENCE),                                               # a loop of no waypoint
    ([wp(0, 10, 0), item(1, M, RTL, x=0, y=0), wp(2, 20, 0)], mavlink2.MAV_MISSION_INVALID_SEQUENCE),
    ([wp(0, 10, 0), jump(1, 0, 9_999), jump(2, 0, 2)], mavlink2.MAV_MISSION_NO_SPACE),     # 30000 waypoints
])
def test_whole_mission_rules_at_upload(items: list[MissionItem], expected: int) -> None:
    assert _check(items) == expected


def test_a_bad_upload_over_the_protocol_keeps_the_previous_mission() -> None:
    from uvpilot.mavlink.mission_protocol import MissionClient, MissionServer
    check = UploadCheck(home_item=False)
    server = MissionServer(1, 1, check)
    old = [wp(0, 10, 0), wp(1, 20, 0)]
    server.seed(old)

    def run(client: MissionClient, first: list) -> None:  # type: ignore[type-arg]
        pending, t = list(first), 0.0
        while pending and not client.done:
            msg = pending.pop(0)
            packed = msg.pack(mavlink2.MAVLink(None, srcSystem=255, srcComponent=190))
            decoded = mavlink2.MAVLink(None).decode(bytearray(packed))
            if decoded.get_type().startswith("MISSION_") and decoded.target_system == 1:
                check.note(decoded, 255, 190)
                pending += server.handle(decoded, t, 255, 190)
            else:
                pending += client.handle(decoded, t, 1, 1)
            t += 0.01

    for bad, result in [([wp(0, 1, 1), wp(1, 2, 2), jump(2, 7, 1)], mavlink2.MAV_MISSION_INVALID_SEQUENCE),
                        ([wp(0, 1, 1), item(1, L, LOITER, param1=-5.0, x=0, y=0)], mavlink2.MAV_MISSION_INVALID_PARAM1),
                        ([wp(0, 1, 1), item(1, L, mavlink2.MAV_CMD_NAV_LOITER_TURNS)], mavlink2.MAV_MISSION_UNSUPPORTED)]:
        client = MissionClient(1, 1, system_id=255, component_id=190)
        run(client, client.start_upload(bad, 0.0))
        assert client.result == result
        down = MissionClient(1, 1, system_id=255, component_id=190)
        run(down, down.start_download(0.0))
        # the download marks the current item (0); otherwise the old mission, unchanged
        assert down.result == ACC and list(down.items) == [dataclasses.replace(old[0], current=1), old[1]]


# ------------------------------------------------------------------ ArduPilot's home item 0
def _wp(seq: int, north_m: float) -> MissionItem:
    return MissionItem(seq, mavlink2.MAV_FRAME_LOCAL_NED, WP, 0, 1, 0.0, 0.0, 0.0, math.nan, int(north_m * 1e4), 0, 0.0)


def _jump(seq: int, target: int, repeat: int) -> MissionItem:
    return MissionItem(seq, mavlink2.MAV_FRAME_MISSION, mavlink2.MAV_CMD_DO_JUMP, 0, 1, float(target), float(repeat),
                       0.0, 0.0, 0, 0, 0.0)


def test_the_mode_encoding_chooses_the_convention() -> None:
    assert home_item_of("ardupilot") and not home_item_of("px4")


def test_mission_to_items_puts_the_home_first_in_ardupilots_convention() -> None:
    m = parse_mission(GLOBAL_YAML, "<g>")
    with_home, plain = mission_to_items(m), mission_to_items(m, home_item=False)
    home = with_home[0]
    # 31.3 deg * 1e7, 121.4 deg * 1e7; current, as ArduPilot marks its home row
    assert (home.seq, home.command, home.frame, home.current, home.x, home.y, home.z) == \
        (0, WP, mavlink2.MAV_FRAME_GLOBAL_INT, 1, 313_000_000, 1_214_000_000, float(m.home.alt_m))
    # the rest is the plain layout one seq on, no longer current
    assert len(with_home) == len(plain) + 1 and with_home[1].current == 0
    assert all((a.command, a.x, a.y, a.param2, a.seq) == (b.command, b.x, b.y, b.param2, b.seq + 1)
               for a, b in zip(with_home[1:], plain))
    assert waypoint_seqs(m) == tuple(q + 1 for q in waypoint_seqs(m, home_item=False))


def test_the_home_item_is_never_flown_and_a_jump_to_it_lands_on_item_1() -> None:
    items = [home_position_item(31.3, 121.4, 5.0), _wp(1, 10.0), _wp(2, 20.0), _jump(3, 0, 1)]
    assert flight_order(items) == [1, 2, 1, 2]  # the body flown twice, the home never
    assert flight_order(items, home_item=False) == [0, 1, 2, 0, 1, 2]
    route = items_to_route(items, 31.3, 121.4, 1.5)
    assert route.mission_seq == (1, 2, 1, 2) and route.waypoints_ne[:, 0].tolist() == [10.0, 20.0, 10.0, 20.0]
    # a jump to the home with nothing flown between: a jump to itself
    assert check_sequence([items[0], _jump(1, 0, 2)]) == mavlink2.MAV_MISSION_INVALID_SEQUENCE
    with pytest.raises(ValueError, match="no NAV_WAYPOINT"):
        items_to_route(items[:1], 31.3, 121.4, 1.5)  # home only: nothing to fly


@pytest.mark.parametrize("item, result", [
    (home_position_item(31.3, 121.4, 5.0), ACC),
    (home_position_item(0.0, 0.0, 0.0), ACC),  # MAVProxy's home row before it knows a home
    # MAVSDK's first waypoint (PX4's convention): a home is above sea level, so refused, not taken for one
    (MissionItem(0, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, WP, 1, 1, 0.0, 0.0, 0.0, 0.0, 1, 2, 0.0),
     mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (MissionItem(0, mavlink2.MAV_FRAME_MISSION, SPEED, 0, 1, 1.0, 1.5, -1.0, 0.0, 0, 0, 0.0),
     mavlink2.MAV_MISSION_UNSUPPORTED),  # a PX4-convention first item: refused, not silently dropped
    (MissionItem(0, mavlink2.MAV_FRAME_LOCAL_NED, WP, 0, 1, 0.0, 0.0, 0.0, 0.0, 10, 0, 0.0),
     mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (MissionItem(0, mavlink2.MAV_FRAME_GLOBAL_INT, WP, 0, 1, 0.0, 0.0, 0.0, 0.0, 900_000_001, 0, 0.0),
     mavlink2.MAV_MISSION_INVALID_PARAM5_X),
    (MissionItem(0, mavlink2.MAV_FRAME_GLOBAL_INT, WP, 0, 1, 0.0, 0.0, 0.0, 0.0, 0, 0, math.inf),
     mavlink2.MAV_MISSION_INVALID_PARAM7),
])
def test_accept_home_item(item: MissionItem, result: int) -> None:
    assert accept_home_item(item) == result
    assert UploadCheck()(item) == result  # the daemon's check judges item 0 as a home
