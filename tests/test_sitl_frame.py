"""The SITL's navigation frame travels as one datagram, over a real 127.0.0.1 socket.

A step's LOCAL_POSITION_NED and ATTITUDE, with the slower streams when they are due, are written
at once: the companion wakes once a step for them (bench_lockstep: 13-20 % of the daemon's and the
SITL's CPU per step against a datagram each), and its parser reads the packets in turn.
"""

from __future__ import annotations

import select

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import free_udp_ports
from uvpilot.loading.catalogue import load_vessel
from uvpilot.mission import Home
from uvpilot.models.current import CurrentParams
from uvpilot.sitl.mavlink_peer import SitlPeer
from uvpilot.vehicles.usv.plant import SimulatedUsv
from uvpilot.vehicles.usv.schema import SimSpec, SimStart


def _datagrams(sock) -> list[bytes]:  # type: ignore[no-untyped-def]
    """Every datagram queued at ``sock`` (loopback queues one at the receiver as its sendto returns)."""
    got = []
    while select.select([sock], [], [], 0.0)[0]:
        got.append(sock.recv(65536))
    return got


def test_a_frame_is_one_datagram_of_numbered_packets_and_the_streams_come_when_due() -> None:
    (port,) = free_udp_ports(1)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=1,
                                      dialect="common")
    companion = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                           dialect="common")
    try:
        sim = SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None, duration_s=10.0,
                      seed=1, faults=())
        usv = SimulatedUsv(load_vessel("thesis-3.1"), sim)
        peer = SitlPeer(conn, usv, Home(0.0, 0.0), lockstep=True)
        companion.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert peer.recv(5.0) is not None  # udpin learns where to send from what it hears
        parser = mavlink2.MAVLink(None)
        frames = []
        for _ in range(6):  # 0.02 s apart: every stream is due at 0 s, the 10 Hz ones again at 0.1 s
            peer.send_frame()
            frames.append(_datagrams(companion.port))
            peer.advance(usv.idle_command())
        assert [len(d) for d in frames] == [1] * 6
        first = parser.parse_buffer(frames[0][0])
        assert [m.get_type() for m in first] == ["LOCAL_POSITION_NED", "ATTITUDE", "GLOBAL_POSITION_INT",
                                                 "SERVO_OUTPUT_RAW", "SYS_STATUS"]
        assert [m.get_seq() for m in first] == [0, 1, 2, 3, 4]
        later = [parser.parse_buffer(d[0]) for d in frames[1:]]
        nav = ["LOCAL_POSITION_NED", "ATTITUDE"]
        assert [[m.get_type() for m in f] for f in later] == [nav] * 4 + [nav + ["GLOBAL_POSITION_INT",
                                                                                  "SERVO_OUTPUT_RAW"]]
        assert [m.get_seq() for f in later for m in f] == list(range(5, 17))
        assert [f[0].time_boot_ms for f in [first, *later]] == [0, 20, 40, 60, 80, 100]
        assert peer.mav.file is conn  # the link is the peer's own again after each frame
        assert peer.mav.total_packets_sent == 17
    finally:
        companion.close()
        conn.close()
