"""The failsafe state machine, stepped in time like PX4's failsafe tests: assert the selected action."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pathlib import Path

import pytest

from uvpilot.guidance.geofence import CircleZone, Geofence, PolygonZone
from uvpilot.supervisor.failsafe import (Action, Cause, FailsafeDecision, FailsafeInputs, FailsafeMonitor,
                                      FailsafeParams)
from uvpilot.fdd.steering_authority import steering_authority_lost


def healthy(t: float, **kw) -> FailsafeInputs:
    base = dict(t_s=t, last_gcs_heartbeat_s=t, last_autopilot_heartbeat_s=t, last_nav_s=t, battery_fraction=0.9,
                fence_clearance_m=50.0)
    base.update(kw)
    return FailsafeInputs(**base)


def run(mon: FailsafeMonitor, inputs) -> list:  # type: ignore[no-untyped-def]
    return [mon.step(x) for x in inputs]


def test_all_healthy_continues():
    mon = FailsafeMonitor()
    d = mon.step(healthy(10.0))
    assert d.action == Action.CONTINUE and not d.active and not d.events


def with_actions(**kw) -> dict:  # type: ignore[no-untyped-def]
    actions = dict(FailsafeParams().actions)
    actions.update({Cause[k.upper()]: v for k, v in kw.items()})
    return actions


def test_gcs_heartbeat_loss_triggers_after_the_timeout_and_clears_with_hysteresis():
    mon = FailsafeMonitor(FailsafeParams(gcs_timeout_s=5.0, clear_after_s=2.0,
                                         actions=with_actions(gcs_lost=Action.RETURN)))
    last = 100.0
    # 4.9 s of silence: nothing; 5.1 s: return
    assert mon.step(healthy(104.9, last_gcs_heartbeat_s=last)).action == Action.CONTINUE
    d = mon.step(healthy(105.1, last_gcs_heartbeat_s=last))
    assert d.action == Action.RETURN and d.events == (("failsafe: ground station lost: return",
                                                       Cause.GCS_LOST, True),)
    # the GCS is back at 110 s: still returning until 2 s of good link
    assert mon.step(healthy(110.0)).action == Action.RETURN
    assert mon.step(healthy(111.9)).action == Action.RETURN
    d = mon.step(healthy(112.0))
    assert d.action == Action.CONTINUE and d.events[0][2] is False


def test_a_flapping_link_does_not_clear_the_failsafe():
    mon = FailsafeMonitor(FailsafeParams(gcs_timeout_s=1.0, clear_after_s=2.0,
                                         actions=with_actions(gcs_lost=Action.RETURN)))
    mon.step(healthy(10.0, last_gcs_heartbeat_s=8.0))
    t, last = 10.0, 8.0
    for _ in range(10):  # heard every 1.5 s: good, then bad again, never 2 s of good
        t += 0.5
        last = t
        assert mon.step(healthy(t, last_gcs_heartbeat_s=last)).action == Action.RETURN
        t += 1.2
        assert mon.step(healthy(t, last_gcs_heartbeat_s=last)).action == Action.RETURN


def test_no_gcs_failsafe_before_any_ground_station_was_heard():
    mon = FailsafeMonitor()
    assert mon.step(healthy(1000.0, last_gcs_heartbeat_s=-math.inf)).action == Action.CONTINUE


def test_most_severe_action_wins_and_the_next_takes_over_when_it_clears():
    mon = FailsafeMonitor(FailsafeParams(clear_after_s=1.0))
    d = mon.step(healthy(50.0, battery_fraction=0.1, last_autopilot_heartbeat_s=40.0))
    assert d.active == {Cause.BATTERY_LOW, Cause.AUTOPILOT_LOST} and d.action == Action.STOP_THRUST
    mon.step(healthy(51.0, battery_fraction=0.1))
    d = mon.step(healthy(52.1, battery_fraction=0.1))  # autopilot good for 1.1 s: cleared
    assert d.active == {Cause.BATTERY_LOW} and d.action == Action.RETURN


def test_battery_needs_to_recover_past_the_clear_threshold():
    mon = FailsafeMonitor(FailsafeParams(battery_low_fraction=0.2, battery_clear_fraction=0.25, clear_after_s=1.0))
    mon.step(healthy(0.0, battery_fraction=0.19))
    for t in np.arange(0.5, 5.0, 0.5):  # 0.22: above low, below clear: stays
        assert mon.step(healthy(float(t), battery_fraction=0.22)).action == Action.RETURN
    mon.step(healthy(5.0, battery_fraction=0.3))
    assert mon.step(healthy(6.0, battery_fraction=0.3)).action == Action.CONTINUE


def test_stale_navigation_and_nan_inputs_are_unsafe():
    mon = FailsafeMonitor()
    assert mon.step(healthy(10.0, last_nav_s=9.4)).action == Action.STOP_THRUST
    mon2 = FailsafeMonitor()
    d = mon2.step(healthy(10.0, battery_fraction=math.nan, fence_clearance_m=math.nan))
    assert {Cause.BATTERY_LOW, Cause.GEOFENCE} <= d.active


def test_configured_actions_are_used():
    actions = dict(FailsafeParams().actions)
    actions[Cause.GEOFENCE] = Action.RETURN
    mon = FailsafeMonitor(FailsafeParams(actions=actions))
    assert mon.step(healthy(1.0, fence_clearance_m=0.5)).action == Action.RETURN
    with pytest.raises(ValueError, match="no action configured"):
        FailsafeParams(actions={Cause.GEOFENCE: Action.HOLD})


def test_geofence_clearance_by_hand():
    square = PolygonZone(np.array([[0, 0], [0, 100], [100, 100], [100, 0]], dtype=float))
    assert square.clearance_m(np.array([50.0, 50.0])) == pytest.approx(50.0)
    assert square.clearance_m(np.array([10.0, 97.0])) == pytest.approx(3.0)
    assert square.clearance_m(np.array([-4.0, 50.0])) == pytest.approx(-4.0)  # outside: breached by 4 m
    assert square.clearance_m(np.array([103.0, 104.0])) == pytest.approx(-5.0)  # corner: 3-4-5
    island = CircleZone(50.0, 50.0, 10.0, inclusion=False)
    fence = Geofence((square, island))
    assert fence.signed_clearance_m(np.array([50.0, 65.0])) == pytest.approx(5.0)  # 5 m off the island
    assert fence.signed_clearance_m(np.array([50.0, 55.0])) == pytest.approx(-5.0)  # on it
    assert Geofence().signed_clearance_m(np.array([1e9, 0.0])) == math.inf


def test_fence_breach_holds_and_clears_only_well_inside():
    p = FailsafeParams(fence_margin_m=2.0, fence_clear_m=1.0, clear_after_s=1.0)
    mon = FailsafeMonitor(p)
    assert mon.step(healthy(0.0, fence_clearance_m=1.9)).action == Action.HOLD
    assert mon.step(healthy(1.0, fence_clearance_m=2.5)).action == Action.HOLD  # within the hysteresis band
    assert mon.step(healthy(3.0, fence_clearance_m=2.5)).action == Action.HOLD
    mon.step(healthy(4.0, fence_clearance_m=3.1))
    assert mon.step(healthy(5.0, fence_clearance_m=3.1)).action == Action.CONTINUE


# ---------------------------------------------------------------- stepped in time, PX4 style


class Vehicle:
    """Feeds the monitor as the daemon does, every 0.1 s; a link is heard at every step unless cut.

    Time is ``tick / 10`` so that the thresholds are hit exactly (5.0 s of silence is
    not yet "more than 5 s").
    """

    def __init__(self, params: FailsafeParams) -> None:
        self.mon = FailsafeMonitor(params)
        self.tick = 0
        self.cut: set[str] = set()  # "gcs", "autopilot", "nav"
        self.last = {"gcs": 0.0, "autopilot": 0.0, "nav": 0.0}
        self.battery = 0.9
        self.clearance_m = 50.0
        self.actuator_failed = False
        self.events: list[tuple[float, str, bool]] = []
        self.decision = self.step()

    @property
    def t(self) -> float:
        return self.tick / 10

    def step(self) -> FailsafeDecision:
        for link in self.last:
            if link not in self.cut:
                self.last[link] = self.t
        d = self.mon.step(FailsafeInputs(
            t_s=self.t, last_gcs_heartbeat_s=self.last["gcs"], last_autopilot_heartbeat_s=self.last["autopilot"],
            last_nav_s=self.last["nav"], battery_fraction=self.battery, fence_clearance_m=self.clearance_m,
            actuator_fault_unrecoverable=self.actuator_failed))
        self.events += [(self.t, text, raised) for text, _, raised in d.events]
        self.decision = d
        return d

    def run_until(self, t_s: float) -> FailsafeDecision:
        while self.tick < round(t_s * 10):
            self.tick += 1
            self.step()
        return self.decision


def _break(v: Vehicle, cause: Cause) -> None:
    if cause == Cause.GCS_LOST:
        v.cut.add("gcs")
    elif cause == Cause.AUTOPILOT_LOST:
        v.cut.add("autopilot")
    elif cause == Cause.NAV_STALE:
        v.cut.add("nav")
    elif cause == Cause.BATTERY_LOW:
        v.battery = 0.19
    elif cause == Cause.GEOFENCE:
        v.clearance_m = 1.5
    else:
        v.actuator_failed = True


def _repair(v: Vehicle, cause: Cause) -> None:
    v.cut.discard({Cause.GCS_LOST: "gcs", Cause.AUTOPILOT_LOST: "autopilot", Cause.NAV_STALE: "nav"}.get(cause, ""))
    if cause == Cause.BATTERY_LOW:
        v.battery = 0.9  # a swapped battery
    elif cause == Cause.GEOFENCE:
        v.clearance_m = 50.0
    elif cause == Cause.ACTUATOR_FAULT:
        v.actuator_failed = False


ALL_RETURN = {c: Action.RETURN for c in Cause}
P = FailsafeParams(gcs_timeout_s=5.0, autopilot_timeout_s=3.0, nav_stale_s=0.5, clear_after_s=2.0)


@pytest.mark.parametrize("cause, delay_s, action", [
    # detection delay: the timeout for the links (the first 0.1 s step beyond it), the persistence (1 s) for
    # the actuator estimate, none for the rest
    (Cause.GCS_LOST, 5.0, Action.CONTINUE),
    (Cause.AUTOPILOT_LOST, 3.0, Action.STOP_THRUST),
    (Cause.NAV_STALE, 0.5, Action.STOP_THRUST),
    (Cause.BATTERY_LOW, None, Action.RETURN),
    (Cause.GEOFENCE, None, Action.HOLD),
    (Cause.ACTUATOR_FAULT, 1.0, Action.HOLD),
])
def test_each_cause_raises_on_time_selects_its_default_action_and_clears_after_clear_after_s(cause, delay_s, action):
    v = Vehicle(P)
    v.run_until(10.0)
    _break(v, cause)
    if delay_s is not None:
        d = v.run_until(10.0 + delay_s)  # silent for exactly the timeout: not yet "more than"
        assert not d.active and d.action == Action.CONTINUE
    raised_at = round(10.0 + (delay_s or 0.0) + 0.1, 1)  # the first 0.1 s step that sees it
    d = v.run_until(raised_at)
    assert d.active == {cause} and d.action == action
    assert v.events == [(raised_at, f"failsafe: {cause.value}: {action.name.lower().replace('_', ' ')}", True)]
    v.run_until(20.0)
    _repair(v, cause)
    assert v.run_until(21.9).active == {cause}  # good for 1.9 s (from 20.1): still held
    d = v.run_until(22.1)  # good since 20.1 s, cleared at 22.1 s
    assert not d.active and d.action == Action.CONTINUE
    assert v.events[-1] == (22.1, f"failsafe cleared: {cause.value}", False)


def test_an_actuator_estimate_transient_shorter_than_the_persistence_is_no_fault():
    """The 4.4 laws' rudder estimate dips below the threshold for up to 0.31 s after a start or a fault's onset;
    with actuator_persist_s 1 s such dips raise nothing, and a break restarts the count."""
    v = Vehicle(P)
    v.run_until(10.0)
    for _ in range(3):  # 0.9 s bad (first seen 0.1 s after the break), then good again
        v.actuator_failed = True
        v.run_until(v.t + 0.9)
        v.actuator_failed = False
        v.run_until(v.t + 0.1)
    assert not v.decision.active and v.events == []
    v.actuator_failed = True
    start = v.t
    assert not v.run_until(round(start + 1.0, 1)).active  # held 0.9 s from the first step that saw it
    assert v.run_until(round(start + 1.1, 1)).active == {Cause.ACTUATOR_FAULT}


def test_the_actuator_persistence_is_a_checked_parameter():
    assert FailsafeParams().actuator_persist_s == 1.0
    for bad in (-0.1, math.nan, math.inf):
        with pytest.raises(ValueError, match="actuator_persist_s"):
            FailsafeParams(actuator_persist_s=bad)


def test_configured_actions_are_selected_for_every_cause():
    for cause in Cause:
        v = Vehicle(dataclasses.replace(P, actions=ALL_RETURN))
        v.run_until(1.0)
        _break(v, cause)
        assert v.run_until(10.0).action == Action.RETURN, cause


def test_default_ground_station_loss_only_warns():
    v = Vehicle(FailsafeParams())
    v.run_until(1.0)
    v.cut.add("gcs")
    d = v.run_until(6.1)
    assert d.active == {Cause.GCS_LOST} and d.action == Action.CONTINUE
    assert v.events == [(6.1, "failsafe: ground station lost: continue", True)]


def test_all_causes_at_once_then_cleared_one_by_one_step_down_in_severity():
    v = Vehicle(dataclasses.replace(P, actions=with_actions(gcs_lost=Action.RETURN)))
    v.run_until(10.0)
    for c in Cause:
        _break(v, c)
    assert v.run_until(15.1).action == Action.STOP_THRUST and v.decision.active == set(Cause)
    expected = [
        (Cause.AUTOPILOT_LOST, Action.STOP_THRUST),  # nav still stale: still no thrust
        (Cause.NAV_STALE, Action.HOLD),  # fence breach and actuator failure both hold
        (Cause.GEOFENCE, Action.HOLD),
        (Cause.ACTUATOR_FAULT, Action.RETURN),  # battery low and ground station lost both return
        (Cause.BATTERY_LOW, Action.RETURN),
        (Cause.GCS_LOST, Action.CONTINUE),
    ]
    t = 20.0
    for cause, after in expected:
        _repair(v, cause)
        t += 3.0
        assert v.run_until(t).action == after, cause
        assert cause not in v.decision.active


def test_ground_station_loss_during_a_fence_breach_holds_then_returns_when_the_fence_clears():
    v = Vehicle(dataclasses.replace(P, actions=with_actions(gcs_lost=Action.RETURN)))
    v.run_until(1.0)
    v.clearance_m = 0.5
    assert v.run_until(1.1).action == Action.HOLD
    v.cut.add("gcs")
    assert v.run_until(8.0).action == Action.HOLD and v.decision.active == {Cause.GEOFENCE, Cause.GCS_LOST}
    v.clearance_m = 10.0
    assert v.run_until(10.0).action == Action.HOLD  # 1.9 s in the clear
    assert v.run_until(10.2).action == Action.RETURN


@pytest.mark.parametrize("cause", list(Cause))
@pytest.mark.parametrize("action", list(Action))
def test_every_event_text_fits_a_statustext(cause, action):
    actions = {c: action for c in Cause}
    v = Vehicle(dataclasses.replace(P, actions=actions, can_land=action == Action.LAND))  # a boat cannot land
    v.run_until(1.0)
    _break(v, cause)
    v.run_until(10.0)
    _repair(v, cause)
    v.run_until(20.0)
    assert len(v.events) == 2 and all(len(text) <= 50 for _, text, _ in v.events)


def test_inclusion_groups_any_group_suffices_and_all_zones_of_a_group_count():
    square = PolygonZone(np.array([[0, 0], [0, 100], [100, 100], [100, 0]], dtype=float), group=0)
    far = CircleZone(300.0, 0.0, 50.0, group=1)
    two_groups = Geofence((square, far))
    assert two_groups.signed_clearance_m(np.array([300.0, 10.0])) == pytest.approx(40.0)  # in group 1: 50 - 10
    assert two_groups.signed_clearance_m(np.array([200.0, 0.0])) == pytest.approx(-50.0)  # best: 50 - 100
    one_group = Geofence((square, CircleZone(50.0, 50.0, 30.0)))
    assert one_group.signed_clearance_m(np.array([50.0, 50.0])) == pytest.approx(30.0)  # min(50, 30)
    assert one_group.signed_clearance_m(np.array([10.0, 10.0])) == pytest.approx(30.0 - math.hypot(40.0, 40.0))


@pytest.mark.parametrize("diag, failed", [
    ({}, False),  # the LOS heading controller has no fault estimate
    ({"lpv_eff_thrust": 1.0, "lpv_eff_rudder": 0.1}, False),  # at the threshold: not below it
    ({"lpv_eff_thrust": 1.0, "lpv_eff_rudder": 0.09}, True),
    ({"lpv_eff_thrust": 0.0, "lpv_eff_rudder": 1.0}, True),  # thruster outage
    ({"lpv_eff_thrust": math.nan, "lpv_eff_rudder": 1.0}, False),
    ({"f_hat_nm": 900.0}, False),  # 90 % of the 1000 N m authority: not beyond it
    ({"f_hat_nm": -901.0}, True),
    ({"f_hat_nm": math.nan}, False),
])
def test_unrecoverable_actuator_fault_from_the_controller_estimates(diag, failed):
    assert steering_authority_lost(diag, 1000.0, min_effectiveness=0.1, max_fault_fraction=0.9) is failed


def test_the_sitl_battery_drains_linearly_with_armed_time_only():
    from types import SimpleNamespace

    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.loading.missions import load_mission
    from uvpilot.sitl.mavlink_peer import SitlPeer
    from uvpilot.vehicles.usv.plant import SimulatedUsv

    m = load_mission(Path(__file__).resolve().parents[1] / "missions" / "thesis" / "alos-scenario1.yaml")
    vehicle = SimulatedUsv(load_vessel(m.vessel), m.sim)
    sent: list = []
    mav = SimpleNamespace(srcSystem=1, srcComponent=1, send=sent.append)  # the peer's outgoing side only
    peer = SitlPeer(SimpleNamespace(mav=mav), vehicle, m.home, lockstep=True,  # type: ignore[arg-type]
                    battery_endurance_s=10.0)
    assert peer.battery_remaining_pct() == 100
    steps_2_s = round(2.0 / vehicle.dt_s)
    peer.armed = True
    for _ in range(steps_2_s):  # 2 s of 10 s armed -> 80 %
        peer.advance(peer.demand)
    peer.armed = False
    for _ in range(steps_2_s):  # disarmed: no drain
        peer.advance(peer.demand)
    assert peer.battery_remaining_pct() == 80
    peer._send_stream(mavlink2.MAVLINK_MSG_ID_SYS_STATUS, vehicle.nav())
    assert sent[-1].get_type() == "SYS_STATUS" and sent[-1].battery_remaining == 80


# ---------------------------------------------------------------- how a hosted vehicle applies a decision

#: the supervisor's time in these tests, s (it only matters that it is the same throughout)
T_S = 100.0


def _service_yaml(vehicle: str, rest: str) -> str:
    """A daemon configuration for in-process tests: ``vehicle`` lines, the two loopback links, ``rest``."""
    return f"""{vehicle}
