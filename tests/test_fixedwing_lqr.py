"""The fixed-wing inner loop (233) and the kind flying a mission (uvpilot.control.fixedwing_lqr, vehicles/fixedwing)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.control.fixedwing_lqr import FIXEDWING_LAWS, FwLqrServo, make_fixedwing_law
from uvpilot.errors import MissionError
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.loading.missions import load_mission, parse_mission
from uvpilot.models.fixedwing import FixedWingSim
from uvpilot.shipped import mission_file
from uvpilot.sitl.inprocess import run_mission
from uvpilot.vehicles.failsafe_actions import Action, Cause
from uvpilot.vehicles.modes import Mode, decode_set_mode, encode_custom_mode
from uvpilot.vehicles.registry import vehicle_kind

DT = 0.02
LIMIT = math.radians(25.0)        # (238), the surfaces
THROTTLE_LIMIT = 9.463             # the airframe file's throttle range (its comment derives it)


def _within_limits(u: np.ndarray) -> bool:
    return bool(np.all(np.abs(u) <= np.array([LIMIT, THROTTLE_LIMIT, LIMIT, LIMIT]) + 1e-12))


@pytest.fixture(scope="module")
def airframe():
    return load_fixedwing_airframe("thesis-5.3")


def _fly(airframe, reference: np.ndarray, seconds: float, altitude_m: float = 300.0
         ) -> tuple[np.ndarray, np.ndarray, FixedWingSim]:
    """fw-lqr on the model from a trimmed start at ``altitude_m``; rows of y = [v, chi, h]."""
    sim = FixedWingSim(airframe, DT)
    sim.reset(0.0, 0.0, altitude_m, 0.0)
    law = FwLqrServo(airframe, DT)
    ys, us = [], []
    for k in range(int(round(seconds / DT))):
        u, _ = law.step(DT, np.append(sim.x, sim.up_m), reference)
        us.append(sim.step(k * DT, u))
        ys.append((sim.x[0], sim.course_rad, sim.up_m))
    return np.array(ys), np.array(us), sim


def test_the_closed_loop_is_stable(airframe) -> None:
    law = FwLqrServo(airframe, DT)
    assert np.max(np.abs(law.closed_loop_eigenvalues())) < 1.0
    assert law.K.shape == (4, 13)  # [z_v, z_chi, z_h | nine states | h]


def test_the_throttle_range_is_the_trim_thrust_either_side(airframe) -> None:
    # level trim: thrust = drag, X_u = -2 D_0 / (m V) for a drag ~ V^2, so D_0 / m = -X_u V / 2 = 2.32 m/s^2;
    # trim at half the full thrust and idle at none: the throttle spans +-D_0 / m / X_dt about trim
    d0 = -airframe.a_long[0, 0] * airframe.trim_speed_mps / 2.0
    assert d0 == pytest.approx(2.3213, abs=1e-4)
    assert airframe.throttle_limit == pytest.approx(d0 / airframe.b_long[0, 1], rel=1e-4)
    assert airframe.input_limits == pytest.approx([LIMIT, THROTTLE_LIMIT, LIMIT, LIMIT])


def test_the_altitude_row_is_the_linearised_climb_rate(airframe) -> None:
    # h' = V sin(theta - alpha) ~ V_trim (theta - alpha): 139 m/s and a 1 deg flight path climb 2.43 m/s
    A, B, C = airframe.tracking_matrices()
    x = np.zeros(10)
    x[3], x[1] = math.radians(3.0), math.radians(2.0)
    assert (A @ x)[9] == pytest.approx(139.0 * math.radians(1.0), rel=1e-12)
    assert np.all(B[9] == 0.0)
    assert C @ np.array([1.0, 0, 0, 0, 0.1, 0, 0, 0, 0.2, 300.0]) == pytest.approx([1.0, 0.3, 300.0])


@pytest.mark.parametrize("step_deg", [5.0, 20.0, 90.0])
def test_a_course_step_settles_within_2_percent_without_steady_error(airframe, step_deg: float) -> None:
    ys, us, _ = _fly(airframe, np.array([0.0, math.radians(step_deg), 300.0]), 90.0)
    err = np.degrees(ys[:, 1]) - step_deg
    t = np.arange(len(err)) * DT
    late = t > 60.0
    assert np.max(np.abs(err[late])) < 0.02 * step_deg
    assert abs(err[-1]) < 1e-4 * step_deg  # the integral leaves no steady-state error
    assert _within_limits(us)  # (238)
    assert np.max(np.abs(ys[:, 0])) < 2.0  # the speed barely moves in a turn (decoupled model)
    assert np.max(np.abs(ys[:, 2] - 300.0)) < 1e-6  # nor the altitude: the lateral motion leaves it alone


@pytest.mark.parametrize("step_mps", [-11.0, 5.0, 11.0])
def test_a_speed_step_settles_without_steady_error_and_at_its_altitude(airframe, step_mps: float) -> None:
    # without the altitude loop a follower asked for 11 m/s over trim flew it as a dive (300 m lost in 32 s)
    ys, us, sim = _fly(airframe, np.array([step_mps, 0.0, 300.0]), 200.0)
    t = np.arange(len(ys)) * DT
    assert np.max(np.abs(ys[t > 150.0, 0] - step_mps)) < 0.02 * abs(step_mps)
    assert _within_limits(us)
    assert abs(sim.course_rad) < 1e-9
    assert np.max(np.abs(ys[:, 2] - 300.0)) < 10.0      # within the allowed excursion of Bryson's rule
    assert abs(ys[-1, 2] - 300.0) < 0.05                # and back on it: the altitude integral
    assert abs(sim.flight_path_rad) < 1e-4              # level at the new speed


def test_a_climb_is_flown_at_the_clipped_error_s_rate_and_settles(airframe) -> None:
    # a 200 m climb: the error is clipped to 10 m, so the aircraft climbs at the rate a 10 m error asks
    # for, steadily, rather than pitching up as the linear law would for 200 m, then settles on it
    ys, us, sim = _fly(airframe, np.array([0.0, 0.0, 500.0]), 200.0)
    t = np.arange(len(ys)) * DT
    rate = np.gradient(ys[:, 2], DT)
    climbing = (ys[:, 2] > 320.0) & (ys[:, 2] < 480.0)
    assert np.ptp(rate[climbing]) < 0.05 * np.max(rate[climbing])   # a steady climb
    assert abs(ys[-1, 2] - 500.0) < 0.05 and np.max(ys[:, 2]) < 510.0
    assert np.max(np.abs(ys[:, 0])) < 2.0 and _within_limits(us)
    assert t[np.argmax(ys[:, 2] > 490.0)] < 150.0


def test_laws_are_chosen_by_name(airframe) -> None:
    assert isinstance(make_fixedwing_law("fw-lqr", airframe, DT), FwLqrServo)
    with pytest.raises(ValueError, match="unknown fixed-wing law 'pid'; expected one of fw-lqr, fw-mrac, fw-mrac-classic"):
        make_fixedwing_law("pid", airframe, DT)
    assert tuple(FIXEDWING_LAWS) == ("fw-lqr", "fw-mrac", "fw-mrac-classic")


def test_the_kind_is_an_arduplane() -> None:
    kind = vehicle_kind("fixedwing")
    assert kind.mav_type == mavlink2.MAV_TYPE_FIXED_WING
    assert {m: encode_custom_mode(m, "ardupilot", kind.modes) for m in kind.modes.modes} == {
        Mode.MANUAL: 0, Mode.AUTO: 10, Mode.RTL: 11, Mode.HOLD: 12, Mode.GUIDED: 15,
        Mode.FOLLOW: 15}  # ArduPlane has no FOLLOW: shown as GUIDED (uvpilot.vehicles.modes)
    assert encode_custom_mode(Mode.HOLD, "px4", kind.modes) == 0x03040000  # AUTO / LOITER
    flag = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert decode_set_mode(flag, 12, 0, kind.modes) == Mode.HOLD
    assert decode_set_mode(flag, 9, 0, kind.modes) is None  # no LAND
    assert not kind.can_land
    for action in Action:
        assert kind.failsafe_action(action, on_ground=False) not in (Action.STOP_THRUST, Action.LAND)
    assert kind.failsafe_defaults[Cause.BATTERY_LOW] == Action.RETURN
    assert all(a in (Action.HOLD, Action.RETURN, Action.CONTINUE) for a in kind.failsafe_defaults.values())


def test_the_square_mission_completes_in_sim() -> None:
    mission = load_mission(str(mission_file("fixedwing-square")))
    run = run_mission(mission)
    s = run.summary
    assert s.completed and s.waypoints_reached == 4
    # legs of 20 km at 139 m/s: 80 km less the corners cut inside the 600 m circles, about 575 s
    assert 540.0 < s.sim_time_s < 600.0
    assert abs(s.xtrack_max_m) < 3000.0  # never more than the lookahead off a leg
    assert s.bank_max_deg < 45.0
    assert s.altitude_error_max_m < 1.0  # trim speed: the flight path stays level
    u = np.column_stack([run.trace.column(f"{n}_rad") for n in ("elevator", "throttle", "aileron", "rudder")])
    assert _within_limits(u)


_MISSION = """vehicle: fixedwing
airframe: thesis-5.3
speed_mps: 139
altitude_m: 300
waypoints: [[0, 20000]]
sim:
  duration_s: 100
  faults:
    - {surface: aileron, kind: stuck, value_deg: 20, start_s: 60}
