"""``uvpilot sim`` of quadrotor missions: completion with quad-baseline, crash as a mission failure."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from uvpilot.cli import main
from uvpilot.loading.missions import parse_mission
from uvpilot.models.faults import FaultSpec
from uvpilot.loading.catalogue import load_airframe
from uvpilot.models.signals import MotorCommand
from uvpilot.vehicles.quadrotor.plant import SimulatedQuadrotor

P = load_airframe("thesis-4.1")

SHORT = """\
vehicle: quadrotor
airframe: thesis-4.1
speed_mps: 0.6
takeoff: {altitude_m: 1}
guidance: {lookahead_m: 2, acceptance_radius_m: 0.3, vertical_speed_mps: 0.5}
control: {law: quad-baseline}
waypoints:
  - [4, 0, 1]
  - {north_m: 4, east_m: 4, up_m: 1.5, loiter_s: 1}
sim:
  start: {north_m: 0, east_m: 0, up_m: 0}
  duration_s: 60
"""

FALL = """\
vehicle: quadrotor
airframe: thesis-4.1
speed_mps: 0.5
waypoints:
  - {north_m: 0, east_m: 0, up_m: 2, loiter_s: 30}
sim:
  start: {north_m: 0, east_m: 0, up_m: 2}
  duration_s: 20
  faults:
