"""Quadrotor missions: YAML parsing and its FILE:LINE errors, and MAVLink items with altitude."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import MissionError
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import (
    UploadCheck, accept_quad_item, items_to_quad_route, mission_to_items, waypoint_seqs,
)
from uvpilot.vehicles.quadrotor.schema import QuadSimSpec
from uvpilot.loading.missions import parse_mission

BASE = """\
vehicle: quadrotor
airframe: thesis-4.1
speed_mps: 0.8
takeoff: {altitude_m: 2}
guidance: {lookahead_m: 1.5, acceptance_radius_m: 0.4}
control: {law: quad-baseline}
waypoints:
  - [10, 0, 2]
  - {north_m: 10, east_m: 10, up_m: 2.3, loiter_s: 3, speed_mps: 0.5}
  - [0, 10, 1.1]
sim:
  start: {north_m: 1, east_m: 2, up_m: 0, heading_deg: 90}
  duration_s: 100
  faults: [{motor: rear, kind: loe, value: 0.3, start_s: 20}]
  battery: {start_v: 12.5, end_v: 11.7, start_s: 0, end_s: 60}
  payload: [{t_s: 10, mass_kg: 1.6}, {t_s: 30, mass_kg: 1.5}]
  disturbances: [{axis: east, force_n: 1, start_s: 40, end_s: 50}]
  noise: {variance: 0.0001, sample_s: 0.01}
