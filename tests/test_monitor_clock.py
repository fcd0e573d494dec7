"""The failsafe monitors' clock (uvpilot/supervisor/monitor_clock.py): in lockstep the vehicle causes
(fence, battery, actuator) run on the navigation frames' simulated time and the link causes on the
wall clock; in real time every cause runs on the wall clock's 0.1 s tick. Time is stepped by hand."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from test_failsafe import healthy
from test_supervisor import BOAT, Bench, texts
from uvpilot.loading.catalogue import load_vessel
from uvpilot.mavlink.fence_items import circle_item
from uvpilot.supervisor.events import MonitorTick
from uvpilot.supervisor.failsafe import Cause, FailsafeMonitor, FailsafeParams
from uvpilot.supervisor.monitor_clock import LINK_CAUSES, VEHICLE_CAUSES, MonitorClock


def test_the_vehicle_causes_tick_on_the_first_frame_of_each_tenth_of_a_simulated_second():
    clock = MonitorClock(simulated=True)
    frames_ms = list(range(0, 420, 20)) + [430, 440, 510]  # 50 Hz, then a frame 30 ms late, then a 70 ms gap
    ticks = [t for t in frames_ms if clock.frame_tick(t / 1000.0)]
    assert ticks == [0, 100, 200, 300, 400, 510]
    assert not clock.frame_tick(0.51)  # a re-sent frame (the world waits) is no new tick
    assert clock.frame_tick(0.02)  # the clock went back (the SITL restarted): it starts over
    assert not clock.frame_tick(0.08) and clock.frame_tick(0.1)
    assert clock.standing_tick(armed=False) and not clock.standing_tick(armed=True)
    assert clock.wall_causes == LINK_CAUSES and LINK_CAUSES | VEHICLE_CAUSES == frozenset(Cause)
    assert not LINK_CAUSES & VEHICLE_CAUSES


def test_in_real_time_no_frame_is_a_tick_and_the_wall_tick_judges_every_cause():
    clock = MonitorClock(simulated=False)
    assert not any(clock.frame_tick(t / 1000.0) for t in range(0, 1000, 20))
    assert not clock.standing_tick(armed=False)
    assert clock.wall_causes == frozenset(Cause)


def test_causes_stepped_apart_keep_their_own_clock_and_state():
    mon = FailsafeMonitor(FailsafeParams(clear_after_s=2.0, actuator_persist_s=1.0))
    # simulated clock at 100 s, wall clock at 5 s: each family only reads its own
    d = mon.step(healthy(100.0, battery_fraction=0.1, actuator_fault_unrecoverable=True), VEHICLE_CAUSES)
    assert d.active == {Cause.BATTERY_LOW}
    d = mon.step(healthy(5.0, last_autopilot_heartbeat_s=1.0), LINK_CAUSES)  # 4 s > 3 s: lost
    assert d.active == {Cause.BATTERY_LOW, Cause.AUTOPILOT_LOST}  # the battery stands, judged or not
    # the actuator's 1 s persistence counts simulated seconds only: 1000 wall seconds of link ticks add nothing
    mon.step(healthy(1005.0, actuator_fault_unrecoverable=True), LINK_CAUSES)
    assert Cause.ACTUATOR_FAULT not in mon.step(healthy(100.9, battery_fraction=0.1,
                                                        actuator_fault_unrecoverable=True), VEHICLE_CAUSES).active
    assert Cause.ACTUATOR_FAULT in mon.step(healthy(101.0, battery_fraction=0.1,
                                                    actuator_fault_unrecoverable=True), VEHICLE_CAUSES).active


LOCKSTEP_BOAT = BOAT + "loop: {rate_hz: 50, lockstep: true}\n"


def _sys_status(bench: Bench, battery_pct: int) -> None:
    bench.autopilot(mavlink2.MAVLink_sys_status_message(0, 0, 0, 0, 12600, -1, battery_pct, 0, 0, 0, 0, 0, 0))


def _frames_until_text(bench: Bench, text: str, frames: int) -> float | None:
    """Send ``frames`` 0.1 s frames (simulated), the wall clock standing; the simulated time ``text`` came at."""
    for _ in range(frames):
        if any(text in t for t in texts(bench.frame(10.0, 20.0))):
            return bench.boot_ms / 1000.0
    return None


def test_lockstep_battery_failsafe_is_raised_and_cleared_on_simulated_seconds():
    boat = Bench(LOCKSTEP_BOAT, load_vessel("thesis-3.1"))
    boat.up()  # frame at 1.1 s simulated, wall t = 0
    _sys_status(boat, 10)  # below the 20 % threshold
    boat.t = 0.5
    assert texts(boat.do(MonitorTick())) == []  # the wall tick judges only the links in lockstep
    assert _frames_until_text(boat, "failsafe: battery low: return", 1) == pytest.approx(1.2)  # the next frame
    _sys_status(boat, 30)  # above the 25 % clear threshold: clears clear_after_s = 2 simulated s later
    cleared = _frames_until_text(boat, "failsafe cleared: battery low", 30)
    assert cleared == pytest.approx(1.3 + 2.0)  # first seen good at the 1.3 s frame; the wall clock still 0.5 s
    assert boat.t == 0.5


def test_lockstep_link_loss_is_still_seen_on_the_wall_clock_when_the_frames_stop():
    boat = Bench(LOCKSTEP_BOAT, load_vessel("thesis-3.1"))
    boat.up()  # the last frame and heartbeat at wall t = 0; then the SITL is gone: no frame, no simulated time
    boat.t = 3.0
    assert "failsafe: autopilot link lost: stop thrust" not in texts(boat.do(MonitorTick()))  # 3 s: not > 3 s
    boat.t = 3.1
    assert "failsafe: autopilot link lost: stop thrust" in texts(boat.do(MonitorTick()))


def test_real_time_battery_failsafe_is_raised_on_the_wall_tick_not_on_a_frame():
    boat = Bench(BOAT, load_vessel("thesis-3.1"))
    boat.up()
    _sys_status(boat, 10)
    assert _frames_until_text(boat, "failsafe: battery low", 10) is None  # frames alone judge nothing
    boat.t = 0.1
    assert "failsafe: battery low: return" in texts(boat.do(MonitorTick()))


def test_lockstep_fence_breach_is_reported_while_disarmed_though_the_world_stands():
    boat = Bench(LOCKSTEP_BOAT, load_vessel("thesis-3.1"))
    boat.up(armed=False)  # its first frame at 1.1 s simulated was a tick: no fence, nothing
    assert boat.sup.fs_active == frozenset()
    # a ground station uploads an exclusion circle about the boat; disarmed, the world stands at 1.1 s and sends
    # no new frame: the wall tick judges the fence, at 1.1 s simulated (on frames alone it would wait for arming)
    boat.sup.missions.seed_fence([circle_item((10.0, 20.0), 10.0, inclusion=False, frame=mavlink2.MAV_FRAME_LOCAL_NED,
                                              seq=0)])
    boat.t = 0.1
    assert "failsafe: geofence breach: hold" in texts(boat.do(MonitorTick()))
    boat.sup.missions.seed_fence([])  # gone again: good, but simulated time stands, so it does not clear
    for k in range(2, 40):  # (the wall clock's link causes go on: no frame for 0.5 s is stale navigation)
        boat.t = 0.1 * k
        assert not [t for t in texts(boat.do(MonitorTick())) if "geofence" in t]
    assert Cause.GEOFENCE in boat.sup.fs_active