""" + "".join(f"    - {{motor: {m}, kind: outage, start_s: 5}}\n" for m in ("front", "rear", "left", "right"))


@pytest.fixture()
def in_cache_dir(quad_synthesis_dir, monkeypatch):
    # the CLI caches LMI results in $XDG_CACHE_HOME/uvpilot/synthesis: the suite's shared designs
    monkeypatch.setenv("XDG_CACHE_HOME", str(quad_synthesis_dir.parents[1]))
    return quad_synthesis_dir


def run_cli(tmp_path, text, *extra):
    path = tmp_path / "m.yaml"
    path.write_text(text)
    return main(["sim", str(path), "--json", "--log", str(tmp_path / "log"), *extra])


def test_short_mission_completes_with_bounded_track_errors(tmp_path, in_cache_dir, capsys):
    code = run_cli(tmp_path, SHORT, "--plot", str(tmp_path / "run.png"))
    s = json.loads(capsys.readouterr().out)
    assert code == 0 and s["completed"] and not s["crashed"] and s["failure"] == ""
    assert s["waypoints_reached"] == 3 == s["waypoints_total"]
    # A leg starts where the last point was reached, so the vehicle begins each leg at most one
    # acceptance radius (0.3 m) off it; the baseline's channels are decoupled (x-theta, y-phi,
    # altitude), so on a straight level leg nothing pushes it further off. Bound: R + 2 cm.
    assert s["xtrack_max_m"] < 0.32
    assert s["alt_error_max_m"] < 0.32
    # The climb 1 -> 1.5 m along the second leg is a 7 % slope flown at the leg speed: the
    # vertical channel lags the ramp by about (6.63 / 2.82) s x 0.6 m/s x 0.125 = 0.18 m.
    assert s["alt_error_rms_m"] < 0.15
    assert s["motor_saturated_s"] == 0.0  # PWM stays inside [0, 0.05] and the 0.05/s rate
    assert (tmp_path / "run.png").stat().st_size > 10_000
    from uvpilot.sitl.trace import Trace

    tr = Trace.read_csv(tmp_path / "log" / "m-gnc.csv")
    assert tr.has_altitude
    up = tr.column("up_m")
    # take-off: the climb to 1 m happens before the first horizontal leg, and no dip below the start
    assert up.min() > -1e-6 and up.max() < 1.6
    pwm = np.column_stack([tr.column(f"pwm_{m}") for m in ("front", "rear", "left", "right")])
    assert pwm.min() >= 0.0 and pwm.max() <= 0.05
    rate = np.abs(np.diff(pwm, axis=0)) / 0.01
    assert rate.max() <= 0.05 + 1e-9
    # the CSV plots again with ``uvpilot plot`` (the quadrotor's panels)
    assert main(["plot", str(tmp_path / "log" / "m-gnc.csv"), "--out", str(tmp_path / "again.png")]) == 0
    assert (tmp_path / "again.png").stat().st_size > 10_000


def test_all_motors_out_crashes_and_is_a_mission_failure(tmp_path, in_cache_dir, capsys):
    code = run_cli(tmp_path, FALL)
    s = json.loads(capsys.readouterr().out)
    assert code == 1 and not s["completed"] and s["crashed"]
    # free fall from 2 m: t = 5 + sqrt(2 h / g) = 5 + sqrt(4 / 9.81) = 5.639 s (drag 0.01 N s/m is
    # 0.06 N at the 6.3 m/s impact speed against a 13.7 N weight: negligible). The model holds the
    # mean of the start and end thrusts over the 10 ms step where the outage begins (half a step
    # later in effect), and the crash is seen at the end of the first step below the ground.
    t_fall = 5.0 + math.sqrt(4.0 / 9.81)
    assert t_fall <= s["crash_t_s"] <= t_fall + 0.005 + 0.01
    assert s["failure"] == f"crashed at t = {s['crash_t_s']:.2f} s"


def test_text_summary_of_a_crash(tmp_path, in_cache_dir, capsys):
    path = tmp_path / "m.yaml"
    path.write_text(FALL)
    assert main(["sim", str(path)]) == 1
    out = capsys.readouterr().out
    assert "NOT completed (crashed at t = 5.65 s)" in out


def _world(start_up=0.0):
    text = SHORT.replace("start: {north_m: 0, east_m: 0, up_m: 0}",
                         f"start: {{north_m: 1, east_m: 2, up_m: {start_up}, heading_deg: 30}}")
    return parse_mission(text, "m.yaml").sim


def test_simulated_quadrotor_frames_ground_and_falls():
    v = SimulatedQuadrotor(P, _world(0.0))
    nav = v.nav()
    assert (nav.north_m, nav.east_m, nav.down_m) == (1.0, 2.0, 0.0)
    assert nav.yaw_rad == pytest.approx(math.radians(30), abs=1e-6)
    for _ in range(50):
        v.step(None)  # on the ground without a demand: stays put, the clock runs
    assert v.t_s == pytest.approx(0.5) and v.nav().down_m == 0.0 and not v.crashed()
    air = SimulatedQuadrotor(P, _world(1.0))
    for _ in range(100):
        air.step(None)  # in the air without a demand: motors at pwm_min, it falls
    # The PWM may fall at 0.05/s only: from hover 0.02861 to 0 in T = 0.572 s, the thrust ramping
    # down at K_m x 0.05 = 6 N/s per motor, so a = -(24 N/s / 1.4 kg) t: by T it has fallen
    # 17.14 T^3 / 6 = 0.535 m at 17.14 T^2 / 2 = 2.80 m/s; the last 0.465 m take 0.134 s in free
    # fall; the motor lag (7) adds 1 / omega_m = 0.067 s. Total 0.773 s from 1 m.
    T = P.hover_pwm / 0.05
    a = 4 * 6.0 / 1.4
    h, v = a * T ** 3 / 6, a * T ** 2 / 2
    rest = (-v + math.sqrt(v * v + 2 * 9.81 * (1.0 - h))) / 9.81
    assert air.crashed() and air.crash_t_s == pytest.approx(T + rest + 1 / 15.0, abs=0.02)


def test_hover_pwm_holds_and_injected_faults_clear():
    v = SimulatedQuadrotor(P, _world(1.0))
    hover = MotorCommand.from_pwm([P.hover_pwm] * 4, P.pwm_min, P.pwm_max)
    for _ in range(100):
        v.step(hover)
    assert v.truth().up_m == pytest.approx(1.0, abs=1e-6)  # m g / (4 K_m) per motor is the trim
    v.inject_fault("rear", FaultSpec("thrust", "loe", v.t_s, value=0.5))
    v.step(hover)
    # half the rear motor's steady thrust K_m u = 120 x 0.0286 = 3.43 N
    assert v.truth().thrust_n[1] == pytest.approx(0.5 * P.hover_thrust_n, rel=1e-6)
    v.clear_faults("rear")
    v.step(hover)
    assert v.truth().thrust_n[1] == pytest.approx(P.hover_thrust_n, rel=1e-6)
    assert v.faults == ()


class _FakeMav:
    srcSystem = 1
    srcComponent = 1

    def __init__(self) -> None:
        self.sent: list = []

    def send(self, msg) -> None:  # type: ignore[no-untyped-def]
        self.sent.append(msg)


class _FakeConn:
    def __init__(self) -> None:
        self.mav = _FakeMav()


def _command(cmd, *params):  # type: ignore[no-untyped-def]
    from pymavlink.dialects.v20 import common as mavlink2

    p = (list(params) + [0.0] * 7)[:7]
    return mavlink2.MAVLink_command_long_message(1, 1, cmd, 0, *p)


def test_sitl_peer_serves_a_quadrotor_motor_faults_and_reports_the_crash():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.mission import Home
    from uvpilot.sitl.mavlink_peer import SitlPeer

    conn = _FakeConn()
    v = SimulatedQuadrotor(P, _world(1.0))
    peer = SitlPeer(conn, v, Home(0.0, 0.0), lockstep=True)
    peer.send_heartbeat()
    hb = conn.mav.sent[-1]
    assert hb.type == mavlink2.MAV_TYPE_QUADROTOR and hb.system_status == mavlink2.MAV_STATE_STANDBY
    peer.handle(_command(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1))
    # a lockstep demand: controls[0..3] front, rear, left, right normalised over [0, 0.05]
    frac = P.hover_pwm / P.pwm_max
    demand = mavlink2.MAVLink_set_actuator_control_target_message(0, 0, 1, 1, [frac] * 4 + [0.0] * 4)
    assert peer.handle(demand) is True and peer.demand == MotorCommand(frac, frac, frac, frac)
    inject = mavlink2.MAV_CMD_INJECT_FAILURE
    unit = mavlink2.FAILURE_UNIT_SYSTEM_MOTOR
    peer.handle(_command(inject, unit, mavlink2.FAILURE_TYPE_SLOW, 2, 0.5))  # instance 2: the rear motor
    assert conn.mav.sent[-1].result == mavlink2.MAV_RESULT_ACCEPTED
    assert [(m, f.kind, f.value) for m, f in v.faults] == [("rear", "loe", 0.5)]
    peer.handle(_command(inject, unit, mavlink2.FAILURE_TYPE_OK, 2))
    assert v.faults == ()
    peer.handle(_command(inject, unit, mavlink2.FAILURE_TYPE_OFF, 5))
    assert conn.mav.sent[-1].result == mavlink2.MAV_RESULT_DENIED  # there is no fifth motor
    peer.handle(_command(inject, mavlink2.FAILURE_UNIT_SYSTEM_SERVO, mavlink2.FAILURE_TYPE_OFF, 1))
    assert conn.mav.sent[-1].result == mavlink2.MAV_RESULT_UNSUPPORTED
    peer.handle(_command(inject, unit, mavlink2.FAILURE_TYPE_OFF, 0))  # instance 0: all four
    assert sorted(m for m, _ in v.faults) == ["front", "left", "rear", "right"]
    for _ in range(100):  # outage from 1 m: free fall, sqrt(2 / 9.81) = 0.45 s
        peer.advance(peer.demand)
        if v.crashed():
            break
    texts = [m.text for m in conn.mav.sent if m.get_type() == "STATUSTEXT"]
    assert texts == [f"sitl: crashed at t = {v.crash_t_s:.2f} s"]
    assert v.crash_t_s == pytest.approx(math.sqrt(2 / 9.81), abs=0.015)
    assert conn.mav.sent[-1].get_type() == "HEARTBEAT"
    assert conn.mav.sent[-1].system_status == mavlink2.MAV_STATE_EMERGENCY
    t, up = v.t_s, v.truth().up_m
    peer.advance(peer.demand)
    assert v.t_s == pytest.approx(t + 0.01) and v.truth().up_m == up == 0.0  # a wreck on the ground: the clock runs
    assert len([m for m in conn.mav.sent if m.get_type() == "STATUSTEXT"]) == 1  # reported once


@pytest.fixture(scope="module")
def quad_cache(quad_synthesis_dir):
    return quad_synthesis_dir


def _fly(gnc, v, seconds):
    out = None
    for _ in range(int(round(seconds / v.dt_s))):
        out = gnc.step(v.nav(), v.dt_s)
        v.step(out.command)
    return out


def test_pipeline_stop_hovers_where_it_was_left_and_a_2d_route_keeps_the_altitude(quad_cache):
    from uvpilot.guidance.route import Route
    from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline

    m = parse_mission(SHORT, "m.yaml")
    v = SimulatedQuadrotor(P, m.sim)
    gnc = QuadGncPipeline(QuadGncParams(P, "quad-baseline", m.reference, quad_cache))
    nav = v.nav()
    idle = gnc.step(nav, v.dt_s)  # not started: motors idle, no guidance
    assert idle.command == MotorCommand.idle() and idle.guidance is None and not gnc.active
    gnc.start(m.quad_route(), nav)
    _fly(gnc, v, 6.0)
    assert v.truth().up_m > 0.7  # climbing to 1 m
    gnc.stop()
    left = v.truth()
    out = _fly(gnc, v, 20.0)
    # hover at the point the vehicle was at when stopped (its velocity then is taken back out by
    # the integral action): within 5 cm after 20 s, and at rest
    here = v.truth()
    assert gnc.active and out.guidance.keeping_station
    assert math.dist((here.north_m, here.east_m, here.up_m), (left.north_m, left.east_m, left.up_m)) < 0.05
    assert abs(here.vn_mps) + abs(here.ve_mps) + abs(here.vu_mps) < 0.02
    # a 2-D route (a GUIDED target) is flown at the present altitude
    gnc.start(Route.simple(np.array([[here.north_m + 2.0, here.east_m]]), 0.5), v.nav())
    out = _fly(gnc, v, 15.0)
    assert out.guidance.finished
    assert v.truth().up_m == pytest.approx(here.up_m, abs=0.05)
    assert v.truth().north_m == pytest.approx(here.north_m + 2.0, abs=m.reference.acceptance_radius_m)
    # a navigation frame with NaN: the last command is held and flagged
    bad = dataclasses.replace(v.nav(), north_m=math.nan)
    held = gnc.step(bad, v.dt_s)
    assert not held.nav_valid and held.command == out.command


def test_actuator_autopilot_sends_the_four_motors_in_controls_0_to_3():
    from uvpilot.mavlink.actuator_autopilot import ActuatorAutopilot
    from uvpilot.models.signals import ActuatorCommand

    ap = ActuatorAutopilot()
    msg = ap.demand(MotorCommand(0.1, 0.2, 1.5, float("nan")), 1.25)
    # clamped to [0, 1], NaN -> 0 (motor stopped); the frame time in time_usec
    assert list(msg.controls) == [0.1, 0.2, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0] and msg.time_usec == 1_250_000
    boat = ap.demand(ActuatorCommand(0.5, -0.25), 1.25)
    assert list(boat.controls) == [0.0, 0.0, 0.5, -0.25, 0.0, 0.0, 0.0, 0.0]
    # the wire round trip: normalised over [pwm_min, pwm_max] = [0, 0.05]
    c = MotorCommand.from_pwm([0.0, 0.0125, 0.025, 0.05], 0.0, 0.05)
    assert c.values() == (0.0, 0.25, 0.5, 1.0)
    np.testing.assert_allclose(c.to_pwm(0.0, 0.05), [0.0, 0.0125, 0.025, 0.05])


def test_on_the_ground_idle_motors_do_not_sink_and_enough_thrust_takes_off():
    v = SimulatedQuadrotor(P, _world(0.0))
    for _ in range(200):  # armed and idle on the pad for 2 s: the ground carries the weight
        v.step(MotorCommand.idle())
    t = v.truth()
    assert t.up_m == 0.0 and not v.crashed() and v.t_s == pytest.approx(2.0)
    assert t.pwm == (0.0, 0.0, 0.0, 0.0)  # the idle demand reached the motors (rate limit 0.05/s)
    lift = MotorCommand.from_pwm([P.pwm_max] * 4, P.pwm_min, P.pwm_max)
    for _ in range(200):
        v.step(lift)
    # full PWM is 4 x 6 N = 24 N against 13.7 N: after the PWM has ramped past hover it climbs
    assert v.truth().up_m > 0.1 and v.truth().vu_mps > 0


def test_noisy_world_with_a_motor_fault_payload_battery_and_gust_completes(tmp_path, quad_cache):
    from uvpilot.sitl.inprocess import run_mission

    world = ("  faults: [{motor: rear, kind: loe, value: 0.1, start_s: 4}]\n"
             "  noise: {variance: 0.0001, sample_s: 0.01, seed: 3}\n"
             "  disturbances: [{axis: east, force_n: 0.5, start_s: 8, end_s: 14}]\n"
             "  battery: {start_v: 12.5, end_v: 12.3, start_s: 0, end_s: 20}\n"
             "  payload: [{t_s: 2, mass_kg: 1.45}]\n")
    m = parse_mission(SHORT + world, "m.yaml")
    run = run_mission(m, cache_dir=quad_cache)
    s = run.summary
    assert s.completed and s.waypoints_reached == 3 and not s.crashed
    # noise of variance 1e-4 is 1 cm std on the measured position: the bounds of the clean run
    # (one acceptance radius, 0.3 m) plus 5 sigma
    assert s.xtrack_max_m < 0.35 and s.alt_error_max_m < 0.35
    tr = run.trace
    assert tr.column("mass_kg")[-1] == pytest.approx(1.45)
    # 12.3 V: effectiveness 1 - (0.2 / 0.8 V) x 0.2 V = 0.95
    assert tr.column("effectiveness")[-1] == pytest.approx(0.95)
    # Hovering at the end, (5) with no net torque makes every delivered thrust m g / 4, so the
    # integrators have raised the rear motor's PWM by 1 / 0.9 over the others:
    # front = 1.45 x 9.81 / (4 x 120 x 0.95) = 0.03119, rear = 0.03466 (means over the last 1 s)
    last = slice(-100, None)
    front, rear = tr.column("pwm_front")[last].mean(), tr.column("pwm_rear")[last].mean()
    assert front == pytest.approx(1.45 * 9.81 / (4 * 120 * 0.95), rel=0.005)
    assert rear / front == pytest.approx(1 / 0.9, rel=0.005)


def test_a_landing_touches_down_softly_and_idles_the_motors(quad_cache):
    from uvpilot.sitl.inprocess import run_mission

    text = SHORT.replace("waypoints:\n  - [4, 0, 1]\n  - {north_m: 4, east_m: 4, up_m: 1.5, loiter_s: 1}\n",
                         "waypoints:\n  - [2, 0, 1]\nland: true\n")
    m = parse_mission(text, "m.yaml")
    run = run_mission(m, cache_dir=quad_cache)
    assert run.summary.completed and run.summary.waypoints_reached == 3 and not run.summary.crashed
    tr = run.trace
    up, vu, t = tr.column("up_m"), tr.column("vu_mps"), tr.column("t_s")
    touch = int(np.argmax((up <= 0.0) & (t > 1.0)))
    # the carrot descends at 0.5 m/s and waits 0.1 m below the ground; the altitude loop does not
    # overshoot, so the vehicle meets the pad slower than the carrot moved, and far below the
    # 0.5 m/s that would be a crash
    assert 0.0 < -vu[touch - 1] < 0.5
    assert up[-1] == 0.0 and tr.column("north_m")[-1] == pytest.approx(2.0, abs=0.5)
    # after the landing is confirmed (1 s on the pad) the pipeline idles the motors
    from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline

    v = SimulatedQuadrotor(P, m.sim)
    gnc = QuadGncPipeline(QuadGncParams(P, "quad-baseline", m.reference, quad_cache))
    gnc.start(m.quad_route(), v.nav())
    out = _fly(gnc, v, t[-1] + 0.5)
    assert out.guidance.finished and out.command == MotorCommand.idle()