autopilot: {{url: "udpin:127.0.0.1:14550"}}
gcs: {{url: "udpin:127.0.0.1:14560"}}
{rest}
"""


def _vehicle(actions: str = ""):  # type: ignore[no-untyped-def]
    """The supervisor of the vehicle the daemon builds for a boat's config, armed, heard, at (30, 40)."""
    from uvpilot.loading.catalogue import load_vessel
    from uvpilot.loading.configs import parse_config
    from uvpilot.models.signals import NavState
    from uvpilot.service.daemon import VehicleContext

    cfg = parse_config(_service_yaml("vehicle: usv\nvessel: thesis-3.1",
                                     f"speed_mps: 1.5\nfailsafe: {{actions: {{{actions}}}}}"), "c.yaml")
    s = VehicleContext.build(cfg, load_vessel("thesis-3.1")).supervisor.at(T_S)
    s.ap_seen, s.ap_lost, s.ap.armed = True, False, True
    s.ap.nav = NavState(10.0, 30.0, 40.0, 0, 1.0, 0, 0, 0, 0, 0.3, 0, 0, 0)
    s.home_ne = (1.0, 2.0)
    return s


def _flying(s):  # type: ignore[no-untyped-def]
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.guidance.route import Route
    from uvpilot.vehicles.modes import Mode

    from uvpilot.mavlink.mission_item import MissionItem

    s.missions.seed([MissionItem(0, mavlink2.MAV_FRAME_LOCAL_NED, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0,
                                 math.nan, 1_000_000, 1_000_000, 0.0)])  # (100 m, 100 m)
    s.gnc.start(Route.simple(np.array([[100.0, 100.0]]), 1.5), s.ap.nav)
    s.mode, s.mission_state = Mode.AUTO, mavlink2.MISSION_STATE_ACTIVE
    return s


