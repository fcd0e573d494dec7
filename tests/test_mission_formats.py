"""QGroundControl .plan and QGC WPL 110 missions: reading, writing, round trips, errors, the CLI."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil, mavwp

from uvpilot.cli import main
from uvpilot.loading.configs import load_config
from uvpilot.errors import MissionError
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mission import Home, Mission, Waypoint
from uvpilot.loading.fleet import is_fleet_text
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.mission_formats import detect_format, dump_mission, import_defaults, parse_foreign, write_mission
from uvpilot.mission_formats.calm_world import calm_sim, route_length_m
from uvpilot.mission_formats.items import export_items
from uvpilot.mission_formats.qgc_plan import dump_plan, parse_plan
from uvpilot.mission_formats.wpl import dump_wpl, parse_wpl
from uvpilot.mission_formats.yaml_writer import dump_yaml

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
PLAN = DATA / "small-survey.plan"
WPL = DATA / "small-survey.waypoints"
F32_1_2 = float(np.float32(1.2))  # 1.2 m/s as a float32 MAVLink param holds it: 1.2000000476837158

#: the shipped single-vehicle missions (a fleet file is several missions; tests/test_fleet.py reads those)
SHIPPED_YAML = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "missions").rglob("*.yaml")
                      if "bad" not in p.parts and not is_fleet_text(p.read_text()))


def stripped(m: Mission) -> Mission:
    """``m`` without what says where it was read from (source, waypoint lines)."""
    return replace(m, source="", waypoints=tuple(replace(w, line=0) for w in m.waypoints))


def route_part(m: Mission) -> tuple:
    """What a .plan / WPL file carries: frame, home, mission speed, waypoints (position, radius, speed)."""
    return m.frame, m.home, m.speed_mps, stripped(m).waypoints


# ---------------------------------------------------------------- the hand-written fixtures

# tests/data/small-survey.*: the first two lanes of missions/lake-survey.yaml. Item by item:
# speed 2 m/s; WP1 (N 20, E 10); WP2 (N 80, E 10) with a 4 m acceptance radius; speed 1.2 m/s;
# WP3 (N 80, E 22); WP4 (N 20, E 22), still at 1.2 m/s (a MAVLink speed change holds).
EXPECTED_WAYPOINTS = (
    Waypoint(31.3001804, 121.400105, None, None),
    Waypoint(31.3007215, 121.400105, 4.0, None),
    Waypoint(31.3007215, 121.4002311, None, F32_1_2),
    Waypoint(31.3001804, 121.4002311, None, F32_1_2),
)


@pytest.mark.parametrize("path", [PLAN, WPL], ids=["plan", "wpl"])
def test_fixture_reads_to_the_hand_computed_mission(path):
    m = load_mission(path)
    cfg = load_config(str(ROOT / "config" / "usv-sitl.yaml"))
    assert m.source == str(path)
    assert (m.vehicle, m.frame, m.sim) == ("usv", "global", None)
    assert m.home == Home(31.3, 121.4, 4.5)
    # the first DO_CHANGE_SPEED (2 m/s) is the mission speed; the plan's cruiseSpeed 15 is QGC's estimate only
    assert m.speed_mps == 2.0
    assert stripped(m).waypoints == EXPECTED_WAYPOINTS
    # what the file does not hold comes from the service config, as the daemon flies uploaded items
    assert (m.vessel, m.guidance, m.control) == (cfg.vessel, cfg.guidance, cfg.control) == \
        ("thesis-3.1", cfg.guidance, cfg.control)
    assert m.guidance.path == "straight"
    # the speeds the route flies: leg 1, 2 at 2 m/s, legs 3, 4 at 1.2 m/s
    assert m.route().speeds_mps == (2.0, 2.0, F32_1_2, F32_1_2)
    assert m.route().acceptance_radii_m == (None, 4.0, None, None)


def test_plan_and_wpl_fixtures_are_the_same_mission():
    assert stripped(load_mission(PLAN)) == stripped(load_mission(WPL))


def test_wpl_waypoints_keep_their_lines():
    # header, home, speed, WP1 on line 4, WP2 line 5, speed line 6, WP3 line 7, WP4 line 8
    assert [w.line for w in load_mission(WPL).waypoints] == [4, 5, 7, 8]


def test_fixture_waypoints_are_where_the_lake_survey_says():
    # missions/lake-survey.yaml: these coordinates are N/E 20/10, 80/10, 80/22, 20/22 m about home,
    # written to 1e-7 deg (1.1 cm north, 0.95 cm east at 31.3 deg)
    ne = load_mission(PLAN).waypoints_ne()
    np.testing.assert_allclose(ne, [[20, 10], [80, 10], [80, 22], [20, 22]], atol=0.01)


def test_a_boat_plan_ignores_waypoint_altitudes_and_any_other_vehicle_refuses_them():
    d = json.loads(PLAN.read_text())
    for it in d["mission"]["items"]:
        if it["command"] == 16:
            it["params"][6] = 12.5
    assert stripped(parse_plan(json.dumps(d), "b.plan")) == stripped(load_mission(PLAN))
    d["mission"]["vehicleType"] = 10  # MAV_TYPE_GROUND_ROVER: not a boat
    with pytest.raises(MissionError) as e:
        parse_plan(json.dumps(d), "r.plan")
    assert str(e.value).startswith("r.plan: mission.items[1].params[6]: altitude 12.5 m: a USV waypoint is at "
                                   "the surface")


LOCAL_WPL = (
    "QGC WPL 110\n"
    "# alos-scenario1 waypoints in MAV_FRAME_LOCAL_NED about home\n"
    "0\t1\t0\t16\t0\t0\t0\t0\t31.3\t121.4\t0\t1\n"
    "1\t0\t1\t16\t0\t0\t0\t0\t40\t24\t0\t1\n"
    "2\t0\t1\t16\t0\t3\t0\t0\t30\t90\t0\t1\n"
    "3\t0\t1\t16\t0\t0\t0\t0\t80.00004\t100\t0\t1\n"
    "\n"
    "4\t0\t1\t16\t0\t0\t0\t0\t80\t170\t0\t1\n"
)


def test_local_ned_wpl_is_a_local_mission_at_item_int_resolution():
    defaults = import_defaults()
    m = parse_wpl(LOCAL_WPL, "local.waypoints", defaults=defaults)
    assert m.frame == "local" and m.home == Home(31.3, 121.4, 0.0)
    # no DO_CHANGE_SPEED: the config's default speed, 1.5 m/s; 80.00004 m rounds to 1e-4 m: 80.0
    assert m.speed_mps == 1.5
    assert [(w.a, w.b, w.acceptance_radius_m) for w in m.waypoints] == \
        [(40.0, 24.0, None), (30.0, 90.0, 3.0), (80.0, 100.0, None), (80.0, 170.0, None)]
    assert [w.line for w in m.waypoints] == [4, 5, 6, 8]  # the comment and blank lines count


def test_a_config_supplies_vessel_speed_guidance_and_control(tmp_path):
    text = (ROOT / "config" / "usv-sitl.yaml").read_text()
    text = text.replace("vessel: thesis-3.1", "vessel: thesis-3.2").replace("speed_mps: 1.5 ", "speed_mps: 2.5 ")
    text = text.replace("path: straight", "path: hermite").replace("law: alos", "law: ilos")
    (tmp_path / "cfg.yaml").write_text(text)
    local = tmp_path / "local.waypoints"
    local.write_text(LOCAL_WPL)
    m = load_mission(local, config=tmp_path / "cfg.yaml")
    assert (m.vessel, m.speed_mps, m.guidance.path, m.guidance.law) == ("thesis-3.2", 2.5, "hermite", "ilos")


def test_load_dispatch_on_suffix_and_content(tmp_path):
    odd = tmp_path / "mission.txt"  # a WPL file by its first line, whatever its name
    odd.write_text(WPL.read_text())
    assert detect_format(odd, odd.read_text()) == "wpl"
    assert stripped(load_mission(odd)) == stripped(load_mission(WPL))
    assert detect_format("x.plan", "") == "plan"
    assert detect_format("x.waypoints", "hello") == "wpl"
    assert detect_format("x.yaml", "vehicle: usv") == "yaml"
    assert load_mission(ROOT / "missions/lake-survey.yaml").sim is not None


# ---------------------------------------------------------------- round trips

def _with_overrides() -> Mission:
    """A local mission with per-waypoint speeds and radii, the first waypoint with its own speed."""
    text = (ROOT / "missions/thesis/alos-scenario1.yaml").read_text().replace(
        "  - [40, 24]          # WP1", "  - {north_m: 40.12345, east_m: -24.5, speed_mps: 1.23456789}").replace(
        "  - [80, 100]         # WP3", "  - {north_m: 80, east_m: 100, acceptance_radius_m: 2.5, speed_mps: 0.8}")
    return parse_mission(text, "overrides.yaml", base_dir=ROOT / "missions/thesis")


ROUND_TRIP_MISSIONS = {
    "lake-survey": lambda: load_mission(ROOT / "missions/lake-survey.yaml"),
    "alos-scenario1": lambda: load_mission(ROOT / "missions/thesis/alos-scenario1.yaml"),
    "overrides": _with_overrides,
    "plan-fixture": lambda: load_mission(PLAN),
}


@pytest.mark.parametrize("path", SHIPPED_YAML)
def test_yaml_writer_round_trips_every_shipped_mission(path):
    m = load_mission(ROOT / path)
    again = parse_mission(dump_yaml(m), "again.yaml")
    assert stripped(again) == stripped(m)


QUAD_EVERY_FIELD = """\
vehicle: quadrotor
airframe: thesis-4.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4, alt_m: 4.5}
speed_mps: 0.7
takeoff: {altitude_m: 1.5}
guidance: {lookahead_m: 1.5, acceptance_radius_m: 0.4, vertical_speed_mps: 0.3, max_speed_mps: 2,
           land_target_m: 0.2, landed_altitude_m: 0.05, landed_s: 2}
