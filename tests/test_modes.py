"""Custom-mode numbering: ArduPilot Rover's and PX4's tables, written out by hand.

Rover's numbers are ArduPilot's ``mode.h`` (MANUAL 0, ACRO 1, STEERING 3, HOLD 4,
LOITER 5, FOLLOW 6, SIMPLE 7, AUTO 10, RTL 11, SMART_RTL 12, GUIDED 15), the table
pymavlink's ``mode_mapping_rover`` holds. PX4's custom mode is ``main << 16 | sub << 24``
with main modes MANUAL 1, ALTCTL 2, POSCTL 3, AUTO 4, ACRO 5, OFFBOARD 6, STABILIZED 7
and AUTO sub modes READY 1, TAKEOFF 2, LOITER 3, MISSION 4, RTL 5, LAND 6, FOLLOW_TARGET 8.
"""

from __future__ import annotations

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.configs import parse_config
from uvpilot.errors import ConfigError
from uvpilot.vehicles.modes import MODE_ENCODINGS, Mode, decode_set_mode, encode_custom_mode
from uvpilot.vehicles.registry import vehicle_kind

COPTER_TABLE, ROVER_TABLE = vehicle_kind("quadrotor").modes, vehicle_kind("usv").modes

CUSTOM = 1  # MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, what MAVProxy puts in DO_SET_MODE param1
CUSTOM_ARMED = 1 | 128  # with MAV_MODE_FLAG_SAFETY_ARMED, as an armed client may send


@pytest.mark.parametrize("mode, ardupilot, px4", [
    (Mode.MANUAL, 0, 0x0001_0000),  # PX4 MANUAL: main 1
    (Mode.HOLD, 4, 0x0304_0000),  # AUTO (4) . LOITER (3)
    (Mode.AUTO, 10, 0x0404_0000),  # AUTO (4) . MISSION (4)
    (Mode.RTL, 11, 0x0504_0000),  # AUTO (4) . RTL (5)
    (Mode.GUIDED, 15, 0x0006_0000),  # OFFBOARD: main 6
    (Mode.FOLLOW, 6, 0x0804_0000),  # AUTO (4) . FOLLOW_TARGET (8)
])
def test_encode_in_both_tables(mode, ardupilot, px4):
    assert encode_custom_mode(mode, "ardupilot") == ardupilot
    assert encode_custom_mode(mode, "px4") == px4


def test_encode_rejects_an_unknown_encoding():
    with pytest.raises(ValueError, match="ardupilot, px4"):
        encode_custom_mode(Mode.HOLD, "qgc")


BOAT_MODES = [m for m in Mode if m != Mode.LAND]  # a boat has no LAND (test_land_is_a_quadrotors_mode_only)


@pytest.mark.parametrize("mode", BOAT_MODES)
def test_the_ardupilot_encoding_is_what_pymavlink_names_for_a_surface_boat(mode):
    # what MAVProxy prints for our HEARTBEAT: GENERIC autopilot, so Rover's table by MAV_TYPE
    names = mavutil.mode_mapping_bynumber(mavutil.mavlink.MAV_TYPE_SURFACE_BOAT)
    assert names[encode_custom_mode(mode, "ardupilot")] == mode.name


@pytest.mark.parametrize("mode", list(Mode))
def test_every_encoded_mode_decodes_back_as_a_packed_set_mode(mode):
    table = COPTER_TABLE if mode == Mode.LAND else ROVER_TABLE
    for encoding in MODE_ENCODINGS:
        assert decode_set_mode(CUSTOM, encode_custom_mode(mode, encoding, table), 0, table) == mode


@pytest.mark.parametrize("custom_mode, expected", [
    (0, Mode.MANUAL), (4, Mode.HOLD), (10, Mode.AUTO), (11, Mode.RTL), (15, Mode.GUIDED),
    (1, None),  # ACRO
    (3, None),  # STEERING
    (5, None),  # LOITER
    (6, Mode.FOLLOW),  # Rover's FOLLOW, although it is also PX4's main mode OFFBOARD
    (12, None),  # SMART_RTL
    (16, None),  # INITIALISING
])
def test_do_set_mode_with_sub_mode_zero_is_rover_numbering(custom_mode, expected):
    # MAVProxy's `mode AUTO`: DO_SET_MODE(param1 = 1, param2 = 10, param3 = 0)
    assert decode_set_mode(CUSTOM, custom_mode, 0) is expected


@pytest.mark.parametrize("main, sub, expected", [
    (4, 3, Mode.HOLD), (4, 4, Mode.AUTO), (4, 5, Mode.RTL),
    (4, 1, None),  # AUTO.READY
    (4, 2, None),  # AUTO.TAKEOFF
    (4, 6, None),  # AUTO.LAND
    (1, 4, None),  # a sub mode on MANUAL is not a PX4 mode
])
def test_do_set_mode_with_a_sub_mode_is_px4_main_and_sub(main, sub, expected):
    # MAVSDK's set mode: DO_SET_MODE(param1 = flags, param2 = main, param3 = sub)
    assert decode_set_mode(CUSTOM_ARMED, main, sub) is expected


def test_rover_hold_and_px4_auto_share_the_number_4_and_the_sub_mode_separates_them():
    assert decode_set_mode(CUSTOM, 4, 0) is Mode.HOLD  # Rover HOLD
    assert decode_set_mode(CUSTOM, 4, 4) is Mode.AUTO  # PX4 AUTO.MISSION
    assert decode_set_mode(CUSTOM, 4, 3) is Mode.HOLD  # PX4 AUTO.LOITER


