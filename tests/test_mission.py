"""Mission YAML -> Mission (uvpilot.mission), with the shipped mission files."""

from __future__ import annotations

import dataclasses
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from uvpilot import geo
from uvpilot import shipped
from uvpilot.control.params import ControlParams, HeadingControlParams
from uvpilot.errors import ConfigError, MissionError
from uvpilot.guidance.params import AlosParams, GuidanceParams, LookaheadParams, SwitchingParams
from uvpilot.guidance.route import Route
from uvpilot.mission import Home, Mission, wire_deg, wire_local_m
from uvpilot.loading.fleet import is_fleet_text
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.models.current import CurrentParams
from uvpilot.models.faults import FaultSpec

ROOT = Path(__file__).resolve().parents[1]
MISSIONS = ROOT / "missions"
BAD = MISSIONS / "examples" / "bad"

BASE = """\
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
waypoints:
  - [40, 24]
  - [30, 90]
"""


def parse(text: str) -> Mission:
    return parse_mission(text, "m.yaml")


def error_of(text: str) -> MissionError:
    with pytest.raises(MissionError) as ei:
        parse(text)
    return ei.value


# ---------------------------------------------------------------- shipped files

def good_missions() -> list[Path]:
    """The shipped single-vehicle missions (fleet files list vehicles: tests/test_fleet.py reads those)."""
    return sorted(p for p in MISSIONS.rglob("*.yaml") if BAD not in p.parents and not is_fleet_text(p.read_text()))


def test_a_fleet_file_read_as_one_mission_says_what_it_is():
    with pytest.raises(MissionError, match=r"fleet-three-boats.yaml:\d+: vehicles: this is a fleet file"):
        load_mission(MISSIONS / "fleet-three-boats.yaml")


def test_there_are_shipped_missions():
    names = {p.relative_to(MISSIONS).as_posix() for p in good_missions()}
    assert {"thesis/alos-scenario1.yaml", "thesis/alos-scenario2.yaml", "lake-survey.yaml"} <= names


@pytest.mark.parametrize("path", good_missions(), ids=lambda p: p.relative_to(MISSIONS).as_posix())
def test_every_mission_file_loads(path):
    m = load_mission(path)
    assert m.source == str(path)
    assert len(m.route()) == len(m.waypoints) >= 1


THESIS_WAYPOINTS = np.array([[40.0, 24.0], [30.0, 90.0], [80.0, 100.0], [80.0, 170.0]])


@pytest.mark.parametrize("name", ["alos-scenario1.yaml", "alos-scenario2.yaml"])
def test_thesis_scenarios_hold_the_3_1_4_setup(name):
    m = load_mission(MISSIONS / "thesis" / name)
    assert (m.vehicle, m.vessel, m.frame) == ("usv", "thesis-3.1", "local")
    assert m.speed_mps == 1.5
    assert m.guidance == GuidanceParams(
        law="alos", path="hermite",
        lookahead=LookaheadParams(time_varying=True, min_m=2.0, max_m=6.0, k_e1=4.0, k_e2=1.0),
        alos=AlosParams(k_o=100.0, kappa=2.1),
        switching=SwitchingParams(kind="along_track"),
    )
    assert m.route() == Route.simple(THESIS_WAYPOINTS, 1.5)
    sim = m.sim
    assert (sim.start.north_m, sim.start.east_m, sim.start.heading_rad) == (0.0, 0.0, 0.0)
    assert sim.current == CurrentParams(speed_mps=0.3, direction_rad=math.pi / 6)
    assert (sim.duration_s, sim.seed, sim.faults, sim.waves, sim.dt_s) == (400.0, 1, (), None, 0.02)


def test_scenario2_differs_from_scenario1_only_by_source_lines():
    m1 = load_mission(MISSIONS / "thesis" / "alos-scenario1.yaml")
    m2 = load_mission(MISSIONS / "thesis" / "alos-scenario2.yaml")
    same_lines = tuple(dataclasses.replace(w2, line=w1.line) for w1, w2 in zip(m1.waypoints, m2.waypoints))
    assert dataclasses.replace(m2, source=m1.source, waypoints=same_lines) == m1


