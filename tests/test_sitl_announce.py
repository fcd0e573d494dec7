"""The SITL's first heartbeats, over a real 127.0.0.1 socket: it announces itself with a HEARTBEAT
every 0.2 s until its link has heard its companion, then beats at the usual 1 Hz.

Counted against the frames of the same link, not the wall clock: a lockstep world that is not
armed re-sends its present frame every 0.2 s, so before its companion speaks the SITL sends about
one HEARTBEAT per re-sent frame, and after it about one per five.
"""

from __future__ import annotations

import threading

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.mission import Home
from uvpilot.models.current import CurrentParams
from conftest import free_udp_ports
from uvpilot.sitl.mavlink_peer import SitlPeer
from uvpilot.sitl.world_peer import WorldPeer, next_beat_s
from uvpilot.vehicles.usv.plant import SimulatedUsv
from uvpilot.vehicles.usv.schema import SimSpec, SimStart


def _count(conn, frames: int) -> int:  # type: ignore[no-untyped-def]
    """HEARTBEATs that come with the next ``frames`` navigation frames (LOCAL_POSITION_NED)."""
    beats = seen = 0
    while seen < frames:
        m = conn.recv_match(type=["HEARTBEAT", "LOCAL_POSITION_NED"], blocking=True, timeout=5.0)
        assert m is not None, "the SITL went silent"
        if m.get_type() == "HEARTBEAT":
            beats += 1
        else:
            seen += 1
    return beats


def test_sitl_announces_itself_at_the_frame_rate_until_its_companion_speaks_then_at_1_hz() -> None:
    (port,) = free_udp_ports(1)
    companion = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, dialect="common",
                                           source_component=mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER)
    link = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1, source_component=1,
                                      dialect="common")
    sim = SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None, duration_s=10.0,
                  seed=1, faults=())
    peer = SitlPeer(link, SimulatedUsv(load_vessel("thesis-3.1"), sim), Home(0.0, 0.0), lockstep=True)
    stop = threading.Event()
    world = threading.Thread(target=WorldPeer([peer], lockstep=True).run, args=(stop.is_set,), daemon=True)
    world.start()
    try:
        # not heard yet: a beat (every 0.2 s) with about every re-sent frame (every 0.2 s); 1 Hz would give 1-2
        before = _count(companion, 5)
        assert before >= 4, before
        companion.mav.heartbeat_send(mavlink2.MAV_TYPE_ONBOARD_CONTROLLER, mavlink2.MAV_AUTOPILOT_INVALID,
                                     0, 0, mavlink2.MAV_STATE_ACTIVE)
        # heard: the beat already due (within one 0.2 s announce period), then one a second: 2 or 3 beats over
        # the next 10 frames (2 s), where announcing on would give 10
        after = _count(companion, 10)
        assert 2 <= after <= 4, after
        assert peer.heard
    finally:
        stop.set()
        world.join(5.0)
        link.close()
        companion.close()


def test_heartbeats_keep_a_fixed_schedule_when_each_is_sent_late() -> None:
    # due every 1 s from t = 0, each sent 30 ms late (a busy host): the schedule stays on whole seconds, so
    # 100 beats span 99 s, not 99 x 1.03 s; 2.5 periods behind (suspended): next one period from now, no burst
    due, sent = 0.0, []
    for _ in range(100):
        now = due + 0.03
        sent.append(now)
        due = next_beat_s(due, now, 1.0)
    assert sent[-1] - sent[0] == pytest.approx(99.0, abs=1e-9)
    assert next_beat_s(10.0, 12.5, 1.0) == 13.5
    assert next_beat_s(10.0, 11.0, 1.0) == 12.0  # exactly a period late: the next one is a period on