"""


def test_quadrotor_mission_values():
    m = parse_mission(BASE, "q.yaml")
    assert m.kind.name == "quadrotor" and m.airframe == "thesis-4.1" and m.quad_law == "quad-baseline"
    assert m.takeoff_alt_m == 2.0
    assert m.reference.lookahead_m == 1.5 and m.reference.acceptance_radius_m == 0.4
    assert [w.up_m for w in m.waypoints] == [2.0, float(np.float32(2.3)), float(np.float32(1.1))]  # float32 z
    sim = m.sim
    assert isinstance(sim, QuadSimSpec)
    assert sim.dt_s == 0.01 and sim.start.heading_rad == pytest.approx(math.pi / 2)
    f = sim.faults[0]
    assert f.motor == "rear" and f.spec.actuator == "thrust" and f.spec.kind == "loe" and f.spec.value == 0.3
    assert sim.battery.effectiveness(60.0) == pytest.approx(0.8)  # 11.7 V: 80 % (4.4.5)
    assert [c.mass_kg for c in sim.payload] == [1.6, 1.5]  # total mass, as the boat's payload
    # east 1 N is -1 N on the model's y (north-west-up)
    assert sim.disturbances[0].force_n == (0.0, -1.0, 0.0)
    assert sim.noise.variance == 1e-4 and sim.noise.seed is None
    r = m.quad_route()
    assert r.kinds == ("takeoff", "waypoint", "waypoint", "waypoint")
    f32 = float(np.float32(0.8))  # speeds are float32 fields of DO_CHANGE_SPEED
    assert r.speeds_mps == (f32, f32, 0.5, f32)
    assert r.hover_s == (0.0, 0.0, 3.0, 0.0)


def test_simulated_payload_is_applied_as_mass_steps():
    from uvpilot.loading.catalogue import load_airframe
    from uvpilot.vehicles.quadrotor.plant import SimulatedQuadrotor

    m = parse_mission(BASE, "q.yaml")
    v = SimulatedQuadrotor(load_airframe("thesis-4.1"), m.sim)
    assert v.model.mass_kg(0.0) == pytest.approx(1.4)
    assert v.model.mass_kg(10.0) == pytest.approx(1.6)
    assert v.model.mass_kg(30.0) == pytest.approx(1.5)


@pytest.mark.parametrize("old,new,line,field,text", [
    ("  - [10, 0, 2]\n", "  - [10, 0]\n", 8, "waypoints[0]", "takes 3 numbers"),
    ("  - [0, 10, 1.1]\n", "  - [0, 10, -1]\n", 10, "waypoints[2].up_m", ">= 0"),
    ("airframe: thesis-4.1\n", "airframe: thesis-9\n", 2, "airframe", "not found"),
    ("airframe: thesis-4.1\n", "airframe: thesis-4.1\nvessel: thesis-3.1\n", 3, "vessel", "airframe"),
    ("takeoff: {altitude_m: 2}\n", "takeoff: {altitude_m: 0}\n", 4, "takeoff.altitude_m", "> 0"),
    ("control: {law: quad-baseline}\n", "control: {law: los-heading}\n", 6, "control.law", "quad-baseline"),
    ("motor: rear", "motor: middle", 14, "sim.faults[0].motor", "front"),
    ("kind: loe, value: 0.3", "kind: outage, value: 0.3", 14, "sim.faults[0].value", "no value"),
    ("axis: east", "axis: down", 17, "sim.disturbances[0].axis", "north, east, up"),
    ("end_s: 50}]", "end_s: 30}]", 17, "sim.disturbances[0].end_s", "end_s > start_s"),
    ("noise: {variance: 0.0001", "noise: {variance: -1", 18, "sim.noise.variance", ">= 0"),
    ("  duration_s: 100\n", "  duration_s: 100\n  dt_s: 0.0125\n", 14, "sim.dt_s", "milliseconds"),
    ("sim:\n", "return_to_launch: true\nland: true\nsim:\n", 12, "land", "either return_to_launch or land"),
])
def test_errors_name_file_line_and_field(old, new, line, field, text):
    assert old in BASE
    with pytest.raises(MissionError) as exc:
        parse_mission(BASE.replace(old, new, 1), "q.yaml")
    msg = str(exc.value)
    assert msg.startswith(f"q.yaml:{line}: {field}:"), msg
    assert text in msg


def test_usv_mission_refuses_quadrotor_keys():
    usv = "vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1\ntakeoff: {altitude_m: 2}\nwaypoints: [[1, 2]]\n"
    with pytest.raises(MissionError, match="q.yaml:4: takeoff: .*quadrotor"):
        parse_mission(usv, "q.yaml")


def _check_round_trip(m):
    items = mission_to_items(m, home_item=False)
    assert all(accept_quad_item(it) == mavlink2.MAV_MISSION_ACCEPTED for it in items)
    back = items_to_quad_route(items, m.home.lat_deg, m.home.lon_deg, 1.0, home_item=False)
    mine = m.quad_route()
    np.testing.assert_array_equal(back.points_neu, mine.points_neu)
    assert back.kinds == mine.kinds and back.speeds_mps == mine.speeds_mps
    assert back.acceptance_radii_m == mine.acceptance_radii_m and back.hover_s == mine.hover_s
    assert back.mission_seq == waypoint_seqs(m, home_item=False)
    return items


def test_items_round_trip_with_altitude_local():
    items = _check_round_trip(parse_mission(BASE, "q.yaml"))
    cmds = [it.command for it in items]
    assert cmds == [mavlink2.MAV_CMD_DO_CHANGE_SPEED, mavlink2.MAV_CMD_NAV_TAKEOFF, mavlink2.MAV_CMD_NAV_WAYPOINT,
                    mavlink2.MAV_CMD_DO_CHANGE_SPEED, mavlink2.MAV_CMD_NAV_LOITER_TIME,
                    mavlink2.MAV_CMD_DO_CHANGE_SPEED, mavlink2.MAV_CMD_NAV_WAYPOINT]
    assert all(it.frame == mavlink2.MAV_FRAME_LOCAL_NED for it in items if it.command != 178)
    assert items[1].z == -2.0 and items[2].z == -2.0  # LOCAL_NED z is down
    assert items[4].x == 100000 and items[4].z == -float(np.float32(2.3)) and items[4].param1 == 3.0


def test_items_round_trip_with_a_landing():
    m = parse_mission(BASE.replace("sim:\n", "land: true\nsim:\n"), "q.yaml")
    items = _check_round_trip(m)
    land = items[-1]
    assert land.command == mavlink2.MAV_CMD_NAV_LAND and (land.x, land.y, land.z) == (0, 0, 0.0)
    assert m.quad_route().kinds[-1] == "land" and m.quad_route().lands


def test_items_round_trip_with_altitude_global_and_rtl():
    text = BASE.replace("speed_mps: 0.8\n", "speed_mps: 0.8\nframe: global\nhome: {lat_deg: 31.3, lon_deg: 121.4}\n"
                        "return_to_launch: true\n")
    text = text.replace("[10, 0, 2]", "[31.3001, 121.4, 2]").replace(
        "{north_m: 10, east_m: 10,", "{lat_deg: 31.3001, lon_deg: 121.4001,").replace(
        "[0, 10, 1.1]", "[31.3, 121.4001, 1.1]")
    m = parse_mission(text, "q.yaml")
    items = _check_round_trip_rtl(m)
    wp = [it for it in items if it.command == mavlink2.MAV_CMD_NAV_WAYPOINT]
    assert all(it.frame == mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT for it in wp)
    assert wp[0].x == 313001000 and wp[0].z == 2.0  # relative altitude: z = up


def test_a_quadrotor_mission_with_the_home_item_flies_the_same_route():
    # ArduPilot's item 0 (home, MAV_FRAME_GLOBAL_INT, altitude above sea level) is judged as a home, not by the
    # quadrotor's rules (which refuse that frame), and never flown
    text = BASE.replace("speed_mps: 0.8\n", "speed_mps: 0.8\nframe: global\nhome: {lat_deg: 31.3, lon_deg: 121.4, "
                        "alt_m: 12}\nreturn_to_launch: true\n")
    text = text.replace("[10, 0, 2]", "[31.3001, 121.4, 2]").replace(
        "{north_m: 10, east_m: 10,", "{lat_deg: 31.3001, lon_deg: 121.4001,").replace(
        "[0, 10, 1.1]", "[31.3, 121.4001, 1.1]")
    m = parse_mission(text, "q.yaml")
    items = mission_to_items(m)
    assert (items[0].command, items[0].frame, items[0].x, items[0].y, items[0].z) == \
        (mavlink2.MAV_CMD_NAV_WAYPOINT, mavlink2.MAV_FRAME_GLOBAL_INT, 313000000, 1214000000, 12.0)
    assert accept_quad_item(items[0]) == mavlink2.MAV_MISSION_UNSUPPORTED_FRAME
    check = UploadCheck(accept_quad_item)
    assert all(check(it) == mavlink2.MAV_MISSION_ACCEPTED for it in items)
    back = items_to_quad_route(items, m.home.lat_deg, m.home.lon_deg, 1.0, home_ne=m.launch_ne())
    plain = items_to_quad_route(mission_to_items(m, home_item=False), m.home.lat_deg, m.home.lon_deg, 1.0,
                                home_ne=m.launch_ne(), home_item=False)
    np.testing.assert_array_equal(back.points_neu, plain.points_neu)
    assert back.mission_seq == tuple(q + 1 for q in plain.mission_seq) == waypoint_seqs(m)


def _check_round_trip_rtl(m):
    items = mission_to_items(m, home_item=False)
    back = items_to_quad_route(items, m.home.lat_deg, m.home.lon_deg, 1.0, home_ne=m.launch_ne(), home_item=False)
    mine = m.quad_route()
    np.testing.assert_array_equal(back.points_neu, mine.points_neu)
    assert back.kinds[-1] == "rtl" and back.hold_at_end and mine.hold_at_end
    # the return flies at the altitude of the point before it
    assert back.resolve(np.zeros(3))[-1, 2] == float(np.float32(1.1))
    return items


def _item(command, frame, z, **kw):
    base = dict(seq=0, frame=frame, command=command, current=0, autocontinue=1, param1=0.0, param2=0.0,
                param3=0.0, param4=math.nan, x=0, y=0, z=z)
    base.update(kw)
    return MissionItem(**base)


@pytest.mark.parametrize("item,result", [
    (_item(22, mavlink2.MAV_FRAME_LOCAL_NED, -2.0), mavlink2.MAV_MISSION_ACCEPTED),
    (_item(22, mavlink2.MAV_FRAME_LOCAL_NED, 2.0), mavlink2.MAV_MISSION_INVALID_PARAM7),  # below home
    (_item(22, mavlink2.MAV_FRAME_GLOBAL_INT, 2.0), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    (_item(22, mavlink2.MAV_FRAME_LOCAL_NED, -2.0, param4=30.0), mavlink2.MAV_MISSION_INVALID_PARAM4),
    (_item(16, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, -0.5), mavlink2.MAV_MISSION_INVALID_PARAM7),
    (_item(16, mavlink2.MAV_FRAME_GLOBAL_INT, 2.0), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),  # AMSL altitude
    (_item(16, mavlink2.MAV_FRAME_LOCAL_NED, -2.0), mavlink2.MAV_MISSION_ACCEPTED),
    (_item(16, mavlink2.MAV_FRAME_LOCAL_NED, -2.0, param3=1.0), mavlink2.MAV_MISSION_INVALID_PARAM3),
    (_item(21, mavlink2.MAV_FRAME_LOCAL_NED, 0.0), mavlink2.MAV_MISSION_ACCEPTED),
    (_item(21, mavlink2.MAV_FRAME_LOCAL_NED, 0.0, param2=1.0), mavlink2.MAV_MISSION_INVALID_PARAM2),  # precision
    (_item(21, mavlink2.MAV_FRAME_GLOBAL_INT, 0.0), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
])
def test_accept_quad_item(item, result):
    assert accept_quad_item(item) == result


def test_upload_check_uses_the_quadrotor_rules():
    takeoff = _item(22, mavlink2.MAV_FRAME_LOCAL_NED, -2.0)
    assert UploadCheck(home_item=False)(takeoff) == mavlink2.MAV_MISSION_UNSUPPORTED  # the boat cannot take off
    assert UploadCheck(accept_quad_item, home_item=False)(takeoff) == mavlink2.MAV_MISSION_ACCEPTED


def test_quadrotor_service_config():
    from uvpilot.loading.configs import load_config

    cfg = load_config("config/quad-sitl.yaml")
    assert cfg.vehicle == "quadrotor" and cfg.airframe == "thesis-4.1" and cfg.quad_law == "quad-baseline"
    assert cfg.rate_hz == 100.0 and cfg.lockstep  # one GNC step per 10 ms SITL step
    assert cfg.reference.lookahead_m == 2.0 and cfg.reference.acceptance_radius_m == 0.5
    assert cfg.default_speed_mps == 0.8


@pytest.mark.parametrize("old,new,line,field,text", [
    ("airframe: thesis-4.1\n", "vessel: thesis-3.1\n", 2, "vessel", "airframe"),
    ("airframe: thesis-4.1\n", "airframe: nowhere\n", 2, "airframe", "not found"),
    ("guidance: {lookahead_m: 2", "guidance: {lookahead_m: 0", 8, "guidance.lookahead_m", "> 0"),
    ("control: {law: quad-baseline}", "control: {law: alos}", 9, "control.law", "quad-baseline"),
])
def test_quadrotor_service_config_errors(old, new, line, field, text):
    from uvpilot.loading.configs import parse_config
    from uvpilot.errors import ConfigError

    base = ("vehicle: quadrotor\nairframe: thesis-4.1\n"
            'autopilot: {url: "udpin:127.0.0.1:14550"}\ngcs: {url: "udpin:127.0.0.1:14560"}\n'
            "loop: {rate_hz: 100, lockstep: true}\nspeed_mps: 0.8\n\n"
            "guidance: {lookahead_m: 2, acceptance_radius_m: 0.5}\ncontrol: {law: quad-baseline}\n")
    assert old in base
    with pytest.raises(ConfigError) as exc:
        parse_config(base.replace(old, new), "c.yaml")
    assert str(exc.value).startswith(f"c.yaml:{line}: {field}:") and text in str(exc.value)


def test_quadrotor_service_config_takes_the_4_4_5_schedule_and_the_shared_sections():
    """control.lpv reaches the daemon's pipeline; failsafe and mode encoding are read as for a boat."""
    from uvpilot.loading.configs import parse_config
    from uvpilot.supervisor.failsafe import Action, Cause

    text = ("vehicle: quadrotor\nairframe: thesis-4.1\n"
            'autopilot: {url: "udpin:127.0.0.1:14550"}\ngcs: {url: "udpin:127.0.0.1:14560", mode_encoding: px4}\n'
            "speed_mps: 0.8\ncontrol: {law: quad-lpv, lpv: {mass_kg: 1.6, effectiveness: 0.8}}\n"
            "failsafe: {gcs_timeout_s: 2, actions: {gcs_lost: hold}}\n")
    cfg = parse_config(text, "c.yaml")
    assert cfg.quad_law == "quad-lpv" and cfg.quad_schedule == (1.6, 0.8)
    assert cfg.rate_hz == 100.0 and cfg.mode_encoding == "px4"  # a quadrotor's default GNC rate
    assert cfg.failsafe.gcs_timeout_s == 2.0 and cfg.failsafe.actions[Cause.GCS_LOST] == Action.HOLD