"""


def test_a_mission_reads_its_faults_and_names_bad_fields() -> None:
    m = parse_mission(_MISSION, "fw.yaml")
    f = m.sim.faults[0]
    assert (f.surface, f.kind, f.start_s) == ("aileron", "stuck", 60.0)
    assert f.value == pytest.approx(math.radians(20.0))
    with pytest.raises(MissionError, match=r"fw\.yaml:9: sim\.faults\[0\]\.surface: expected one of elevator"):
        parse_mission(_MISSION.replace("surface: aileron", "surface: flap"), "fw.yaml")
    with pytest.raises(MissionError, match=r"fw\.yaml:3: speed_mps: expected a number >= 125 and <= 153"):
        parse_mission(_MISSION.replace("speed_mps: 139", "speed_mps: 10"), "fw.yaml")
    with pytest.raises(MissionError, match=r"fw\.yaml:1: missing required key 'altitude_m'"):
        parse_mission(_MISSION.replace("altitude_m: 300\n", ""), "fw.yaml")


def test_the_fixed_lqr_loses_the_aircraft_to_a_stuck_aileron() -> None:
    # scenario 2's fault (aileron stuck at 20 deg at 60 s) on the baseline: full-ish aileron gives
    # p' = 328.653 * 0.349 = 115 rad/s^2, so the bank passes 90 deg in about 0.2 s, before the
    # rudder (120 deg/s) can take over; the run ends as a departure, not as a mission flown on
    text = open(mission_file("fixedwing-square"), encoding="utf-8").read().replace(
        "  dt_s: 0.02\n", "  dt_s: 0.02\n  faults: [{surface: aileron, kind: stuck, value_deg: 20, start_s: 60}]\n")
    s = run_mission(parse_mission(text, "stuck.yaml")).summary
    assert s.crashed and not s.completed
    assert 60.0 < s.crash_t_s < 61.0
    assert s.failure.startswith("departed: bank beyond 90 deg")


def test_the_yaml_writer_round_trips_every_field_of_a_fixedwing_mission() -> None:
    from dataclasses import replace

    from uvpilot.mission_formats.yaml_writer import dump_yaml

    text = _MISSION.replace("waypoints: [[0, 20000]]",
                            "frame: global\nhome: {lat_deg: 45.5, lon_deg: -73.6, alt_m: 20}\n"
                            "waypoints: [[45.6, -73.6], {lat_deg: 45.6, lon_deg: -73.5, acceptance_radius_m: 700, "
                            "speed_mps: 130}]\nreturn_to_launch: true\nguidance: {law: ilos, lookahead: 2500}\n"
                            "control: {law: fw-lqr}")
    text = text.replace("start_s: 60}", "start_s: 60}\n    - {surface: rudder, kind: loe, value: 0.4, start_s: 10, "
                        "end_s: 50}\n    - {surface: elevator, kind: floating, start_s: 5}")
    m = parse_mission(text, "fw.yaml")
    again = parse_mission(dump_yaml(m), "again.yaml")
    strip = lambda x: replace(x, source="", waypoints=tuple(replace(w, line=0) for w in x.waypoints))  # noqa: E731
    assert strip(again) == strip(m)
    assert len(m.sim.faults) == 3 and m.guidance.law == "ilos" and m.return_to_launch


def test_a_guidance_section_keeps_the_aircraft_defaults_it_does_not_name() -> None:
    m = parse_mission(_MISSION + "guidance: {lookahead: 2500}\n", "fw.yaml")
    assert (m.guidance.law, m.guidance.lookahead.delta_m, m.guidance.switching.acceptance_radius_m) == (
        "los", 2500.0, 600.0)
    with pytest.raises(MissionError, match=r"fw\.yaml:5: waypoints\[1\]\.speed_mps: expected a speed within "
                                           r"the airframe's band \[125, 153\] m/s, got 10"):
        parse_mission(_MISSION.replace("waypoints: [[0, 20000]]",
                                       "waypoints: [[0, 20000], {north_m: 0, east_m: 0, speed_mps: 10}]"), "fw.yaml")


def test_a_speed_change_outside_the_band_is_clamped_not_refused(airframe) -> None:
    from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline

    gnc = FixedWingGncPipeline(FixedWingGncParams(airframe))
    gnc.set_speed(10.0)  # a ground station's DO_CHANGE_SPEED for the thesis's leader
    assert gnc.speed_override_mps == airframe.speed_min_mps
    with pytest.raises(ValueError):
        gnc.set_speed(-1.0)


def test_hold_circles_where_it_was_left(airframe) -> None:
    from uvpilot.guidance.route import Route
    from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec, FixedWingSimStart
    from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline
    from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing

    plant = SimulatedFixedWing(airframe, FixedWingSimSpec(FixedWingSimStart(), 1000.0, 300.0))
    gnc = FixedWingGncPipeline(FixedWingGncParams(airframe))
    gnc.start(Route.simple(np.array([[50000.0, 0.0]]), 139.0), plant.nav())

    def fly(seconds: float) -> list[float]:
        d = []
        for _ in range(int(round(seconds / DT))):
            plant.step(gnc.step(plant.nav(), DT).command)
            d.append(math.dist(plant.position_ned_m()[:2], centre))
        return d

    centre = (0.0, 0.0)
    fly(20.0)
    centre = plant.position_ned_m()[:2]
    gnc.stop()  # HOLD: an aircraft circles, R = loiter_radius_m = 4 km
    d = np.array(fly(600.0))
    assert gnc.active and not plant.crashed()
    assert np.all(np.abs(d[-15000:] - 4000.0) < 50.0)  # the last 300 s on the circle
    assert plant.model.airspeed_mps == pytest.approx(139.0, abs=0.5)
    assert plant.model.up_m == pytest.approx(300.0, abs=1.0)


def test_altitude_m_is_refused_where_it_means_nothing() -> None:
    boat = "vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.5\naltitude_m: 30\nwaypoints: [[40, 24]]\n"
    with pytest.raises(MissionError, match=r"b\.yaml:4: altitude_m: altitude_m belongs to a fixed-wing mission"):
        parse_mission(boat, "b.yaml")


def test_a_fixedwing_log_reads_back_with_its_own_columns_and_plots(tmp_path) -> None:
    from uvpilot.plotting import plot_run
    from uvpilot.sitl.trace import Trace

    text = open(mission_file("fixedwing-square"), encoding="utf-8").read().replace("duration_s: 800", "duration_s: 30")
    trace = run_mission(parse_mission(text, "short.yaml")).trace
    trace.write_csv(tmp_path / "fw.csv")
    back = Trace.read_csv(tmp_path / "fw.csv")
    assert back.names == trace.names
    assert np.array_equal(back.column("course_rad"), trace.column("course_rad"))
    out = plot_run(back, tmp_path / "fw.png")
    assert out.stat().st_size > 10_000


def test_after_the_last_waypoint_it_circles_that_waypoint(airframe) -> None:
    from uvpilot.guidance.route import Route
    from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec, FixedWingSimStart
    from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline
    from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing

    plant = SimulatedFixedWing(airframe, FixedWingSimSpec(FixedWingSimStart(), 1000.0, 300.0))
    gnc = FixedWingGncPipeline(FixedWingGncParams(airframe))
    wp = (10000.0, 0.0)
    gnc.start(Route.simple(np.array([wp]), 139.0), plant.nav())
    finished_at = None
    d = []
    for k in range(int(round(700.0 / DT))):
        out = gnc.step(plant.nav(), DT)
        if out.guidance is not None and out.guidance.finished:
            finished_at = k * DT
        plant.step(out.command)
        d.append(math.dist(plant.position_ned_m()[:2], wp))
    # reached inside the 600 m circle after about 10 km / 139 m/s = 68 s, then on the 4 km circle
    assert finished_at is not None and 60.0 < finished_at < 75.0
    assert gnc.active and np.all(np.abs(np.array(d[-10000:]) - 4000.0) < 50.0)


def test_it_follows_a_formations_turn_rate_as_a_course_rate(airframe) -> None:
    """At trim speed a turn-rate reference of 0.5 deg/s (the thesis's omega_L) becomes the course rate,
    and the course runs no further ahead of the reference than the inner loop's 10 deg error clip."""
    from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline
    from uvpilot.vehicles.fixedwing.plant import SimulatedFixedWing
    from uvpilot.vehicles.fixedwing.schema import FixedWingSimSpec, FixedWingSimStart

    plant = SimulatedFixedWing(airframe, FixedWingSimSpec(FixedWingSimStart(), 1000.0, 300.0))
    gnc = FixedWingGncPipeline(FixedWingGncParams(airframe))
    gnc.start_follow(plant.nav())
    assert gnc.active and gnc.following
    w = math.radians(0.5)
    courses = []
    for _ in range(int(round(120.0 / DT))):
        out = gnc.follow(plant.nav(), DT, 139.0, w)
        plant.step(out.command)
        n = plant.nav()
        courses.append(math.atan2(n.ve_mps, n.vn_mps))
    rate = (courses[-1] - courses[-1 - int(round(20.0 / DT))]) / 20.0   # over the last 20 s
    assert rate == pytest.approx(w, rel=0.02)
    assert abs(out.course_cmd_rad - courses[-1]) <= math.radians(10.0) + 1e-9
    assert not plant.crashed() and plant.model.up_m == pytest.approx(300.0, abs=5.0)  # at trim speed
    gnc.stop()
    assert not gnc.following


def test_its_formation_limits_are_its_speed_band_and_a_30_deg_bank_turn(airframe) -> None:
    from uvpilot.vehicles.registry import vehicle_kind

    lim = vehicle_kind("fixedwing").follow_limits(airframe, None)
    assert (lim.min_speed_mps, lim.max_speed_mps) == (airframe.speed_min_mps, airframe.speed_max_mps)
    assert lim.max_turn_rate_rad_s == pytest.approx(9.81 * math.tan(math.radians(30)) / 139.0, rel=1e-3)
    assert 0.05 < lim.heading_bandwidth_rad_s < 1.0     # fw-lqr's slowest closed-loop pole, 0.20 rad/s
    assert vehicle_kind("fixedwing").can_follow           # it holds its altitude while it follows