def _decide(action: Action, *causes: Cause):  # type: ignore[no-untyped-def]
    from uvpilot.supervisor.events import FailsafeDecided

    return FailsafeDecided(FailsafeDecision(action, frozenset(causes), ()))


def test_daemon_stop_thrust_from_the_link_resumes_the_mission_when_it_clears():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.vehicles.modes import Mode

    s = _flying(_vehicle())
    s.handle(_decide(Action.STOP_THRUST, Cause.AUTOPILOT_LOST, Cause.NAV_STALE), T_S)
    assert s.ap_lost and not s.flying() and s.system_status() == mavlink2.MAV_STATE_CRITICAL
    s.handle(_decide(Action.STOP_THRUST, Cause.NAV_STALE), T_S)  # link back, nav not yet
    assert not s.ap_lost and not s.flying()
    s.handle(_decide(Action.CONTINUE), T_S)
    assert s.mode == Mode.AUTO and s.flying()


def test_daemon_stop_thrust_from_any_other_cause_holds_when_it_clears():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.vehicles.modes import Mode

    s = _flying(_vehicle("geofence: stop-thrust"))
    s.handle(_decide(Action.STOP_THRUST, Cause.GEOFENCE), T_S)
    assert s.mode == Mode.AUTO and not s.flying()
    assert s.at(T_S).start_mission(None) == mavlink2.MAV_RESULT_TEMPORARILY_REJECTED
    s.handle(_decide(Action.STOP_THRUST, Cause.GEOFENCE, Cause.NAV_STALE), T_S)
    s.handle(_decide(Action.CONTINUE), T_S)
    assert s.mode == Mode.HOLD and s.mission_state == mavlink2.MISSION_STATE_PAUSED and not s.gnc.active