def test_lake_survey_is_five_lanes_60_m_long_12_m_apart():
    m = load_mission(MISSIONS / "lake-survey.yaml")
    assert m.frame == "global" and m.home == Home(31.3, 121.4, 0.0)
    assert m.guidance.path == "straight" and m.guidance.law == "alos" and m.guidance.lookahead.time_varying
    ne = m.route().waypoints_ne
    lanes = [(20.0, 10.0), (80.0, 10.0), (80.0, 22.0), (20.0, 22.0), (20.0, 34.0),
             (80.0, 34.0), (80.0, 46.0), (20.0, 46.0), (20.0, 58.0), (80.0, 58.0)]
    # 7 decimals: half of 1e-7 deg is 5.5 mm of latitude and 4.8 mm of longitude at 31.3 N
    assert np.max(np.abs(ne - np.array(lanes))) < 6e-3
    legs = np.hypot(*np.diff(ne, axis=0).T)
    assert legs[0::2] == pytest.approx([60.0] * 5, abs=0.012)   # lanes
    assert legs[1::2] == pytest.approx([12.0] * 4, abs=0.012)   # cross-overs
    # the file holds geo.geodetic_from_ned of the lanes, to 7 decimals
    for w, (n, e) in zip(m.waypoints, lanes):
        lat, lon = geo.geodetic_from_ned(n, e, 31.3, 121.4)
        assert (w.a, w.b) == (round(lat, 7), round(lon, 7))
    sim = m.sim
    assert sim.faults == (FaultSpec(actuator="rudder", kind="loe", start_s=60.0, end_s=200.0, value=0.4),)
    assert sim.current == CurrentParams(speed_mps=0.25, direction_rad=math.radians(60.0))
    assert (sim.duration_s, sim.seed) == (600.0, 7)


@pytest.mark.parametrize(
    "name, line, field, text",
    [
        ("unknown-key.yaml", 10, "guidance.alos.k_0", "unknown key 'k_0' (did you mean 'k_o'?)"),
        ("nan-current.yaml", 12, "sim.current.speed_mps", "expected a finite number >= 0, got .nan"),
        ("negative-speed.yaml", 9, "waypoints[1].speed_mps", "expected a number > 0, got -1"),
        ("no-waypoints.yaml", 6, "waypoints", "expected at least one waypoint"),
    ],
)
def test_bad_example_files(name, line, field, text):
    with pytest.raises(MissionError) as ei:
        load_mission(BAD / name)
    e = ei.value
    assert (e.file, e.line, e.field) == (str(BAD / name), line, field)
    assert text in e.message


def test_every_bad_example_is_tested():
    assert {p.name for p in BAD.glob("*.yaml")} == {
        "unknown-key.yaml", "nan-current.yaml", "negative-speed.yaml", "no-waypoints.yaml"}


def test_unreadable_file():
    with pytest.raises(MissionError, match="cannot read the file"):
        load_mission(MISSIONS / "does-not-exist.yaml")


# ---------------------------------------------------------------- defaults and forms

def test_defaults_of_a_minimal_mission():
    m = parse(BASE)
    assert m.home == Home(0.0, 0.0, 0.0)
    assert m.guidance == GuidanceParams(path="hermite")
    assert m.control == ControlParams()
    assert m.sim is None
    assert [(w.a, w.b, w.line) for w in m.waypoints] == [(40.0, 24.0, 6), (30.0, 90.0, 7)]


def test_mission_is_frozen():
    m = parse(BASE)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.speed_mps = 2.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        m.route().waypoints_ne[0, 0] = 1.0


def test_constant_lookahead_forms_and_switching_mapping():
    m = parse(BASE + "guidance:\n  law: ilos\n  lookahead: 4\n  ilos: {sigma: 0.3}\n"
              "  switching: {kind: circle, acceptance_radius_m: 5}\n")
    assert m.guidance.law == "ilos" and m.guidance.ilos.sigma == 0.3
    assert m.guidance.lookahead == LookaheadParams(time_varying=False, delta_m=4.0)
    assert m.guidance.switching == SwitchingParams(kind="circle", acceptance_radius_m=5.0)
    m2 = parse(BASE + "guidance: {lookahead: {delta_m: 4}}\n")
    assert m2.guidance.lookahead == m.guidance.lookahead


def test_alos_bounds_in_degrees_become_radians():
    m = parse(BASE + "guidance:\n  alos: {beta_min_deg: -10, beta_max_deg: 15}\n")
    assert m.guidance.alos.beta_min_rad == math.radians(-10.0)
    assert m.guidance.alos.beta_max_rad == math.radians(15.0)


def test_control_section_with_inf_integral_time():
    m = parse(BASE + "control:\n  heading: {omega_n_rad_s: 0.8, zeta: 1, integral_time_s: .inf}\n"
              "  speed: {integral_time_s: 20}\n")
    assert m.control.heading == HeadingControlParams(omega_n_rad_s=0.8, zeta=1.0, integral_time_s=math.inf)
    assert m.control.speed.integral_time_s == 20.0 and m.control.speed.bandwidth_rad_s == 1.0