@pytest.mark.parametrize("custom_mode, sub, expected", [
    (0x0404_0000, 0, Mode.AUTO), (0x0404_0000, 4, Mode.AUTO),  # param3 may repeat the packed sub mode
    (0x0404_0000, 3, None),  # a param3 that contradicts the packed value
    (0x0404_0001, 0, None),  # low 16 bits set: not PX4's packed form
    (0x0002_0000, 0, None),  # ALTCTL
    (0x0001_0000, 0, Mode.MANUAL), (0x0006_0000, 0, Mode.GUIDED),  # main-only modes, packed
])
def test_packed_px4_values(custom_mode, sub, expected):
    assert decode_set_mode(CUSTOM, custom_mode, sub) is expected


@pytest.mark.parametrize("base_mode, custom_mode, sub", [
    (0, 10, 0),  # no MAV_MODE_FLAG_CUSTOM_MODE_ENABLED: a standard-mode request
    (mavutil.mavlink.MAV_MODE_AUTO_ARMED, 10, 0),  # 220: auto flag, but no custom flag
    (CUSTOM, -1, 0), (CUSTOM, 1 << 32, 0), (CUSTOM, 4, 256), (CUSTOM, 4, -1),
])
def test_requests_that_name_no_mode_of_ours(base_mode, custom_mode, sub):
    assert decode_set_mode(base_mode, custom_mode, sub) is None


def _config(gcs: str) -> str:
    return f"""
vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:14550"}}
gcs: {gcs}
speed_mps: 1.5
"""


def test_config_mode_encoding_defaults_to_ardupilot_and_reads_px4():
    assert parse_config(_config('{url: "udpin:127.0.0.1:14560"}'), "t.yaml").mode_encoding == "ardupilot"
    cfg = parse_config(_config('{url: "udpin:127.0.0.1:14560", mode_encoding: px4}'), "t.yaml")
    assert cfg.mode_encoding == "px4"


def test_config_rejects_an_unknown_mode_encoding_with_its_line():
    with pytest.raises(ConfigError, match=r"t.yaml:5.*mode_encoding.*ardupilot, px4"):
        parse_config(_config('{url: "udpin:127.0.0.1:14560", mode_encoding: qgc}'), "t.yaml")


def test_the_autopilot_link_has_no_mode_encoding():
    with pytest.raises(ConfigError, match="mode_encoding"):
        parse_config(_config('{url: "udpin:127.0.0.1:14560"}').replace(
            '"udpin:127.0.0.1:14550"}', '"udpin:127.0.0.1:14550", mode_encoding: px4}'), "t.yaml")


# ---------------------------------------------------------------- quadrotor: ArduCopter's table
COPTER = {Mode.MANUAL: 0, Mode.AUTO: 3, Mode.GUIDED: 4, Mode.HOLD: 5, Mode.RTL: 6,
          Mode.LAND: 9}  # STABILIZE AUTO GUIDED LOITER RTL LAND


@pytest.mark.parametrize("mode, number", sorted(COPTER.items()))
def test_quadrotor_modes_use_arducopters_numbers_both_ways(mode, number):
    from pymavlink import mavutil

    assert encode_custom_mode(mode, "ardupilot", COPTER_TABLE) == number
    assert decode_set_mode(CUSTOM, number, 0, COPTER_TABLE) == mode
    # what MAVProxy would print for a GENERIC quadrotor: pymavlink's Copter names
    names = {Mode.MANUAL: "STABILIZE", Mode.AUTO: "AUTO", Mode.GUIDED: "GUIDED", Mode.HOLD: "LOITER", Mode.RTL: "RTL",
             Mode.LAND: "LAND"}
    assert mavutil.mode_mapping_bynumber(mavlink2.MAV_TYPE_QUADROTOR)[number] == names[mode]


def test_quadrotor_reads_rovers_hold_number_as_copters_guided_and_px4_is_unchanged():
    assert decode_set_mode(CUSTOM, 4, 0, COPTER_TABLE) == Mode.GUIDED  # 4 is Copter's GUIDED, not Rover's HOLD
    assert decode_set_mode(CUSTOM, 10, 0, COPTER_TABLE) is None  # Rover's AUTO is Copter's AUTOTUNE: not ours
    assert encode_custom_mode(Mode.HOLD, "px4", COPTER_TABLE) == encode_custom_mode(Mode.HOLD, "px4", ROVER_TABLE)
    with pytest.raises(LookupError):
        vehicle_kind("blimp")


def test_land_is_a_quadrotors_mode_only():
    # PX4's AUTO (4) . LAND (6) packed, and ArduCopter's 9; a boat has no LAND (Rover's 9 is CIRCLE)
    assert encode_custom_mode(Mode.LAND, "px4", COPTER_TABLE) == 0x0604_0000
    assert decode_set_mode(CUSTOM, 0x0604_0000, 0, COPTER_TABLE) == Mode.LAND
    assert decode_set_mode(CUSTOM, 4, 6, COPTER_TABLE) == Mode.LAND  # MAVSDK's main + sub in param2, param3
    for enc in ("ardupilot", "px4"):
        with pytest.raises(ValueError, match="no mode LAND"):
            encode_custom_mode(Mode.LAND, enc, ROVER_TABLE)
    assert decode_set_mode(CUSTOM, 9, 0, ROVER_TABLE) is None
    assert decode_set_mode(CUSTOM, 0x0604_0000, 0, ROVER_TABLE) is None
    assert decode_set_mode(CUSTOM, 4, 6, ROVER_TABLE) is None