def test_daemon_hold_and_return_and_what_heartbeat_says():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.vehicles.modes import Mode

    s = _flying(_vehicle())
    s.handle(_decide(Action.HOLD, Cause.ACTUATOR_FAULT), T_S)
    assert s.mode == Mode.HOLD and s.system_status() == mavlink2.MAV_STATE_EMERGENCY
    s.handle(_decide(Action.CONTINUE), T_S)
    assert s.mode == Mode.HOLD and s.system_status() == mavlink2.MAV_STATE_ACTIVE  # no automatic resume
    s = _flying(_vehicle())
    s.handle(_decide(Action.RETURN, Cause.BATTERY_LOW), T_S)
    assert s.mode == Mode.RTL and s.system_status() == mavlink2.MAV_STATE_CRITICAL
    assert s.gnc.route is not None and s.gnc.route.waypoints_ne.tolist() == [[1.0, 2.0]]  # one leg, to home
    s.handle(_decide(Action.HOLD, Cause.BATTERY_LOW, Cause.GEOFENCE), T_S)  # more severe: hold
    assert s.mode == Mode.HOLD
    s.ap.armed = False
    s.handle(_decide(Action.RETURN, Cause.BATTERY_LOW), T_S)
    assert s.mode == Mode.HOLD and s.at(T_S).return_to_launch("test") == mavlink2.MAV_RESULT_DENIED  # disarmed