def test_waypoint_mapping_form_overrides_reach_the_route():
    m = parse(BASE + "  - {north_m: 80, east_m: 100, acceptance_radius_m: 3, speed_mps: 1.25}\n")
    r = m.route()
    assert r.speeds_mps == (1.5, 1.5, 1.25)
    assert r.acceptance_radii_m == (None, None, 3.0)
    assert r.mission_seq == (0, 1, 2)
    assert m.waypoints[2].line == 8


def test_sim_section_with_waves_gauss_markov_current_and_faults():
    m = parse(BASE + """\
sim:
  start: {north_m: -5, east_m: 2, heading_deg: 90, speed_mps: 1}
  current: {kind: gauss_markov, speed_mps: 0.3, direction_deg: -45, mu0_per_s: 0.01,
            sigma: 0.02, min_mps: 0.1, max_mps: 0.5}
  waves: {gain: 1, omega0_rad_s: 0.8, zeta: 0.1, noise_std: 1, sway_n: 0.5, yaw_nm: 0.05}
  duration_s: 120
  seed: 3
  dt_s: 0.05
  faults:
    - {actuator: rudder, kind: bias, value: 0.2, start_s: 20, end_s: 100}
    - {actuator: thrust, kind: outage, start_s: 50}
    - {actuator: rudder, kind: stuck, start_s: 10, end_s: 11}
""")
    s = m.sim
    assert (s.start.north_m, s.start.east_m, s.start.heading_rad, s.start.speed_mps) == (-5.0, 2.0, math.pi / 2, 1.0)
    assert s.current == CurrentParams(speed_mps=0.3, direction_rad=-math.pi / 4, kind="gauss_markov",
                                      mu0_per_s=0.01, sigma=0.02, min_mps=0.1, max_mps=0.5)
    assert (s.waves.sway_n, s.waves.yaw_nm, s.waves.surge_n) == (0.5, 0.05, 0.0)
    assert (s.duration_s, s.seed, s.dt_s) == (120.0, 3, 0.05)
    assert s.faults == (
        FaultSpec("rudder", "bias", 20.0, 100.0, 0.2),
        FaultSpec("thrust", "outage", 50.0, math.inf, None),
        FaultSpec("rudder", "stuck", 10.0, 11.0, None),
    )


# ---------------------------------------------------------------- wire resolution

def test_global_coordinates_are_rounded_to_1e_7_deg():
    m = parse("""\
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.300000049, lon_deg: 121.40000001, alt_m: 1.1}
speed_mps: 1.3
waypoints:
  - [31.30012345678, 121.40098765432]
  - {lat_deg: 31.3001, lon_deg: 121.4, acceptance_radius_m: 2.7}
""")
    assert m.home == Home(31.3, 121.4, float(np.float32(1.1)))
    w = m.waypoints[0]
    assert (w.a, w.b) == (313001235 / 1e7, 1214009877 / 1e7)
    # exactly what a MISSION_ITEM_INT receiver rebuilds from the int32 x, y
    for v in (w.a, w.b, m.home.lat_deg, m.home.lon_deg):
        assert int(round(v * 1e7)) / 1e7 == v
    assert m.speed_mps == 1.2999999523162842  # float32(1.3)
    assert m.waypoints[1].acceptance_radius_m == 2.700000047683716  # float32(2.7)


def test_local_coordinates_are_rounded_to_1e_4_m():
    m = parse(BASE.replace("[40, 24]", "[40.123456, -24.00004]"))
    assert (m.waypoints[0].a, m.waypoints[0].b) == (401235 / 1e4, -240000 / 1e4)


def test_rounding_is_idempotent_so_an_uploaded_mission_is_bit_identical():
    text = BASE.replace("[40, 24]", "[40.123456, 24.00004]").replace("speed_mps: 1.5", "speed_mps: 1.3")
    m = parse(text)
    w = m.waypoints[0]
    again = parse(BASE.replace("[40, 24]", f"[{w.a!r}, {w.b!r}]").replace("speed_mps: 1.5", f"speed_mps: {m.speed_mps!r}"))
    assert again == m and again.route() == m.route()


@pytest.mark.parametrize("v", [0.0, 31.3, -33.86785, 121.4000001, 179.9999999, -180.0, 12.34567894999])
def test_wire_deg_matches_int32_deg_e7(v):
    x = int(round(v * 1e7))
    assert wire_deg(v) == x / 1e7 and abs(x) < 2**31


def test_wire_local_m_refuses_nothing_finite_and_keeps_overflow_infinite():
    assert wire_local_m(0.00005001) == 0.0001
    assert wire_local_m(1e305) == math.inf


