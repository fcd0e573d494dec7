"""The failsafe state machine, stepped in time like PX4's failsafe tests: assert the selected action."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.guidance.geofence import CircleZone, Geofence, PolygonZone
from uvpilot.service.failsafe import Action, Cause, FailsafeInputs, FailsafeMonitor, FailsafeParams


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


def test_gcs_heartbeat_loss_triggers_after_the_timeout_and_clears_with_hysteresis():
    mon = FailsafeMonitor(FailsafeParams(gcs_timeout_s=5.0, clear_after_s=2.0))
    last = 100.0
    # 4.9 s of silence: nothing; 5.1 s: return
    assert mon.step(healthy(104.9, last_gcs_heartbeat_s=last)).action == Action.CONTINUE
    d = mon.step(healthy(105.1, last_gcs_heartbeat_s=last))
    assert d.action == Action.RETURN and d.events == (("failsafe: ground station heartbeat lost: return",
                                                       Cause.GCS_LOST, True),)
    # the GCS is back at 110 s: still returning until 2 s of good link
    assert mon.step(healthy(110.0)).action == Action.RETURN
    assert mon.step(healthy(111.9)).action == Action.RETURN
    d = mon.step(healthy(112.0))
    assert d.action == Action.CONTINUE and d.events[0][2] is False


def test_a_flapping_link_does_not_clear_the_failsafe():
    mon = FailsafeMonitor(FailsafeParams(gcs_timeout_s=1.0, clear_after_s=2.0))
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
