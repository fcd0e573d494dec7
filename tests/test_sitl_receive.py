"""The SITL's receive without waiting (what its world loop calls after select() said a link is ready):
every datagram that has come is read, over a real 127.0.0.1 socket.

pymavlink's ``recv_match(blocking=True, timeout=0)`` returns None unread whenever the clock moved
between two of its reads of ``time.time()``; the loop then found the descriptor ready again and spun
until two reads agreed. ``SitlPeer.recv(0.0)`` reads what is there instead.
"""

from __future__ import annotations

import select

from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.mission import Home
from uvpilot.models.current import CurrentParams
from conftest import free_udp_ports
from uvpilot.sitl.mavlink_peer import SitlPeer
from uvpilot.vehicles.usv.plant import SimulatedUsv
from uvpilot.vehicles.usv.schema import SimSpec, SimStart


def test_recv_without_waiting_reads_every_datagram_that_has_come() -> None:
    (port,) = free_udp_ports(1)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=1, source_component=1,
                                      dialect="common")
    gcs = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                     dialect="common")
    try:
        sim = SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None, duration_s=10.0,
                      seed=1, faults=())
        peer = SitlPeer(conn, SimulatedUsv(load_vessel("thesis-3.1"), sim), Home(0.0, 0.0), lockstep=True)
        n = 200
        for k in range(n):
            gcs.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, k, 0)
        # loopback queues each datagram at the receiver as its sendto returns; this waits for the first only
        assert select.select([conn.fd], [], [], 5.0)[0] == [conn.fd]
        got = []
        while (m := peer.recv(0.0)) is not None:
            got.append(m)
        # each in order, none left behind: the custom_mode carries the datagram's number
        assert [m.custom_mode for m in got if m.get_type() == "HEARTBEAT"] == list(range(n))
        assert peer.recv(0.0) is None and peer.stats.rx_bad == 0
    finally:
        gcs.close()
        conn.close()