def test_route_converts_global_waypoints_about_home():
    m = parse("""\
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4}
speed_mps: 1.5
waypoints:
  - [31.30001, 121.4]
  - [31.3, 121.40001]
  - [31.301, 121.401]
""")
    ne = m.route().waypoints_ne
    # 1e-5 deg of latitude at 31.3 N is R_M * 1.745329e-7 = 1.10875 m, of longitude 0.95204 m
    assert ne[0] == pytest.approx([1.10875, 0.0], abs=1e-5)
    assert ne[1] == pytest.approx([0.0, 0.95204], abs=1e-5)
    n, e = geo.ned_from_geodetic(31.301, 121.401, 31.3, 121.4)
    assert tuple(ne[2]) == (n, e)


def test_local_route_is_the_waypoints():
    m = parse(BASE)
    np.testing.assert_array_equal(m.route().waypoints_ne, [[40.0, 24.0], [30.0, 90.0]])


def test_vessel_by_relative_path_from_the_mission_directory(tmp_path):
    (tmp_path / "boats").mkdir()
    shutil.copy(shipped.vessel_file("thesis-3.2"), tmp_path / "boats" / "mine.yaml")
    f = tmp_path / "m.yaml"
    f.write_text(BASE.replace("thesis-3.1", "boats/mine.yaml"))
    m = load_mission(f)
    assert m.vessel == str((tmp_path / "boats" / "mine.yaml").resolve())


def test_broken_vessel_file_is_reported_in_that_file(tmp_path):
    v = tmp_path / "v.yaml"
    v.write_text(shipped.vessel_file("thesis-3.1").read_text().replace("m11: 1.956", "m11: -1"))
    f = tmp_path / "m.yaml"
    f.write_text(BASE.replace("thesis-3.1", "v.yaml"))
    with pytest.raises(ConfigError) as ei:
        load_mission(f)
    assert ei.value.file == str(v.resolve()) and ei.value.field == "m11" and ei.value.line == 8


# ---------------------------------------------------------------- errors

SIM = "sim:\n  duration_s: 100\n"
GLOBAL = """\
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4}
speed_mps: 1.5
waypoints:
  - [31.3001, 121.4001]
"""