control: {law: quad-lpv, lpv: {mass_kg: 1.55, effectiveness: 0.85}}
waypoints:
  - [31.30001, 121.40001, 2.5]
  - {lat_deg: 31.30002, lon_deg: 121.40001, up_m: 0.1, acceptance_radius_m: 0.3, speed_mps: 0.4, loiter_s: 2.5}
return_to_launch: true
sim:
  start: {north_m: 1, east_m: -2, up_m: 0.5, heading_deg: 30}
  duration_s: 80
  seed: 3
  dt_s: 0.005
  faults:
    - {motor: rear, kind: loe, value: 0.3, start_s: 20, end_s: 40}
    - {motor: left, kind: outage, start_s: 50}
    - {motor: front, kind: stuck, start_s: 60}
    - {motor: right, kind: bias, value: -0.5, start_s: 1.5}
  battery: {start_v: 12.4, end_v: 11.8, start_s: 5, end_s: 70}
  payload: [{t_s: 10, mass_kg: 1.6}, {t_s: 30, mass_kg: 1.45}]
  disturbances:
    - {axis: north, force_n: 1, start_s: 40, end_s: 50}
    - {axis: east, force_n: 0.5, start_s: 0}
    - {axis: up, force_n: -1, start_s: 40, end_s: 50}
  noise: {variance: 0.0002, sample_s: 0.02, seed: 7}
