"""A quadrotor's failsafes, pure: LAND in the order of actions, the vehicle's defaults, no stop thrust in the
air, the configuration's refusal of ``land`` for a boat, the landing routes and the blind descent."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.loading.configs import parse_config
from uvpilot.errors import ConfigError
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.models.quadrotor import QuadrotorSim, hover_state, to_nav_state
from uvpilot.loading.catalogue import load_airframe
from uvpilot.supervisor.failsafe import Action, Cause, FailsafeInputs, FailsafeMonitor, FailsafeParams
from uvpilot.vehicles.registry import vehicle_kind
from uvpilot.supervisor.quad_landing import (BlindDescent, BlindDescentParams, land_here_route, nav_on_ground,
                                          return_and_land_route)

Q = load_airframe("thesis-4.1")
QUADROTOR, USV = vehicle_kind("quadrotor"), vehicle_kind("usv")
QUAD = FailsafeParams(actions=QUADROTOR.failsafe_defaults, can_land=True)
DT = 0.01


def healthy(t: float, **kw) -> FailsafeInputs:
    base = dict(t_s=t, last_gcs_heartbeat_s=t, last_autopilot_heartbeat_s=t, last_nav_s=t, battery_fraction=0.9,
                fence_clearance_m=50.0)
    base.update(kw)
    return FailsafeInputs(**base)


# ------------------------------------------------------------------ actions

def test_land_is_between_hold_and_stop_thrust():
    assert sorted(Action) == [Action.CONTINUE, Action.RETURN, Action.HOLD, Action.LAND, Action.STOP_THRUST]
    assert Action.HOLD < Action.LAND < Action.STOP_THRUST


def test_the_most_severe_of_a_quadrotors_causes_wins():
    mon = FailsafeMonitor(QUAD)
    assert mon.step(healthy(10.0)).action == Action.CONTINUE
    # a breach alone hovers; stale navigation on top lands (LAND > HOLD)
    assert mon.step(healthy(10.1, fence_clearance_m=1.0)).action == Action.HOLD
    d = mon.step(healthy(10.7, fence_clearance_m=1.0, last_nav_s=10.1))  # 0.6 s > nav_stale_s 0.5
    assert d.action == Action.LAND and d.active == {Cause.GEOFENCE, Cause.NAV_STALE}
    assert d.events == (("failsafe: navigation data stale: land", Cause.NAV_STALE, True),)
    # a low battery (RETURN) does not lower it
    assert mon.step(healthy(10.8, fence_clearance_m=1.0, last_nav_s=10.1, battery_fraction=0.1)).action == Action.LAND
    # a configured STOP_THRUST is above LAND: the daemon then applies the kind's failsafe_action
    stop = dict(QUAD.actions) | {Cause.BATTERY_LOW: Action.STOP_THRUST}
    mon = FailsafeMonitor(dataclasses.replace(QUAD, actions=stop))
    assert mon.step(healthy(5.0, last_nav_s=4.0, battery_fraction=0.1)).action == Action.STOP_THRUST


def test_vehicle_defaults():
    assert dict(QUADROTOR.failsafe_defaults) == {
        Cause.GCS_LOST: Action.CONTINUE, Cause.AUTOPILOT_LOST: Action.LAND, Cause.NAV_STALE: Action.LAND,
        Cause.GEOFENCE: Action.HOLD, Cause.BATTERY_LOW: Action.RETURN, Cause.ACTUATOR_FAULT: Action.LAND}
    # the boat's are unchanged, and still FailsafeParams' own default
    assert dict(USV.failsafe_defaults) == dict(FailsafeParams().actions) == {
        Cause.GCS_LOST: Action.CONTINUE, Cause.AUTOPILOT_LOST: Action.STOP_THRUST, Cause.NAV_STALE: Action.STOP_THRUST,
        Cause.GEOFENCE: Action.HOLD, Cause.BATTERY_LOW: Action.RETURN, Cause.ACTUATOR_FAULT: Action.HOLD}
    with pytest.raises(LookupError, match="unknown vehicle 'boat'; expected one of usv, quadrotor, fixedwing"):
        vehicle_kind("boat")


@pytest.mark.parametrize("action", list(Action))
def test_stop_thrust_in_the_air_is_land_on_the_ground_it_stops(action):
    expected_in_air = Action.LAND if action == Action.STOP_THRUST else action
    assert QUADROTOR.failsafe_action(action, on_ground=False) == expected_in_air
    assert QUADROTOR.failsafe_action(action, on_ground=True) == action
    assert USV.failsafe_action(action, on_ground=False) == action  # a boat's actions are safe anywhere


def test_params_refuse_land_for_a_boat():
    land = dict(FailsafeParams().actions) | {Cause.NAV_STALE: Action.LAND, Cause.GEOFENCE: Action.LAND}
    with pytest.raises(ValueError, match="this vehicle cannot land: action land for geofence, nav_stale"):
        FailsafeParams(actions=land)
    assert FailsafeParams(actions=land, can_land=True).actions[Cause.NAV_STALE] == Action.LAND


# ------------------------------------------------------------------ configuration

QUAD_CONFIG = """\
vehicle: quadrotor
airframe: thesis-4.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpin:127.0.0.1:14560"}
speed_mps: 0.8
"""
BOAT_CONFIG = """\
vehicle: usv
vessel: thesis-3.1
autopilot: {url: "udpin:127.0.0.1:14550"}
gcs: {url: "udpout:10.0.0.2:14550"}
speed_mps: 1.5
"""


def test_a_quadrotor_config_takes_the_quadrotor_defaults_and_may_override_them():
    c = parse_config(QUAD_CONFIG, "q.yaml")
    assert c.failsafe.can_land and dict(c.failsafe.actions) == dict(QUADROTOR.failsafe_defaults)
    c = parse_config(QUAD_CONFIG + "failsafe:\n  actions: {geofence: land, nav_stale: stop-thrust}\n", "q.yaml")
    want = dict(QUADROTOR.failsafe_defaults) | {Cause.GEOFENCE: Action.LAND, Cause.NAV_STALE: Action.STOP_THRUST}
    assert dict(c.failsafe.actions) == want


def test_a_boat_config_keeps_its_defaults():
    c = parse_config(BOAT_CONFIG, "b.yaml")
    assert not c.failsafe.can_land and dict(c.failsafe.actions) == dict(USV.failsafe_defaults)


def test_land_for_a_boat_is_a_config_error_at_its_file_line_and_field():
    text = BOAT_CONFIG + "failsafe:\n  clear_after_s: 1\n  actions:\n    geofence: hold\n    autopilot_lost: land\n"
    with pytest.raises(ConfigError) as ei:
        parse_config(text, "b.yaml")
    e = ei.value
    # line 10: the five lines of BOAT_CONFIG, failsafe, clear_after_s, actions, geofence, then autopilot_lost
    assert (e.file, e.line, e.field) == ("b.yaml", 10, "failsafe.actions.autopilot_lost"), str(e)
    assert "land is not an action of a usv: it cannot land" in e.message
    assert str(e).startswith("b.yaml:10: failsafe.actions.autopilot_lost: ")


# ------------------------------------------------------------------ landing routes

def test_land_here_descends_where_the_route_starts():
    r = land_here_route()
    assert r.lands and r.kinds == ("land",)
    # the land point takes the start's north/east and goes land_target_m (0.1 m) below the ground
    np.testing.assert_array_equal(r.resolve(np.array([3.0, -4.0, 2.5]), -0.1), [[3.0, -4.0, -0.1]])


def test_return_and_land_flies_home_at_the_present_altitude_then_lands_there():
    r = return_and_land_route((1.0, 2.0), 6.0, 1.5)
    assert r.lands and r.kinds == ("waypoint", "land") and r.speeds_mps == (1.5, 1.5) and not r.hold_at_end
    np.testing.assert_array_equal(r.resolve(np.array([20.0, 30.0, 6.0]), -0.1), [[1.0, 2.0, 6.0], [1.0, 2.0, -0.1]])


def test_nav_on_ground():
    landed = QuadReferenceParams().landed_altitude_m  # 0.03 m
    pad = to_nav_state(hover_state(0, 0, 0.0), 0.0)
    assert nav_on_ground(pad, landed)
    assert not nav_on_ground(dataclasses.replace(pad, down_m=-0.05), landed)  # 5 cm up
    assert not nav_on_ground(dataclasses.replace(pad, vd_mps=0.2), landed)  # still sinking at touchdown


# ------------------------------------------------------------------ blind descent

def test_blind_descent_pwm_from_m_g_and_k_m():
    b = BlindDescent(Q)
    b.reset()  # level, at rest, model trim
    # u_trim = m g / (4 K_m) = 1.4 x 9.81 / 480
    assert b.trim_pwm == pytest.approx(0.0286125, abs=1e-12)
    # accelerating down at 0.5 m/s^2 from rest: 0.0286125 x (9.81 - 0.5) / 9.81 = 0.0271542
    np.testing.assert_allclose(b.step(DT), 0.0271542, atol=1e-7)
    for _ in range(79):
        b.step(DT)
    # 0.8 s: the dead-reckoned speed is the sink rate, 0.16 m down (0.5 x 0.5 x 0.8^2)
    assert b.v_mps == pytest.approx(0.4) and b.descended_m == pytest.approx(0.16)
    # then the drag balance at 0.4 m/s: 0.0286125 x (1 - 0.01 x 0.4 / 13.734) = 0.0286042
    np.testing.assert_allclose(b.step(DT), 0.0286042, atol=1e-7)


@pytest.mark.parametrize("v0_mps, t_to_sink_s", [(-0.3, 1.4), (1.0, 1.2)])
def test_blind_descent_from_a_climb_or_a_fast_descent(v0_mps, t_to_sink_s):
    nav = to_nav_state(np.r_[hover_state(0, 0, 5.0)[:8], -v0_mps, 0.0, 0.0, 0.0], 0.0)  # vz up = -v down
    b = BlindDescent(Q)
    b.reset(nav)
    a = 0.5 if v0_mps < 0.4 else -0.5  # down acceleration towards 0.4 m/s
    first = b.step(DT)
    np.testing.assert_allclose(first, 0.0286125 * (9.81 - a - 0.01 * v0_mps / 1.4) / 9.81, rtol=1e-6)
    n = int(round(t_to_sink_s / DT))  # |0.4 - v0| / 0.5 m/s^2
    for _ in range(n - 1):
        b.step(DT)
    assert b.v_mps == pytest.approx(0.4, abs=1e-9)


def _fly_blind(state: np.ndarray, pwm0: np.ndarray, seconds: float,  # type: ignore[no-untyped-def]
               sent_since=(), **kw):
    """The model as the world, from ``state`` with motors steady at ``pwm0``; the blind descent starts
    from the frame at that state (after ``sent_since`` has been flown), then flies ``seconds``."""
    world = QuadrotorSim(Q)
    world.reset(state, 0.0, pwm0)
    nav = to_nav_state(world.state, 0.0)
    for u in sent_since:
        world.step(u, DT)
    b = BlindDescent(Q, BlindDescentParams(**kw))
    b.reset(nav, pwm0, list(sent_since), DT)
    rows = []
    for _ in range(int(round(seconds / DT))):
        world.step(b.step(DT), DT)
        rows.append(world.state)
    return np.array(rows), b


def test_blind_descent_sinks_at_the_rate_in_the_model():
    rows, b = _fly_blind(hover_state(0, 0, 5.0), np.full(4, Q.hover_pwm), 6.0)
    vz, z = rows[:, 8], rows[:, 2]
    # after the 0.8 s start and the motors' lag (1 / omega_m = 0.067 s, five of them by 1.5 s) it is 0.4 m/s
    np.testing.assert_allclose(vz[150:], -0.4, atol=2e-3)
    # 6 s: 0.16 m in the first 0.8 s, then 5.2 s x 0.4 m/s; the motor lag costs 0.067 s x 0.4 m/s = 0.027 m
    assert 5.0 - z[-1] == pytest.approx(0.16 + 5.2 * 0.4 - 0.027, abs=0.01)
    np.testing.assert_allclose(rows[:, 3:6], 0.0, atol=1e-12)  # level and equal: no moment
    assert b.descended_m == pytest.approx(0.16 + 5.2 * 0.4)


def test_blind_descent_levels_a_vehicle_that_was_rotating():
    s = hover_state(0, 0, 5.0)
    s[9], s[10] = -0.05, 0.07  # roll and pitch rates at the loss, rad/s
    rows, b = _fly_blind(s, np.full(4, Q.hover_pwm), 4.0)
    # the PD at w = 2 rad/s, critically damped, from rate r0: theta = r0 t e^-wt peaks at r0 / (w e) =
    # 0.07 / 5.44 = 0.0129 rad; the motors' lag delays the moment by about 1 / omega_m, while the rate runs on:
    # at most r0 / omega_m = 0.0047 rad more. By 4 s (8 time constants) it is level to 1e-3 rad; the
    # predictor is the model here, so it matches the world
    peak = np.abs(rows[:, 4]).max()
    assert 0.07 / (2.0 * math.e) <= peak <= 0.07 / (2.0 * math.e) + 0.07 / 15.0, peak
    assert np.abs(rows[-1, 3:5]).max() < 1e-3 and np.abs(rows[-1, 9:11]).max() < 1e-3
    np.testing.assert_allclose(b.predictor.state[3:5], rows[-1, 3:5], atol=1e-9)
    # without levelling (equal PWMs) the pitch rate would run on, damped only by K_5 / I_y = 0.4 /s:
    # 0.07 / 0.4 (1 - e^-1.6) = 0.14 rad after 4 s; levelled it is under 1 % of that


def test_blind_descent_replays_what_was_sent_since_the_last_frame():
    # 0.5 s of a pitching demand (rear motor 2 % up) flown before the loss was noticed: the prediction
    # starts where the world is, not where the last frame saw it
    pitching = np.array([Q.hover_pwm, 1.02 * Q.hover_pwm, Q.hover_pwm, Q.hover_pwm])
    sent = [pitching] * 50
    world = QuadrotorSim(Q)
    world.reset(hover_state(0, 0, 5.0), 0.0, Q.hover_pwm)
    nav = to_nav_state(world.state, 0.0)
    for u in sent:
        world.step(u, DT)
    b = BlindDescent(Q)
    b.reset(nav, np.full(4, Q.hover_pwm), sent, DT)
    np.testing.assert_allclose(b.predictor.state[3:12], world.state[3:12], atol=1e-9)
    assert abs(world.state[10]) > 0.05  # it was really rotating (0.05 rad/s and more)
    rows, _ = _fly_blind(hover_state(0, 0, 5.0), np.full(4, Q.hover_pwm), 4.0, sent_since=sent)
    assert np.abs(rows[-1, 3:5]).max() < 2e-3


@pytest.mark.parametrize("factor, used", [(1.05, True), (0.95, True), (1.2, False)])
def test_blind_descent_trim_from_the_controllers_last_pwm_within_the_band(factor, used):
    b = BlindDescent(Q)
    b.reset(None, np.full(4, factor * Q.hover_pwm))
    trim = factor * Q.hover_pwm if used else Q.hover_pwm  # 10 % band about the model's 0.0286125
    assert b.trim_pwm == pytest.approx(trim)
    np.testing.assert_allclose(b.step(DT), trim * (9.81 - 0.5) / 9.81, rtol=1e-6)


def test_blind_descent_params_are_checked():
    with pytest.raises(ValueError, match="sink_mps"):
        BlindDescentParams(sink_mps=0.0)
    with pytest.raises(ValueError, match="trim_band"):
        BlindDescentParams(trim_band=1.0)
    with pytest.raises(ValueError, match="dt_s"):
        BlindDescent(Q).step(0.0)


def test_a_frame_with_nan_starts_the_prediction_level_at_rest():
    nav = dataclasses.replace(to_nav_state(hover_state(0, 0, 3.0), 0.0), pitch_rad=math.nan, vd_mps=0.3)
    b = BlindDescent(Q)
    b.reset(nav)
    assert b.v_mps == 0.0 and b.predicted_attitude_rad == (0.0, 0.0)


# ------------------------------------------------------------------ how a hosted vehicle applies them (no sockets)

#: the supervisor's time in these tests, s (it only matters that it is the same throughout)
T_S = 100.0


def _quad(actions: str = "", up_m: float = 5.0):  # type: ignore[no-untyped-def]
    """The supervisor the daemon builds for a quadrotor, flying a hover route at ``up_m``, 10 m north and 30 m
    east of home (1, 2)."""
    from uvpilot.guidance.quad_reference import QuadRoute
    from uvpilot.mavlink.actuator_autopilot import AutopilotIdentity
    from uvpilot.service.daemon import VehicleContext
    from uvpilot.vehicles.modes import Mode
    from pymavlink.dialects.v20 import common as mavlink2

    cfg = parse_config(QUAD_CONFIG + f"failsafe: {{actions: {{{actions}}}}}\n", "q.yaml")
    s = VehicleContext.build(cfg, load_airframe(cfg.airframe)).supervisor.at(T_S)
    s.ap_seen, s.ap_lost, s.ap.armed = True, False, True
    s.ap.identity = AutopilotIdentity(1, 1, mavlink2.MAV_TYPE_QUADROTOR, mavlink2.MAV_AUTOPILOT_GENERIC)
    s.ap.nav = to_nav_state(hover_state(10.0, -30.0, up_m), 12.0)  # NWU y = -east
    s.home_ne = (1.0, 2.0)
    s.gnc.start(QuadRoute.hold(np.array([10.0, 30.0, up_m])), s.ap.nav)
    s.last_flown_nav = s.ap.nav
    s.mode = Mode.GUIDED
    return s


def _to_autopilot(s) -> list:  # type: ignore[no-untyped-def]
    """What the supervisor has decided to send to the autopilot since it was last asked."""
    from uvpilot.supervisor.events import SendAutopilot

    return [m for a in s.take_actions() if isinstance(a, SendAutopilot) for m in a.msgs]


def _decide(action: Action, *causes: Cause):  # type: ignore[no-untyped-def]
    from uvpilot.supervisor.events import FailsafeDecided
    from uvpilot.supervisor.failsafe import FailsafeDecision

    return FailsafeDecided(FailsafeDecision(action, frozenset(causes), ()))


def test_daemon_stop_thrust_in_the_air_lands_and_on_the_ground_stops():
    from uvpilot.vehicles.modes import Mode

    s = _quad("nav_stale: stop-thrust")
    s.handle(_decide(Action.STOP_THRUST, Cause.NAV_STALE), T_S)
    assert s.failsafe_action == Action.LAND and not s.fs_stop and s.flying()
    assert s.mode == Mode.LAND and s.gnc.route is s.fs_land_route and s.gnc.route.kinds == ("land",)
    # the land point is where the vehicle is, 0.1 m below the ground
    np.testing.assert_allclose(s.gnc.reference.points_neu, [[10.0, 30.0, -0.1]], atol=1e-12)
    # on the ground (disarmed) the same decision stops the thrust
    g = _quad("nav_stale: stop-thrust")
    g.ap.armed = False
    g.handle(_decide(Action.STOP_THRUST, Cause.NAV_STALE), T_S)
    assert g.failsafe_action == Action.STOP_THRUST and g.fs_stop


def test_daemon_keeps_landing_when_the_cause_clears_or_a_milder_one_comes():
    s = _quad()
    s.handle(_decide(Action.LAND, Cause.AUTOPILOT_LOST), T_S)
    route = s.gnc.route
    assert route is s.fs_land_route and s.landing_in_progress()
    for later in (_decide(Action.CONTINUE), _decide(Action.HOLD, Cause.GEOFENCE),
                  _decide(Action.RETURN, Cause.BATTERY_LOW)):
        s.handle(later, T_S)
        assert s.gnc.route is route, later  # not hovering, not returning: still landing


def test_daemon_return_for_a_quadrotor_lands_at_home():
    from uvpilot.vehicles.modes import Mode

    s = _quad()
    s.handle(_decide(Action.RETURN, Cause.BATTERY_LOW), T_S)
    assert s.mode == Mode.RTL and s.gnc.route.kinds == ("waypoint", "land")
    # home (1, 2) at the present 5 m, then down at home
    np.testing.assert_allclose(s.gnc.reference.points_neu, [[1.0, 2.0, 5.0], [1.0, 2.0, -0.1]], atol=1e-12)


def test_daemon_sends_the_blind_descent_while_the_link_is_down():
    s = _quad()
    s.gnc.step(s.ap.nav, 0.01)
    s.handle(_decide(Action.LAND, Cause.AUTOPILOT_LOST), T_S)
    assert s.ap_lost
    assert s.at(T_S).blind_step(0.01) and s.blind_active
    (msg,) = _to_autopilot(s)[-1:]
    assert msg.get_type() == "SET_ACTUATOR_CONTROL_TARGET"
    # four equal demands (level at the frame, at rest): 0.0271542 / pwm_max 0.05, the 0.5 m/s^2 start
    np.testing.assert_allclose(msg.controls[0:4], 0.0271542 / 0.05, atol=2e-5)
    # navigation back in the air: the landing goes on closed loop from where the vehicle is now
    s.ap_lost = False
    s.last_nav_rx_s = float("inf")  # a frame just arrived
    back = to_nav_state(hover_state(10.5, -30.0, 4.0), 15.0)
    assert not s.at(T_S).nav_gap(back, 0.01) and not s.blind_active
    assert s.gnc.route is s.fs_land_route
    np.testing.assert_allclose(s.gnc.reference.points_neu, [[10.5, 30.0, -0.1]], atol=1e-12)


def test_daemon_idles_when_navigation_comes_back_on_the_ground():
    from uvpilot.vehicles.modes import Mode

    s = _quad()
    s.ap_lost = True
    assert s.at(T_S).blind_step(0.01)
    s.ap_lost = False
    s.last_nav_rx_s = float("inf")
    assert not s.at(T_S).nav_gap(to_nav_state(hover_state(10.0, -30.0, 0.0), 30.0), 0.01)
    assert s.mode == Mode.HOLD and not s.gnc.active  # motors idle (the pipeline is disengaged)


def _boat():  # type: ignore[no-untyped-def]
    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.service.daemon import VehicleContext

    return VehicleContext.build(parse_config(BOAT_CONFIG, "b.yaml"), load_vessel("thesis-3.1")).supervisor.at(T_S)


def test_a_boat_never_flies_blind():
    s = _boat()
    assert s.blind is None and not s.blind_step(0.01) and not s.landing_in_progress()


def test_daemon_a_ground_station_can_command_land_on_a_quadrotor_only():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.supervisor.supervisor import CommandArgs
    from uvpilot.vehicles.modes import Mode

    def command(s, p: tuple[float, ...]) -> int | None:  # type: ignore[no-untyped-def]
        """The MAV_RESULT of NAV_LAND for a vehicle that handles it; None for one that does not."""
        if mavlink2.MAV_CMD_NAV_LAND not in s.commands:
            return None
        return s.at(T_S).run_command(CommandArgs(None, mavlink2.MAV_CMD_NAV_LAND, p))

    s = _quad("")
    assert s.at(T_S).set_mode(Mode.LAND) == mavlink2.MAV_RESULT_ACCEPTED  # flying (armed, hovering 5 m up)
    assert s.mode == Mode.LAND and s.gnc.route.kinds == ("land",)
    np.testing.assert_allclose(s.gnc.reference.points_neu, [[10.0, 30.0, -0.1]], atol=1e-12)
    assert s.at(T_S).set_mode(Mode.LAND) == mavlink2.MAV_RESULT_ACCEPTED  # already landing: the same landing
    assert s.at(T_S).set_mode(Mode.HOLD) == mavlink2.MAV_RESULT_ACCEPTED and s.mode == Mode.HOLD  # may leave LAND
    # MAV_CMD_NAV_LAND lands here with latitude/longitude 0 (or NaN); elsewhere is a mission's job
    args = (0.0, 0.0, 0.0, math.nan)
    assert command(s, args + (47.1, 8.5, 0.0)) == mavlink2.MAV_RESULT_UNSUPPORTED
    assert command(s, args + (0.0, 0.0, 0.0)) == mavlink2.MAV_RESULT_ACCEPTED
    assert s.mode == Mode.LAND
    on_ground = _quad("")
    on_ground.ap.armed = False
    assert on_ground.at(T_S).set_mode(Mode.LAND) == mavlink2.MAV_RESULT_DENIED  # nothing to land
    boat = _boat()
    assert boat.set_mode(Mode.LAND) == mavlink2.MAV_RESULT_UNSUPPORTED
    assert command(boat, args + (0.0, 0.0, 0.0)) is None