@pytest.mark.parametrize(
    "text, line, field, message",
    [
        # unknown keys
        (BASE + "speed: 2\n", 8, "speed", "unknown key 'speed' (did you mean 'speed_mps'?); allowed keys: "
         "vehicle, vessel, frame, home, speed_mps, path, guidance, control, waypoints, return_to_launch, sim"),
        (BASE + SIM + "  current: {speed_mps: 0.3, dir_deg: 30}\n", 10, "sim.current.dir_deg", "unknown key 'dir_deg'"),
        (BASE + "guidance:\n  alos: {k_o: 1, gamma: 2}\n", 9, "guidance.alos.gamma", "allowed keys: k_o, kappa"),
        # wrong types
        (BASE + SIM + "  current:\n    speed_mps: fast\n", 11, "sim.current.speed_mps",
         "expected a number >= 0, got 'fast'"),
        (BASE.replace("speed_mps: 1.5", "speed_mps: yes"), 4, "speed_mps", "got true (a boolean"),
        (BASE.replace("waypoints:\n  - [40, 24]\n  - [30, 90]\n", "waypoints: {north_m: 1, east_m: 2}\n"),
         5, "waypoints", "expected a list of waypoints, got a mapping"),
        (BASE + "guidance: [alos]\n", 8, "guidance", "expected a mapping, got a list"),
        (BASE + "guidance: {lookahead: far}\n", 8, "guidance.lookahead", "expected a number (constant lookahead"),
        # missing keys: the line of the parent mapping
        ("# c\nvehicle: usv\nframe: local\nspeed_mps: 1\nwaypoints: [[1, 2]]\n", 2, None, "missing required key 'vessel'"),
        (BASE + "sim:\n  seed: 2\n", 8, "sim", "missing required key 'duration_s' in sim"),
        (BASE + "  - {north_m: 1}\n", 8, "waypoints[2]", "missing required key 'east_m'"),
        (BASE.replace("  - [40, 24]\n  - [30, 90]\n", "").replace("waypoints:\n", ""), 1, None,
         "missing required key 'waypoints'"),
        (GLOBAL.replace("home: {lat_deg: 31.3, lon_deg: 121.4}\n", ""), 3, "frame", "frame: global needs home"),
        # no waypoints
        (BASE.replace("waypoints:\n  - [40, 24]\n  - [30, 90]\n", "waypoints: []\n"), 5, "waypoints",
         "expected at least one waypoint"),
        (BASE.replace("waypoints:\n  - [40, 24]\n  - [30, 90]\n", "waypoints:\n"), 5, "waypoints",
         "expected a list of waypoints, got null"),
        # NaN and inf
        (BASE.replace("speed_mps: 1.5", "speed_mps: .nan"), 4, "speed_mps", "expected a finite number > 0, got .nan"),
        (BASE.replace("[30, 90]", "[.nan, 90]"), 7, "waypoints[1].north_m", "got .nan"),
        (BASE + "sim:\n  duration_s: .inf\n", 9, "sim.duration_s", "got .inf"),
        (BASE + "control: {speed: {bandwidth_rad_s: .inf}}\n", 8, "control.speed.bandwidth_rad_s", "got .inf"),
        # speeds
        (BASE.replace("speed_mps: 1.5", "speed_mps: 0"), 4, "speed_mps", "expected a number > 0, got 0"),
        (BASE.replace("speed_mps: 1.5", "speed_mps: -2"), 4, "speed_mps", "expected a number > 0, got -2"),
        (BASE + "  - {north_m: 1, east_m: 2, speed_mps: 0}\n", 8, "waypoints[2].speed_mps", "> 0, got 0"),
        (BASE + SIM + "  start: {speed_mps: -1}\n", 10, "sim.start.speed_mps", ">= 0, got -1"),
        # latitude / longitude
        (GLOBAL.replace("lat_deg: 31.3,", "lat_deg: 91,"), 4, "home.lat_deg",
         "expected a number >= -90 and <= 90, got 91"),
        (GLOBAL.replace("[31.3001, 121.4001]", "[-90.5, 121.4]"), 7, "waypoints[0].lat_deg", "got -90.5"),
        (GLOBAL.replace("[31.3001, 121.4001]", "[31.3, 181]"), 7, "waypoints[0].lon_deg",
         "expected a number >= -180 and <= 180, got 181"),
        (GLOBAL.replace("lat_deg: 31.3,", "lat_deg: 90,"), 4, "home.lat_deg", "a home at a pole"),
        # distance from home: 1 deg of latitude is 110.9 km, 100.0001 km local
        (GLOBAL.replace("[31.3001, 121.4001]", "[32.3, 121.4]"), 7, "waypoints[0]",
         "waypoint is 110.875 km from home; expected within 100 km"),
        (BASE.replace("[30, 90]", "[100000.1, 0]"), 7, "waypoints[1]", "waypoint is 100.000 km from home"),
        # 3 numbers for a USV
        (BASE.replace("[30, 90]", "[30, 90, 5]"), 7, "waypoints[1]",
         "a USV waypoint takes 2 numbers [north_m, east_m], got 3"),
        (GLOBAL.replace("[31.3001, 121.4001]", "[31.3001, 121.4001, 10]"), 7, "waypoints[0]",
         "takes 2 numbers [lat_deg, lon_deg], got 3"),
        (BASE + "  - {lat_deg: 31.3, lon_deg: 121.4}\n", 8, "waypoints[2].lat_deg",
         "lat_deg belongs to frame: global; this mission's frame is local"),
        (BASE + "  - 5\n", 8, "waypoints[2]", "expected a waypoint [north_m, east_m] or a mapping"),
        # vessel and vehicle
        (BASE.replace("thesis-3.1", "titanic"), 2, "vessel",
         "unknown vessel 'titanic'; available vessels: thesis-3.1, thesis-3.2"),
        (BASE.replace("thesis-3.1", "nowhere/boat.yaml"), 2, "vessel", "vessel file 'nowhere/boat.yaml' not found"),
        (BASE.replace("vehicle: usv", "vehicle: quadrotor"), 2, "vessel",
         "a quadrotor mission has no vessel; it names an airframe"),
        (BASE.replace("vehicle: usv", "vehicle: blimp"), 1, "vehicle", "expected one of usv, quadrotor, fixedwing; got 'blimp'"),
        (BASE.replace("frame: local", "frame: ecef"), 3, "frame", "expected one of local, global"),
        (BASE + "path: spline\n", 8, "path", "expected one of straight, hermite; got 'spline'"),
        # faults
        (BASE + SIM + "  faults: [{actuator: rudder, kind: bias, value: 0.2, start_s: 50, end_s: 20}]\n",
         10, "sim.faults[0].end_s", "expected end_s > start_s = 50, got 20"),
        (BASE + SIM + "  faults:\n    - {actuator: rudder, kind: loe, value: 1.5, start_s: 5}\n",
         11, "sim.faults[0].value", "expected a number >= 0 and <= 1, got 1.5"),
        (BASE + SIM + "  faults:\n    - {actuator: rudder, kind: outage, value: 1, start_s: 5}\n",
         11, "sim.faults[0].value", "an outage fault takes no value"),
        (BASE + SIM + "  faults:\n    - {actuator: sail, kind: outage, start_s: 5}\n",
         11, "sim.faults[0].actuator", "expected one of rudder, thrust"),
        (BASE + SIM + "  faults:\n    - {actuator: rudder, kind: outage, start_s: 150}\n",
         11, "sim.faults[0].start_s", "before the end of the run (sim.duration_s = 100)"),
        (BASE + SIM + "  faults: {actuator: rudder}\n", 10, "sim.faults", "expected a list, got a mapping"),
        # guidance names and values
        (BASE + "guidance:\n  law: pure_pursuit\n", 9, "guidance.law",
         "expected one of los, ilos, alos; got 'pure_pursuit'"),
        (BASE + "guidance: {switching: circles}\n", 8, "guidance.switching", "expected one of along_track, circle"),
        (BASE + "guidance:\n  lookahead: {delta_m: 4, min_m: 2}\n", 9, "guidance.lookahead.min_m", "not both"),
        (BASE + "guidance:\n  lookahead: {min_m: 6, max_m: 2}\n", 9, "guidance.lookahead.max_m",
         "expected min_m <= max_m, got min_m = 6 and max_m = 2"),
        (BASE + "guidance:\n  lookahead: {}\n", 9, "guidance.lookahead", "expected delta_m"),
        (BASE + "guidance:\n  alos: {beta_min_deg: 5, beta_max_deg: 5}\n", 9, "guidance.alos.beta_max_deg",
         "expected beta_min_deg < beta_max_deg"),
        # sim numbers
        (BASE + "sim:\n  duration_s: 10\n  dt_s: 0.5\n", 10, "sim.dt_s", "expected a number > 0 and <= 0.1, got 0.5"),
        (BASE + "sim:\n  duration_s: 10\n  seed: 1.5\n", 10, "sim.seed", "expected an integer >= 0, got 1.5"),
        (BASE + "sim:\n  duration_s: 10\n  seed: -1\n", 10, "sim.seed", "expected an integer >= 0, got -1"),
        (BASE + SIM + "  current: {speed_mps: 0.3, sigma: 0.1}\n", 10, "sim.current.sigma",
         "sigma only applies to kind: gauss_markov"),
        # a dataclass check re-raised at its section
        (BASE + SIM + "  current:\n    kind: gauss_markov\n    speed_mps: 0.3\n    min_mps: 0.5\n", 10,
         "sim.current", "current speed must lie within [min_mps, max_mps]"),
        (BASE.replace("speed_mps: 1.5", "speed_mps: 1.0e39"), 4, "speed_mps",
         "survives MAVLink rounding, got 1e+39 -> .inf"),  # float32 tops out at 3.4e38
        # YAML level
        ("- [40, 24]\n", 1, None, "expected a mapping of keys at the top level, got a list"),
        (BASE + "speed_mps: 2\n", 8, "", "duplicate key 'speed_mps' (first at line 4)"),
        (BASE + "sim: {duration_s: 1\n", 9, "", "YAML syntax error"),
    ],
)
def test_errors_name_line_field_and_expectation(text, line, field, message):
    e = error_of(text)
    assert e.file == "m.yaml"
    assert e.line == line, str(e)
    assert (e.field or "") == (field or ""), str(e)
    assert message in e.message, str(e)