"""


def test_yaml_writer_round_trips_every_quadrotor_field():
    m = parse_mission(QUAD_EVERY_FIELD, "q.yaml")
    # the file sets every field away from its default, so an unwritten one cannot pass unseen
    assert m.quad_schedule == (1.55, 0.85) and m.return_to_launch and m.takeoff_alt_m == 1.5
    assert [f.spec.kind for f in m.sim.faults] == ["loe", "outage", "stuck", "bias"]
    assert [d.force_n for d in m.sim.disturbances] == [(1.0, 0.0, 0.0), (0.0, -0.5, 0.0), (0.0, 0.0, -1.0)]
    text = dump_yaml(m, comment="every field")
    assert text.startswith("# every field\nvehicle: quadrotor\n")
    assert stripped(parse_mission(text, "again.yaml")) == stripped(m)


def test_yaml_writer_refuses_a_force_on_two_axes():
    from uvpilot.models.quadrotor import ForceDisturbance

    m = parse_mission(QUAD_EVERY_FIELD, "q.yaml")
    two = replace(m, sim=replace(m.sim, disturbances=(ForceDisturbance(0.0, 1.0, (1.0, 1.0, 0.0)),)))
    with pytest.raises(ValueError, match="one axis"):
        dump_yaml(two)


@pytest.mark.parametrize("fmt", ["plan", "wpl"])
def test_a_quadrotor_mission_is_not_exported_to_plan_or_wpl(fmt):
    m = load_mission(ROOT / "missions/quad-example.yaml")
    with pytest.raises(MissionError, match="quadrotor mission is kept as YAML"):
        dump_mission(m, fmt)


@pytest.mark.parametrize("fmt", ["plan", "wpl"])
@pytest.mark.parametrize("name", sorted(ROUND_TRIP_MISSIONS))
def test_yaml_to_file_to_yaml_keeps_the_route(tmp_path, name, fmt):
    m = ROUND_TRIP_MISSIONS[name]()
    out = tmp_path / f"m.{'plan' if fmt == 'plan' else 'waypoints'}"
    write_mission(m, out)
    back = load_mission(out)
    assert route_part(back) == route_part(m)
    assert back.route() == m.route()
    # and the YAML written from the imported mission reads back to it, every field
    assert stripped(parse_mission(dump_yaml(back), "y.yaml")) == stripped(back)


def test_the_overrides_mission_writes_the_speed_items_mavlink_needs():
    # leading DO_CHANGE_SPEED 1.5 (mission), 1.2345679 before WP1, back to 1.5 before WP2,
    # 0.8 before WP3, back to 1.5 before WP4
    items = export_items(_with_overrides())
    speeds = [(k, it.param2) for k, it in enumerate(items) if it.command == 178]
    assert speeds == [(0, 1.5), (1, float(np.float32(1.23456789))), (3, 1.5), (5, float(np.float32(0.8))),
                      (7, 1.5)]
    wpl = dump_wpl(_with_overrides()).splitlines()
    # %f would write 1.234568, a different float32; the shortest exact float32 digits are written instead
    assert wpl[3].split("\t")[5] == "1.2345679"
    # mission.py holds local positions at 1e-4 m (MISSION_ITEM_INT): 40.12345 m (401234.49999... e-4) is 40.1234
    assert _with_overrides().waypoints[0].a == 40.1234
    assert wpl[4].split("\t")[8:10] == ["40.123400", "-24.500000"]


def test_shipped_examples_are_the_lake_survey_converted():
    yaml_m = load_mission(ROOT / "missions/lake-survey.yaml")
    plan = ROOT / "missions/examples/lake-survey.plan"
    wpl = ROOT / "missions/examples/lake-survey.waypoints"
    assert plan.read_text() == dump_plan(yaml_m)
    assert wpl.read_text() == dump_wpl(yaml_m)
    assert route_part(load_mission(plan)) == route_part(load_mission(wpl)) == route_part(yaml_m)
    # so `uvpilot mission upload` sends the same MISSION_ITEM_INTs for all three files
    assert mission_to_items(load_mission(plan)) == mission_to_items(load_mission(wpl)) == mission_to_items(yaml_m)


def test_plan_layout_is_qgc_shaped():
    d = json.loads(dump_plan(load_mission(PLAN)))
    assert (d["fileType"], d["version"], d["mission"]["version"]) == ("Plan", 1, 2)
    assert (d["mission"]["vehicleType"], d["mission"]["firmwareType"]) == (11, 0)  # SURFACE_BOAT, GENERIC
    assert d["mission"]["plannedHomePosition"] == [31.3, 121.4, 4.5]
    assert d["mission"]["cruiseSpeed"] == d["mission"]["hoverSpeed"] == 2.0
    items = d["mission"]["items"]
    # the layout of mission_to_items (what `uvpilot mission upload` sends): a speed item before each leg
    # that has its own speed, so WP3 and WP4 (both 1.2 m/s legs) each get one
    assert [it["command"] for it in items] == [178, 16, 16, 178, 16, 178, 16]
    assert [it["doJumpId"] for it in items] == [1, 2, 3, 4, 5, 6, 7]
    assert items[2]["params"] == [0.0, 4.0, 0.0, None, 31.3007215, 121.400105, 0.0]  # NaN yaw is null
    assert items[3]["params"] == [1.0, F32_1_2, -1.0, 0.0, 0.0, 0.0, 0.0]
    assert {it["frame"] for it in items if it["command"] == 16} == {3}  # GLOBAL_RELATIVE_ALT


# ---------------------------------------------------------------- pymavlink's MAVWPLoader (MAVProxy wp load/save)

@pytest.fixture
def mavwp_as_imported(monkeypatch):  # type: ignore[no-untyped-def]
    """MAVWPLoader.load asks ``mavutil.mavlink20()`` (the MAVLINK20 variable) at call time, while mavutil's
    message classes were chosen when it was imported; a test module that sets MAVLINK20 later (the firmware
    peers do) would make it build MISSION_ITEMs with one argument too many. Read files as imported."""
    monkeypatch.delenv("MAVLINK20", raising=False)


@pytest.mark.usefixtures("mavwp_as_imported")
def test_pymavlink_reads_our_wpl_item_for_item(tmp_path):
    m = load_mission(ROOT / "missions/lake-survey.yaml")
    path = tmp_path / "ours.waypoints"
    write_mission(m, path)
    loader = mavwp.MAVWPLoader()
    assert loader.load(str(path)) == 1 + 1 + 10  # home, speed, 10 waypoints
    home = loader.wp(0)
    assert (home.seq, home.current, home.frame, home.command, home.x, home.y, home.z) == \
        (0, 1, 0, 16, 31.3, 121.4, 0.0)
    for k, it in enumerate(export_items(m), start=1):
        w = loader.wp(k)
        yaw = 0.0 if math.isnan(it.param4) else it.param4
        assert (w.seq, w.current, w.frame, w.command, w.autocontinue) == (k, 0, it.frame, it.command, 1)
        assert (w.param1, w.param2, w.param3, w.param4) == (it.param1, it.param2, it.param3, yaw)
        assert (w.x, w.y, w.z) == (it.x, it.y, it.z)  # 7 decimals: the exact 1e-7 deg values


def _mavproxy_items() -> list:
    msg = mavutil.mavlink.MAVLink_mission_item_message
    return [
        msg(0, 0, 0, 0, 16, 1, 1, 0, 0, 0, 0, 31.3, 121.4, 4.5),                  # home
        msg(0, 0, 1, 2, 178, 0, 1, 1, 2.0, -1, 0, 0, 0, 0),                       # speed 2 m/s (MAV_FRAME_MISSION)
        msg(0, 0, 2, 3, 16, 0, 1, 0, 0, 0, 0, 31.30018, 121.400105, 0),
        msg(0, 0, 3, 3, 16, 0, 1, 0, 4, 0, 0, 31.300722, 121.400105, 0),          # radius 4 m
        msg(0, 0, 4, 2, 178, 0, 1, 1, 1.25, -1, 0, 0, 0, 0),                      # speed 1.25 m/s
        msg(0, 0, 5, 3, 16, 0, 1, 0, 0, 0, 0, 31.300722, 121.400231, 0),
    ]


def test_we_read_a_wpl_that_pymavlink_wrote(tmp_path):
    loader = mavwp.MAVWPLoader()
    for w in _mavproxy_items():
        loader.add(w)
    path = tmp_path / "mavproxy.waypoints"
    loader.save(str(path))
    m = load_mission(path)
    assert m.home == Home(31.3, 121.4, 4.5)
    assert m.speed_mps == 2.0
    assert stripped(m).waypoints == (Waypoint(31.30018, 121.400105), Waypoint(31.300722, 121.400105, 4.0),
                                     Waypoint(31.300722, 121.400231, None, 1.25))
    # the layout is MAVProxy's: same lines, same tab-separated columns, identical text except that we
    # write latitudes and longitudes with 7 decimals (%f has 6)
    ours = dump_wpl(m).splitlines()
    theirs = path.read_text().splitlines()
    assert ours[0] == theirs[0] == "QGC WPL 110"
    assert len(ours) == len(theirs)
    for a, b in zip(ours[1:], theirs[1:]):
        fa, fb = a.split("\t"), b.split("\t")
        assert len(fa) == len(fb) == 12
        assert fa[:8] + fa[10:] == fb[:8] + fb[10:]
        assert [float(v) for v in fa[8:10]] == [float(v) for v in fb[8:10]]


# ---------------------------------------------------------------- bad input, exact words

def _plan(mutate) -> str:
    d = json.loads(PLAN.read_text())
    mutate(d)
    return json.dumps(d)


def _param(i, k, v):
    return lambda d: d["mission"]["items"][i]["params"].__setitem__(k, v)


def _key(i, k, v):
    return lambda d: d["mission"]["items"][i].__setitem__(k, v)


_NOT_FLOWN = ("not supported; uvpilot flies MAV_CMD_NAV_WAYPOINT (16), NAV_LOITER_TIME (19), NAV_RETURN_TO_LAUNCH (20) "
              "and DO_CHANGE_SPEED (178)")
_FENCE = ("uvpilot missions have no geofence yet, and importing the route without it would let the vessel go "
          "where the plan forbids; remove the fence from the plan (QGroundControl: Plan > Fence) to import the route")

BAD_PLANS = {
    "wrong-file-type": (lambda d: d.update(fileType="Mission"), "x.plan: fileType: expected \"Plan\", got 'Mission'"),
    "wrong-version": (lambda d: d.update(version=2), "x.plan: version: expected 1, got 2"),
    "params-6": (lambda d: d["mission"]["items"][1]["params"].pop(),
                 "x.plan: mission.items[1].params: expected 7 values [param1, param2, param3, param4, x, y, z], got 6"),
    "nan-lat": (_param(1, 4, None), "x.plan: mission.items[1].params[4]: expected a latitude in [-90, 90] deg, "
                                    "got nan"),
    "text-param": (_param(1, 1, "three"), "x.plan: mission.items[1].params[1]: expected a number or null, "
                                          "got 'three'"),
    "yaw": (_param(1, 3, 90), "x.plan: mission.items[1].params[3]: yaw 90 deg: uvpilot waypoints hold no heading "
                              "(the guidance steers along the path); expected 0 or NaN (null)"),
    "hold": (_param(1, 0, -5), "x.plan: mission.items[1].params[0]: expected a hold (loiter) time >= 0 s, got -5"),
    "land": (_key(1, "command", 21), f"x.plan: item 1: command 21 (MAV_CMD_NAV_LAND): {_NOT_FLOWN}"),
    "rtl-not-last": (_key(2, "command", 20), "x.plan: item 2: MAV_CMD_NAV_RETURN_TO_LAUNCH (20) must be the last "
                                             "item (the mission ends at the launch point)"),
    "loiter-negative": (lambda d: (_key(2, "command", 19)(d), _param(2, 0, -1)(d), _param(2, 1, 0)(d)),
                        "x.plan: mission.items[2].params[0]: expected a hold (loiter) time >= 0 s, got -1"),
    "do-jump": (_key(3, "command", 177), "x.plan: item 3: command 177 (MAV_CMD_DO_JUMP): not supported in a mission "
                                         "file (a uvpilot mission cannot hold a jump; upload it over MAVLink, where "
                                         "the daemon flies it)"),
    "terrain-frame": (_key(1, "frame", 10), "x.plan: mission.items[1].frame: frame 10 (MAV_FRAME_GLOBAL_TERRAIN_ALT) "
                                            "is not supported; expected 0, 3, 5 or 6 (global: MAV_FRAME_GLOBAL, "
                                            "_RELATIVE_ALT and their _INT forms) or 1 (MAV_FRAME_LOCAL_NED)"),
    "mixed-frames": (_key(1, "frame", 1), "x.plan: mission.items[2].frame: a global waypoint in a local mission "
                                          "(item 1 is local); expected every waypoint in the same kind of frame"),
    "zero-speed": (_param(0, 1, 0), "x.plan: mission.items[0].params[1]: expected a speed > 0 m/s or -1 "
                                    "(no change), got 0"),
    "throttle": (_param(3, 2, 50), "x.plan: mission.items[3].params[2]: uvpilot controls speed, not throttle; "
                                   "expected -1, -2 or 0 (no throttle change), got 50"),
    "no-autocontinue": (_key(2, "autoContinue", False), "x.plan: mission.items[2].autoContinue: uvpilot always "
                                                        "continues to the next item; expected autocontinue 1 (true)"),
    "fence-polygon": (lambda d: d["geoFence"]["polygons"].append(
        {"inclusion": True, "polygon": [[31.3, 121.4], [31.31, 121.4], [31.31, 121.41]], "version": 1}),
        f"x.plan: geoFence.polygons: 1 geofence polygon (inclusion): {_FENCE}"),
    "fence-circles": (lambda d: d["geoFence"]["circles"].extend(
        [{"circle": {"center": [31.3, 121.4], "radius": 100}, "inclusion": False, "version": 1}] * 2),
        f"x.plan: geoFence.circles: 2 geofence circles (exclusion): {_FENCE}"),
    "rally": (lambda d: d["rallyPoints"]["points"].append([31.3, 121.4, 0]),
              "x.plan: rallyPoints.points: 1 rally point: uvpilot missions have no rally points yet (they say where "
              "the vessel may return to); remove them from the plan (QGroundControl: Plan > Rally) to import the "
              "route"),
    "complex": (lambda d: d["mission"]["items"].insert(1, {"type": "ComplexItem", "complexItemType": "survey"}),
                "x.plan: mission.items[1].type: item 1 is a survey ComplexItem: QGroundControl generates its "
                "waypoints, uvpilot cannot; expected SimpleItem (convert the pattern to waypoints first)"),
    "no-home": (lambda d: d["mission"].pop("plannedHomePosition"),
                "x.plan: home: a global mission needs a home position (the origin of the local NED frame)"),
    "home-lat": (lambda d: d["mission"].update(plannedHomePosition=[95, 121.4, 0]),
                 "x.plan: mission.plannedHomePosition[0]: expected a home latitude in [-90, 90] deg, got 95"),
    "far": (_param(5, 4, 32.3), "x.plan: item 5: waypoint is 110.875 km from home; expected within 100 km"),
    "no-vehicle-type": (lambda d: d["mission"].pop("vehicleType"),
                        "x.plan: mission.vehicleType: missing; expected this key (QGroundControl writes it)"),
    "speed-only": (lambda d: d["mission"].update(items=d["mission"]["items"][:1]),
                   "x.plan: items: expected at least one MAV_CMD_NAV_WAYPOINT (16) item, found none"),
}


@pytest.mark.parametrize("name", sorted(BAD_PLANS))
def test_bad_plan_is_refused_with_file_json_path_and_reason(name):
    mutate, expected = BAD_PLANS[name]
    with pytest.raises(MissionError) as e:
        parse_plan(_plan(mutate), "x.plan")
    assert str(e.value) == expected


@pytest.mark.parametrize("text, expected", [
    ('{"fileType": "Plan",\n "version": 1,,}',
     "x.plan:2: not valid JSON: Expecting property name enclosed in double quotes (column 15)"),
    ('{"fileType": "Plan", "fileType": "Plan"}',
     "x.plan: duplicate key 'fileType' in a JSON object; expected each key once"),
    ('{"fileType": NaN}', "x.plan: NaN is not JSON (a NaN is written null, as QGroundControl does)"),
    ("[1]", "x.plan: expected a JSON object, got a list"),
])
def test_bad_json_is_refused_with_the_line(text, expected):
    with pytest.raises(MissionError) as e:
        parse_plan(text, "x.plan")
    assert str(e.value) == expected


def _wpl(line_no: int, col: int, value: str) -> str:
    lines = WPL.read_text().splitlines()
    fields = lines[line_no - 1].split("\t")
    fields[col] = value
    lines[line_no - 1] = "\t".join(fields)
    return "\n".join(lines) + "\n"


BAD_WPLS = {
    "version-100": (WPL.read_text().replace("QGC WPL 110", "QGC WPL 100"),
                    "x.waypoints:1: unsupported waypoint file version: expected the header line 'QGC WPL 110', "
                    "got 'QGC WPL 100'"),
    "no-header": ("hello\n" + WPL.read_text().split("\n", 1)[1],
                  "x.waypoints:1: not a waypoint file: expected the header line 'QGC WPL 110', got 'hello'"),
    "11-columns": (WPL.read_text().replace("\t0\t1\n3\t", "\t1\n3\t"),
                   "x.waypoints:4: expected 12 tab-separated fields (INDEX CURRENT COORD_FRAME COMMAND P1 P2 P3 P4 "
                   "X/LAT Y/LON Z AUTOCONTINUE), got 11"),
    "text-param": (_wpl(4, 5, "abc"), "x.waypoints:4: P2: expected a number, got 'abc'"),
    "nan-lat": (_wpl(4, 8, "nan"), "x.waypoints:4: X/LAT: expected a latitude in [-90, 90] deg, got nan"),
    "float-frame": (_wpl(4, 2, "3.0"), "x.waypoints:4: COORD_FRAME: expected an integer, got '3.0'"),
    "index-gap": (_wpl(4, 0, "5"), "x.waypoints:4: INDEX: expected index 2 (items are numbered 0, 1, 2, ... in "
                                   "order), got 5"),
    "land": (_wpl(4, 3, "21"), f"x.waypoints:4: item 2: command 21 (MAV_CMD_NAV_LAND): {_NOT_FLOWN}"),
    "rtl-not-last": (_wpl(5, 3, "20"), "x.waypoints:5: item 3: MAV_CMD_NAV_RETURN_TO_LAUNCH (20) must be the last "
                                       "item (the mission ends at the launch point)"),
    "altitude": (_wpl(4, 10, "10"), "x.waypoints:4: Z: altitude 10 m: a USV waypoint is at the surface and a "
                                    "uvpilot mission has no altitude field; expected 0 (or a file whose vehicle "
                                    "is a boat, MAV_TYPE_SURFACE_BOAT)"),
    "speed-type": (_wpl(3, 4, "2"), "x.waypoints:3: P1: expected speed type 0 (through the water) or 1 (over "
                                    "ground), got 2"),
    "current-2": (_wpl(4, 1, "2"), "x.waypoints:4: CURRENT: expected 0 or 1, got 2"),
    "home-command": (_wpl(2, 3, "22"), "x.waypoints:2: COMMAND: item 0 is home (ArduPilot's convention: "
                                       "gcs.mode_encoding ardupilot in config/usv-sitl.yaml); expected command 16 "
                                       "(MAV_CMD_NAV_WAYPOINT) or 0, got 22 (MAV_CMD_NAV_TAKEOFF); a file saved from "
                                       "a vehicle with PX4's convention has no home row: read it with a --config "
                                       "whose gcs.mode_encoding is px4"),
    "home-at-pole": (_wpl(2, 8, "90"), "x.waypoints:2: X/LAT: a home at a pole has no north/east tangent plane; "
                                       "expected |lat| < 90"),
    "header-only": ("QGC WPL 110\n", "x.waypoints: expected item 0 (home) and at least one waypoint after the "
                                     "header, got no items"),
}


@pytest.mark.parametrize("name", sorted(BAD_WPLS))
def test_bad_wpl_is_refused_with_file_line_column_and_reason(name):
    text, expected = BAD_WPLS[name]
    with pytest.raises(MissionError) as e:
        parse_wpl(text, "x.waypoints")
    assert str(e.value) == expected


# ---------------------------------------------------------------- the calm world of `uvpilot sim x.plan`

def test_calm_world_lasts_twice_the_route_time_plus_two_minutes():
    m = load_mission(PLAN)
    # home -> (20, 10) -> (80, 10) -> (80, 22) -> (20, 22): sqrt(500) + 60 + 12 + 60 = 154.36 m
    assert route_length_m(m) == pytest.approx(math.sqrt(500.0) + 132.0, abs=0.02)
    sim = calm_sim(m)
    # slowest leg 1.2 m/s: 2 * 154.36 / 1.2 + 120 = 377.3 s -> 378 s
    assert sim.duration_s == 378.0
    assert (sim.current.speed_mps, sim.waves, sim.faults, sim.seed, sim.dt_s) == (0.0, None, (), 0, 0.02)


# ---------------------------------------------------------------- the command

def uvpilot(capsys, *args: str) -> tuple[int, str, str]:
    """Run the command in this process (as ``python -m uvpilot.cli``): exit code, stdout, stderr."""
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_convert_plan_to_yaml_to_wpl_and_validate(tmp_path, capsys):
    y = tmp_path / "survey.yaml"
    code, out, err = uvpilot(capsys, "mission", "convert", str(PLAN), str(y))
    assert code == 0, err
    assert out.strip() == f"{PLAN} -> {y} (yaml): 4 waypoints (global frame)"
    assert stripped(load_mission(y)) == stripped(load_mission(PLAN))
    assert y.read_text().startswith(f"# Converted from {PLAN} by uvpilot mission convert.")
    w = tmp_path / "survey.txt"
    code, out, err = uvpilot(capsys, "mission", "convert", str(y), str(w), "--to", "wpl")
    assert code == 0, err
    assert err.strip() == (f"uvpilot: note: {w} holds the route only (home, speeds, waypoints, acceptance radii); "
                           f"vessel, path (straight), guidance, control are not written")
    assert w.read_text() == dump_wpl(load_mission(PLAN))
    code, out, err = uvpilot(capsys, "mission", "validate", str(PLAN))
    assert code == 0, err
    assert out.strip() == f"{PLAN}: ok: usv thesis-3.1, 4 waypoints (global frame), alos on a straight path at 2 m/s"


def test_cli_convert_without_a_known_suffix_and_a_bad_file_exit_2(tmp_path, capsys):
    code, _, err = uvpilot(capsys, "mission", "convert", str(PLAN), str(tmp_path / "out.json"))
    assert code == 2
    assert err.strip() == (f"uvpilot: {tmp_path / 'out.json'}: --to: cannot tell the output format from the "
                           f"suffix; expected .yaml, .plan or .waypoints, or --to yaml|plan|wpl")
    assert not (tmp_path / "out.json").exists()
    bad = tmp_path / "bad.waypoints"
    bad.write_text(_wpl(4, 3, "21"))
    code, _, err = uvpilot(capsys, "mission", "validate", str(bad))
    assert code == 2
    assert err.strip() == f"uvpilot: {bad}:4: item 2: command 21 (MAV_CMD_NAV_LAND): {_NOT_FLOWN}"


def test_cli_sim_of_a_yaml_without_sim_is_a_clear_error(tmp_path, capsys):
    y = tmp_path / "nosim.yaml"
    y.write_text(dump_yaml(load_mission(PLAN)))  # a plan's mission has no sim section
    code, _, err = uvpilot(capsys, "sim", str(y))
    assert code == 2
    assert err.strip() == f"uvpilot: {y}: sim: the mission has no sim: section to simulate"


def test_cli_sim_flies_a_plan_in_calm_water_to_the_end(capsys):
    code, out, err = uvpilot(capsys, "sim", str(PLAN), "--json")
    assert code == 0, err
    s = json.loads(out)
    assert s["completed"] is True and s["waypoints_reached"] == s["waypoints_total"] == 4
    # 154 m at 2 then 1.2 m/s takes at least 154.36 / 2 = 77 s and finishes well within the 378 s allowed
    assert 77.0 < s["sim_time_s"] < 378.0
    assert err.strip() == (f"uvpilot: note: {PLAN} holds no sim world; flying it in calm water (no current, "
                           f"no waves) from home for at most 378 s")


def test_dump_mission_names_an_unknown_format():
    with pytest.raises(ValueError, match="format must be one of yaml, plan, wpl"):
        dump_mission(load_mission(PLAN), "kml")


def test_loiter_items_and_a_final_return_to_launch_are_read(tmp_path):
    """Item 2 (WP2, 4 m radius) as NAV_LOITER_TIME 12 s with radius -4 (anticlockwise), item 5 (WP4) hold 3 s,
    and a NAV_RETURN_TO_LAUNCH appended: loiter_s 12 and 3, radius |-4| = 4 m, return_to_launch."""
    def mutate(d):
        items = d["mission"]["items"]
        items[2]["command"] = 19
        items[2]["params"][0], items[2]["params"][1], items[2]["params"][2] = 12, 0, -4
        items[5]["params"][0] = 3
        items.append(dict(items[0], command=20, doJumpId=len(items) + 1, params=[0, 0, 0, 0, 0, 0, 0]))
    m = parse_foreign(_plan(mutate), "x.plan", "plan")
    assert m.return_to_launch
    assert [wp.loiter_s for wp in m.waypoints] == [0.0, 12.0, 0.0, 3.0]
    assert m.waypoints[1].acceptance_radius_m == 4.0
    # and back: the written plan/WPL hold the loiters and the return, and read to the same mission
    for fmt in ("plan", "wpl"):
        back = parse_foreign(dump_mission(m, fmt), f"x.{fmt}", fmt)
        assert back.return_to_launch and [wp.loiter_s for wp in back.waypoints] == [0.0, 12.0, 0.0, 3.0]
        assert route_part(back) == route_part(m)


# ---------------------------------------------------------------- the mission conventions (item 0 home or not)

def _px4() -> "object":
    """The default import defaults with PX4's convention (gcs.mode_encoding: px4): no home item."""
    return replace(import_defaults(), home_item=False)