def test_daemon_fence_clearance_uses_the_uploaded_fence_over_the_configured_one_and_keeps_it_without_nav():
    from pymavlink.dialects.v20 import common as mavlink2

    from uvpilot.mavlink.fence_items import circle_item

    local = mavlink2.MAV_FRAME_LOCAL_NED
    s = _vehicle()
    assert s.fence_clearance_m() == math.inf  # no fence at all
    s.cfg = dataclasses.replace(s.cfg, fence_items=(circle_item((0.0, 0.0), 60.0, inclusion=True, frame=local, seq=0),))
    assert s.fence_clearance_m() == pytest.approx(10.0)  # at (30, 40): 60 - 50
    s.missions.seed_fence([circle_item((30.0, 0.0), 45.0, inclusion=True, frame=local, seq=0)])
    assert s.fence_clearance_m() == pytest.approx(5.0)  # the uploaded one: 45 - 40
    s.ap.forget_frames()  # link lost: no position
    assert s.fence_clearance_m() == pytest.approx(5.0)
    s.missions.seed_fence([])
    s.ap.nav = None
    assert s.fence_clearance_m() == pytest.approx(5.0)  # configured fence back, still no position


def test_daemon_quadrotor_actuator_failure_comes_from_the_4_2_estimate(quad_synthesis_dir, monkeypatch):
    from uvpilot.loading.configs import parse_config
    from uvpilot.loading.catalogue import load_airframe
    from uvpilot.vehicles.quadrotor.pipeline import QuadGncOutput
    from uvpilot.service.daemon import VehicleContext

    monkeypatch.setenv("XDG_CACHE_HOME", str(quad_synthesis_dir.parents[1]))  # the daemon's default cache: shared
    quad = load_airframe("thesis-4.1")

    def vehicle(law):  # type: ignore[no-untyped-def]
        cfg = parse_config(_service_yaml("vehicle: quadrotor\nairframe: thesis-4.1",
                                         f"speed_mps: 0.8\ncontrol: {{law: {law}}}"), "q.yaml")
        return VehicleContext.build(cfg, quad).supervisor

    def output(f_hat, pwm):  # type: ignore[no-untyped-def]
        diag = {"nav_valid": 1.0}
        if f_hat is not None:
            diag.update({f"f_hat_{m}": v for m, v in zip(("front", "rear", "left", "right"), f_hat)})
        return QuadGncOutput(None, None, True, diag, reference_neu=np.zeros(3), pwm=np.asarray(pwm, dtype=float),
                             vertical_error_m=0.0)  # type: ignore[arg-type]

    s = vehicle("quad-aftc")
    assert not s.actuator_failed()  # no step yet
    s.last_out = output([0.0095] * 4, [0.0382] * 4)  # 25 % lost everywhere: 18 N, flyable
    assert not s.actuator_failed()
    s.last_out = output([0.03] * 4, [0.05] * 4)  # 60 %: 9.6 N for 13.7 N
    assert s.actuator_failed()
    b = vehicle("quad-baseline")
    b.last_out = output(None, [0.05] * 4)  # a law without an estimate never reports one
    assert not b.actuator_failed()