def test_error_text_format():
    e = error_of(BASE + SIM + "  current:\n    speed_mps: fast\n")
    assert str(e) == "m.yaml:11: sim.current.speed_mps: expected a number >= 0, got 'fast'"


def test_parse_mission_text_and_relative_vessel_from_base_dir(tmp_path):
    shutil.copy(shipped.vessel_file("thesis-3.1"), tmp_path / "v.yaml")
    m = parse_mission(BASE.replace("thesis-3.1", "v.yaml"), "<text>", base_dir=tmp_path)
    assert m.vessel == str((tmp_path / "v.yaml").resolve())


@pytest.mark.parametrize("n, disturbance", [
    (1, ("sway", "constant", -0.4, 60.0, 140.0, 0.0)),
    (2, ("sway", "sine", 0.4, 60.0, math.inf, 0.1)),
    (3, ("sway", "constant", 0.5, 60.0, 140.0, 0.0)),
])
def test_sf_scenarios_hold_the_3_2_5_setup(n, disturbance):
    from uvpilot.models.disturbance import DisturbanceSpec

    m = load_mission(MISSIONS / "thesis" / f"sf-scenario{n}.yaml")
    assert (m.vessel, m.speed_mps, m.control.law, m.control.sf.design_speed_mps) == (
        "thesis-3.2", pytest.approx(0.1), "sf-controller-3", 0.1)
    assert m.guidance.path == "straight"
    np.testing.assert_array_equal(m.route().waypoints_ne, [[0.0, 2.0], [20.0, 2.0]])
    assert m.sim is not None
    assert (m.sim.start.north_m, m.sim.start.east_m, m.sim.start.speed_mps) == (1.6, 1.0, 0.1)
    assert m.sim.start.heading_rad == pytest.approx(math.pi / 2)
    assert m.sim.disturbances == (DisturbanceSpec(*disturbance),)