def test_a_wpl_row_is_the_item_of_its_seq_in_both_conventions():
    m = load_mission(WPL)
    ardupilot = dump_wpl(m).splitlines()
    px4 = dump_wpl(m, home_item=False).splitlines()
    # ArduPilot's: row 0 the home, then the items mission_to_items sends from seq 1; PX4's: those items from seq 0
    assert ardupilot[1].split("\t")[:4] == ["0", "1", "0", "16"] and ardupilot[1].split("\t")[8:10] == \
        ["31.3000000", "121.4000000"]
    assert [r.split("\t")[3] for r in ardupilot[2:]] == [r.split("\t")[3] for r in px4[1:]]
    assert [r.split("\t")[0] for r in px4[1:]] == [str(k) for k in range(len(px4) - 1)]
    assert px4[1].split("\t")[1] == "1"  # item 0 current, as mission_to_items marks it
    items = mission_to_items(m, home_item=False)
    assert [int(r.split("\t")[3]) for r in px4[1:]] == [it.command for it in items]


def test_a_px4_wpl_flies_row_0_and_takes_its_home_from_the_first_waypoint():
    m = load_mission(WPL)
    text = dump_wpl(m, home_item=False)
    back = parse_wpl(text, "px4.waypoints", defaults=_px4())
    assert stripped(back).waypoints == stripped(m).waypoints and back.speed_mps == m.speed_mps
    # no home row: the NED origin is the first waypoint, at altitude 0
    assert back.home == Home(31.3001804, 121.400105, 0.0)
    # the same text read as ArduPilot's convention refuses its row 0, a DO_CHANGE_SPEED, naming the way out
    with pytest.raises(MissionError, match=r"px4.waypoints:2: COMMAND: item 0 is home .*got 178 "
                                           r"\(MAV_CMD_DO_CHANGE_SPEED\).*gcs.mode_encoding is px4"):
        parse_wpl(text, "px4.waypoints")
    # and a file with a home row read as PX4's: the home row is a waypoint (AMSL altitude 4.5: refused as one)
    with pytest.raises(MissionError, match=r"x.waypoints:2: Z: altitude 4.5 m"):
        parse_wpl(dump_wpl(m), "x.waypoints", defaults=_px4())


def test_validate_counts_what_the_daemon_flies_in_both_conventions(tmp_path, capsys):
    m = load_mission(WPL)
    base = (ROOT / "config" / "usv-sitl.yaml").read_text()
    px4_cfg = tmp_path / "px4.yaml"
    px4_cfg.write_text(base.replace("gcs: {", "gcs: {mode_encoding: px4, ", 1))
    assert load_config(str(px4_cfg)).mode_encoding == "px4"
    for name, home_item, config in (("ap.waypoints", True, []), ("px4.waypoints", False, ["--config", str(px4_cfg)])):
        path = tmp_path / name
        path.write_text(dump_wpl(m, home_item=home_item))
        assert main(["mission", "validate", str(path), *config]) == 0
        assert "4 waypoints" in capsys.readouterr().out  # the home row is not one
        # mission convert writes the configuration's convention
        out = tmp_path / f"conv-{name}"
        assert main(["mission", "convert", str(path), str(out), *config]) == 0
        assert out.read_text() == path.read_text()
    capsys.readouterr()


@pytest.mark.parametrize("n", [473977447, 473977419, -1214005678, -473977453, 0, 313001804])
def test_a_written_coordinate_reads_back_rounded_and_truncated(n):
    # MAVProxy's wp load converts with int(lat * 1e7), QGC and uvpilot round: both must give n
    from uvpilot.mission_formats.wpl import _deg_text

    text = _deg_text(n / 1e7)
    v = float(text) * 1e7
    assert int(v) == n == round(v)
    # 473977447: '%.7f' truncates to ...446, so the quarter-unit form is written; the others keep 7 decimals
    assert len(text.split(".")[1]) == (9 if n in (473977447, -473977453) else 7)