# ---------------------------------------------------------------- vessel dynamics and payload (4.4)

BASE43 = BASE.replace("thesis-3.1", "thesis-4.3")


def test_the_vessels_dynamics_come_with_the_mission():
    m43 = parse(BASE43 + SIM)
    assert m43.sim is not None and m43.sim.dynamics.kind == "lpv-178"
    # Table 4.3's model at the vessel file's start mass 23.8 kg: d33 = 1.9 + 0.046 * 23.8
    lpv = m43.sim.dynamics.lpv
    assert m43.sim.dynamics.mass_kg == 23.8 and lpv is not None
    assert lpv.d33_0 + lpv.d33_per_kg * 23.8 == pytest.approx(2.9948, abs=1e-12)
    assert m43.sim.payload == ()
    m31 = parse(BASE + SIM)
    assert m31.sim is not None and m31.sim.dynamics.kind == "3dof" and m31.sim.dynamics.lpv is None


def test_payload_changes_are_read_in_time_order():
    from uvpilot.mission import PayloadChange

    m = parse(BASE43 + SIM + "  payload:\n    - {t_s: 0, mass_kg: 63.8}\n    - {t_s: 50, mass_kg: 30}\n")
    assert m.sim is not None
    assert m.sim.payload == (PayloadChange(0.0, 63.8), PayloadChange(50.0, 30.0))


@pytest.mark.parametrize("payload, line, field, words", [
    ("  payload:\n    - {t_s: 1, mass_kg: 0}\n", 11, "sim.payload[0].mass_kg", "expected a number > 0"),
    ("  payload:\n    - {t_s: 1, mass_kg: -5}\n", 11, "sim.payload[0].mass_kg", "expected a number > 0"),
    ("  payload:\n    - {t_s: 100, mass_kg: 40}\n", 11, "sim.payload[0].t_s", "before the end of the run"),
    ("  payload:\n    - {t_s: -1, mass_kg: 40}\n", 11, "sim.payload[0].t_s", "expected a number >= 0"),
    ("  payload:\n    - {t_s: 5, mass_kg: 40}\n    - {t_s: 5, mass_kg: 50}\n", 12, "sim.payload[1].t_s",
     "increasing time"),
    ("  payload:\n    - {t_s: 5, kg: 40}\n", 11, "sim.payload[0].kg", None),
    ("  payload: {t_s: 5, mass_kg: 40}\n", 10, "sim.payload", "expected a list"),
])
def test_bad_payload_is_reported_with_line_and_field(payload, line, field, words):
    e = error_of(BASE43 + SIM + payload)
    assert (e.file, e.line, e.field) == ("m.yaml", line, field)
    if words is not None:
        assert words in e.message


def test_payload_needs_a_vessel_whose_dynamics_depend_on_the_mass():
    e = error_of(BASE + SIM + "  payload:\n    - {t_s: 1, mass_kg: 40}\n")
    assert (e.line, e.field) == (10, "sim.payload")
    assert "dynamics: lpv-178" in e.message and "dynamics: 3dof" in e.message


def test_a_sway_disturbance_is_refused_for_the_sway_free_lpv_model():
    e = error_of(BASE43 + SIM + "  disturbances:\n    - {axis: sway, kind: constant, accel_mps2: 0.1}\n")
    assert (e.line, e.field) == (11, "sim.disturbances[0].axis") and "no sway" in e.message
    m = parse(BASE43 + SIM + "  disturbances:\n    - {axis: yaw, kind: constant, accel_rad_s2: 0.1}\n")
    assert m.sim is not None and m.sim.disturbances[0].axis == "yaw"


def _vessel_43(tmp_path: Path, old: str, new: str) -> Path:
    v = tmp_path / "v43.yaml"
    text = shipped.vessel_file("thesis-4.3").read_text()
    assert old in text
    v.write_text(text.replace(old, new))
    (tmp_path / "m.yaml").write_text(BASE.replace("thesis-3.1", "v43.yaml") + SIM)
    return v


@pytest.mark.parametrize("old, new, field, words", [
    # m11 = m + 2 = 25.8 kg at 23.8 kg: 26 is 0.8 % off, beyond the 0.1 % allowed
    ("m11: 25.8", "m11: 26.0", "m11", "expected the LPV model's m11 = 25.8"),
    # at 30 kg the LPV model has m11 = 32 and d33 = 3.28: the file's 23.8 kg numbers no longer fit
    ("mass_kg: 23.8", "mass_kg: 30", "m11", "m11 = 32"),
    ("dynamics: lpv-178", "dynamics: 6dof", "dynamics", "expected one of 3dof, lpv-178"),
    ("dynamics: lpv-178", "dynamics: 3dof", "lpv", "only applies to dynamics: lpv-178"),
    ("params: thesis-table-4.3", "params: no-such-table", "lpv.params", "no LPV parameter file"),
])
def test_bad_vessel_dynamics_are_reported_in_the_vessel_file(tmp_path, old, new, field, words):
    v = _vessel_43(tmp_path, old, new)
    with pytest.raises(MissionError) as ei:
        load_mission(tmp_path / "m.yaml")
    assert ei.value.file == str(v.resolve()) and ei.value.field == field and ei.value.line is not None
    assert words in ei.value.message
LOITER_RTL_YAML = """
vehicle: usv
vessel: thesis-3.1
speed_mps: 1.5
return_to_launch: true
waypoints:
  - {north_m: 30, east_m: 0, loiter_s: 12.5, acceptance_radius_m: 3}
  - [30, 30]
sim: {duration_s: 200, start: {north_m: -5, east_m: 2}}
"""


def test_loiter_s_and_return_to_launch_make_the_route() -> None:
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.mavlink.mission_items import items_to_route, mission_to_items, waypoint_seqs
    m = parse_mission(LOITER_RTL_YAML, "m.yaml")
    assert m.return_to_launch and m.waypoints[0].loiter_s == 12.5 and m.waypoints[1].loiter_s == 0.0
    r = m.route()
    # the launch point is the sim start: (-5, 2), held at the end
    assert r.waypoints_ne.tolist() == [[30, 0], [30, 30], [-5, 2]]
    assert r.loiter_s == (12.5, 0.0, 0.0) and r.hold_at_end and r.mission_seq == (0, 1, 2)
    items = mission_to_items(m)  # ArduPilot's convention: item 0 the home
    assert [it.command for it in items] == [mavlink2.MAV_CMD_NAV_WAYPOINT, mavlink2.MAV_CMD_DO_CHANGE_SPEED,
                                            mavlink2.MAV_CMD_NAV_LOITER_TIME, mavlink2.MAV_CMD_NAV_WAYPOINT,
                                            mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH]
    assert items[2].param1 == 12.5 and items[2].param3 == 3.0
    back = items_to_route(items, 0.0, 0.0, 9.9, home_ne=m.launch_ne())
    assert back == dataclasses.replace(r, mission_seq=waypoint_seqs(m)) and back.mission_seq == (2, 3, 4)


@pytest.mark.parametrize("bad, message", [
    ("loiter_s: -1", "expected a number >= 0"),
    ("loiter_s: soon", "expected a number"),
])
def test_loiter_s_is_checked(bad: str, message: str) -> None:
    text = LOITER_RTL_YAML.replace("loiter_s: 12.5", bad)
    with pytest.raises(MissionError, match=message):
        parse_mission(text, "m.yaml")


def test_return_to_launch_must_be_a_boolean() -> None:
    with pytest.raises(MissionError, match="return_to_launch: expected true or false"):
        parse_mission(LOITER_RTL_YAML.replace("return_to_launch: true", "return_to_launch: 1"), "m.yaml")


def test_an_lpv_law_needs_a_vessel_with_an_lpv_model():
    text = ("vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.0\ncontrol:\n  law: lpv-ftc\n"
            "waypoints: [[10, 0]]\n")
    with pytest.raises(MissionError) as ei:
        parse_mission(text, "m.yaml")
    assert str(ei.value).startswith("m.yaml:5: control.law: control law lpv-ftc is designed on the vessel's LPV "
                                    "model (178); vessel thesis-3.1 has none"), str(ei.value)
    ok = parse_mission(text.replace("thesis-3.1", "thesis-4.3"), "m.yaml")
    assert ok.control.law == "lpv-ftc"
