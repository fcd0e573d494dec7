"""The FENCE mission type, sans-IO: upload, download, clear and rejections through real MAVLink packing."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot import geo
from uvpilot.mavlink.fence_items import check_fence, circle_item, fence_from_items, polygon_items
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_protocol import MissionClient, MissionServer
from uvpilot.service.mission_store import MissionStore, StoreOwner

VEHICLE = (1, 1)
GCS = (255, 190)
ACCEPTED = mavlink2.MAV_MISSION_ACCEPTED
FENCE = mavlink2.MAV_MISSION_TYPE_FENCE
MISSION = mavlink2.MAV_MISSION_TYPE_MISSION
GLOBAL = mavlink2.MAV_FRAME_GLOBAL_INT
LOCAL = mavlink2.MAV_FRAME_LOCAL_NED
LAT0, LON0 = 31.3, 121.4


def accept_all(item: MissionItem) -> int:
    return ACCEPTED


def flight_plan() -> list[MissionItem]:
    return [MissionItem(i, LOCAL, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 2.0, 0.0, math.nan,
                        round(10.0 * i * 1e4), 0, 0.0) for i in range(3)]


def fence() -> list[MissionItem]:
    """A 4-vertex inclusion square about the origin (global), an exclusion circle, a return point."""
    d = 0.001
    square = polygon_items([(LAT0 - d, LON0 - d), (LAT0 - d, LON0 + d), (LAT0 + d, LON0 + d), (LAT0 + d, LON0 - d)],
                           inclusion=True, frame=GLOBAL, first_seq=0)
    island = circle_item((20.0, 30.0), 8.0, inclusion=False, frame=LOCAL, seq=4)
    ret = MissionItem(5, GLOBAL, mavlink2.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                      round(LAT0 * 1e7), round(LON0 * 1e7), 0.0, FENCE)
    return square + [island, ret]


class Link:
    """Zero-latency link through real MAVLink packing; records every message with its direction."""

    def __init__(self, server: MissionServer) -> None:
        self.server = server
        self.mav = {VEHICLE: mavlink2.MAVLink(None, *VEHICLE), GCS: mavlink2.MAVLink(None, *GCS)}
        self.rx = mavlink2.MAVLink(None, 0, 0)
        self.log: list[tuple[tuple[int, int], object]] = []

    def _carry(self, sender: tuple[int, int], msgs: list) -> list:
        out = []
        for m in msgs:
            mav = self.mav[sender]
            data = m.pack(mav)
            mav.seq = (mav.seq + 1) % 256
            decoded = self.rx.decode(bytearray(data))
            self.log.append((sender, decoded))
            out.append(decoded)
        return out

    def run(self, client: MissionClient, start: list, t_s: float = 0.0) -> MissionClient:
        to_server = self._carry(GCS, start)
        while to_server and not client.done:
            to_client = []
            for m in to_server:
                to_client += self._carry(VEHICLE, self.server.handle(m, t_s, *GCS))
            to_server = []
            for m in to_client:
                to_server += self._carry(GCS, client.handle(m, t_s))
        return client

    def acks(self) -> list:
        return [m for sender, m in self.log if sender == VEHICLE and m.get_type() == "MISSION_ACK"]


def upload(server: MissionServer, items: list[MissionItem], *, use_int: bool = True) -> tuple[int | None, Link]:
    link = Link(server)
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1], use_int=use_int)
    link.run(client, client.start_upload(items, 0.0, FENCE))
    return client.result, link


def test_fence_upload_is_stored_apart_from_the_flight_plan_and_acked_as_fence():
    server = MissionServer(*VEHICLE, accept_all, items=flight_plan())
    result, link = upload(server, fence())
    assert result == ACCEPTED
    assert server.fence_items == tuple(fence()) and server.fence_revision == 1
    assert server.items == tuple(flight_plan()) and server.revision == 1  # only the seed: the mission is untouched
    # every request and the final ack of the transfer name the FENCE type
    vehicle_msgs = [m for sender, m in link.log if sender == VEHICLE]
    assert [m.get_type() for m in vehicle_msgs] == ["MISSION_REQUEST_INT"] * 6 + ["MISSION_ACK"]
    assert all(m.mission_type == FENCE for m in vehicle_msgs)
    kinds = [(e.kind, e.mission_type) for e in server.pop_events()]
    assert kinds == [("seeded", MISSION), ("uploaded", FENCE)]


def test_fence_download_returns_the_fence_and_the_mission_download_the_mission():
    server = MissionServer(*VEHICLE, accept_all, items=flight_plan())
    assert upload(server, fence())[0] == ACCEPTED
    link = Link(server)
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    link.run(client, client.start_download(0.0, FENCE))
    assert client.result == ACCEPTED and client.items == tuple(fence())
    assert all(it.current == 0 for it in client.items)
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    link.run(client, client.start_download(0.0))
    assert client.result == ACCEPTED and [it.command for it in client.items] == [mavlink2.MAV_CMD_NAV_WAYPOINT] * 3


def test_clear_fence_keeps_the_mission_and_clear_all_types_clears_both():
    server = MissionServer(*VEHICLE, accept_all, items=flight_plan())
    assert upload(server, fence())[0] == ACCEPTED
    link = Link(server)
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    link.run(client, client.start_clear(0.0, FENCE))
    assert client.result == ACCEPTED and link.acks()[-1].mission_type == FENCE
    assert server.fence_items == () and server.fence_revision == 2 and len(server.items) == 3
    assert upload(server, fence())[0] == ACCEPTED
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    link.run(client, client.start_clear(0.0, mavlink2.MAV_MISSION_TYPE_ALL))
    assert client.result == ACCEPTED and link.acks()[-1].mission_type == mavlink2.MAV_MISSION_TYPE_ALL
    assert server.fence_items == () and server.items == ()


def test_an_empty_fence_upload_is_a_clear():
    server = MissionServer(*VEHICLE, accept_all)
    assert upload(server, fence())[0] == ACCEPTED
    assert upload(server, [])[0] == ACCEPTED
    assert server.fence_items == ()


def _replace(items: list[MissionItem], seq: int, **kw) -> list[MissionItem]:  # type: ignore[no-untyped-def]
    import dataclasses

    out = list(items)
    out[seq] = dataclasses.replace(out[seq], **kw)
    return out


def _triangle(n_claimed: float = 3.0, frame: int = LOCAL) -> list[MissionItem]:
    items = polygon_items([(0.0, 0.0), (0.0, 50.0), (50.0, 0.0)], inclusion=True, frame=frame, first_seq=0)
    return [_replace(items, i, param1=n_claimed)[i] for i in range(3)]


BAD_FENCES = {
    "two vertices": (polygon_items([(0.0, 0.0), (0.0, 50.0)], inclusion=False, frame=LOCAL, first_seq=0),
                     mavlink2.MAV_MISSION_INVALID_PARAM1),
    "count 4, 3 sent": (_triangle(4.0), mavlink2.MAV_MISSION_INVALID_PARAM1),
    "count not an integer": (_triangle(3.5), mavlink2.MAV_MISSION_INVALID_PARAM1),
    "counts disagree": (_replace(_triangle(3.0), 2, param1=4.0) + [circle_item((0.0, 0.0), 5.0, inclusion=True,
                                                                              frame=LOCAL, seq=3)],
                        mavlink2.MAV_MISSION_INVALID_PARAM1),
    "radius 0": ([circle_item((0.0, 0.0), 0.0, inclusion=True, frame=LOCAL, seq=0)],
                 mavlink2.MAV_MISSION_INVALID_PARAM1),
    "radius < 0": ([circle_item((0.0, 0.0), -5.0, inclusion=False, frame=LOCAL, seq=0)],
                   mavlink2.MAV_MISSION_INVALID_PARAM1),
    "radius NaN": ([circle_item((0.0, 0.0), math.nan, inclusion=True, frame=LOCAL, seq=0)],
                   mavlink2.MAV_MISSION_INVALID_PARAM1),
    "latitude 91": ([circle_item((91.0, 0.0), 50.0, inclusion=True, frame=GLOBAL, seq=0)],
                    mavlink2.MAV_MISSION_INVALID_PARAM5_X),
    "longitude 181": ([circle_item((0.0, 181.0), 50.0, inclusion=True, frame=GLOBAL, seq=0)],
                      mavlink2.MAV_MISSION_INVALID_PARAM6_Y),
    "group 1.5": ([_replace([circle_item((0.0, 0.0), 5.0, inclusion=True, frame=LOCAL, seq=0)], 0, param2=1.5)[0]],
                  mavlink2.MAV_MISSION_INVALID_PARAM2),
    "a waypoint": ([MissionItem(0, LOCAL, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0, 0, 0, 0, 0, 0, 0.0, FENCE)],
                   mavlink2.MAV_MISSION_UNSUPPORTED),
    "body frame": ([circle_item((0.0, 0.0), 5.0, inclusion=True, frame=mavlink2.MAV_FRAME_BODY_FRD, seq=0)],
                   mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    "mixed frames": (_replace(_triangle(3.0), 1, frame=GLOBAL), mavlink2.MAV_MISSION_UNSUPPORTED_FRAME),
    "two return points": ([MissionItem(i, GLOBAL, mavlink2.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 1, 0, 0, 0, 0,
                                       0, 0, 0.0, FENCE) for i in range(2)], mavlink2.MAV_MISSION_INVALID),
    "mission-type items": ([_replace(_triangle(3.0), i, mission_type=MISSION)[i] for i in range(3)],
                           mavlink2.MAV_MISSION_UNSUPPORTED),
}


@pytest.mark.parametrize("name", list(BAD_FENCES))
def test_a_bad_fence_is_refused_with_its_result_and_the_previous_fence_stays(name):
    items, expected = BAD_FENCES[name]
    server = MissionServer(*VEHICLE, accept_all)
    assert upload(server, fence())[0] == ACCEPTED
    result, link = upload(server, items)
    assert result == expected
    ack = link.acks()[-1]
    assert (ack.type, ack.mission_type) == (expected, FENCE)
    assert server.fence_items == tuple(fence()) and server.fence_revision == 1
    assert not server.upload_in_progress


def test_a_float_item_with_a_nan_latitude_is_refused_as_param5():
    server = MissionServer(*VEHICLE, accept_all)
    count = mavlink2.MAVLink_mission_count_message(*VEHICLE, 1, FENCE)
    (req,) = server.handle(count, 0.0, *GCS)
    assert (req.get_type(), req.mission_type) == ("MISSION_REQUEST_INT", FENCE)
    bad = mavlink2.MAVLink_mission_item_message(*VEHICLE, 0, mavlink2.MAV_FRAME_GLOBAL,
                                                mavlink2.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0, 1, 50.0, 0, 0, 0,
                                                math.nan, LON0, 0.0, FENCE)
    (ack,) = server.handle(bad, 0.0, *GCS)
    assert (ack.type, ack.mission_type) == (mavlink2.MAV_MISSION_INVALID_PARAM5_X, FENCE)
    assert server.fence_items == ()


def test_rally_points_are_still_unsupported():
    server = MissionServer(*VEHICLE, accept_all)
    (ack,) = server.handle(mavlink2.MAVLink_mission_count_message(*VEHICLE, 2, mavlink2.MAV_MISSION_TYPE_RALLY),
                           0.0, *GCS)
    assert (ack.type, ack.mission_type) == (mavlink2.MAV_MISSION_UNSUPPORTED, mavlink2.MAV_MISSION_TYPE_RALLY)


def test_fence_items_become_zones_with_the_local_geometry():
    f = fence_from_items(fence(), (LAT0, LON0))
    assert len(f.zones) == 2  # the return point is no zone
    square, island = f.zones
    r_m, r_n = geo.radii_of_curvature(LAT0)
    half_n = r_m * math.radians(0.001)  # about 110.9 m at 31.3 deg
    half_e = r_n * math.cos(math.radians(LAT0)) * math.radians(0.001)  # about 95.2 m
    assert np.allclose(np.abs(square.vertices_ne), [[half_n, half_e]] * 4, atol=0.02)  # 1e-7 deg is 1.1 cm
    assert square.inclusion and not island.inclusion
    assert (island.north_m, island.east_m, island.radius_m) == (20.0, 30.0, 8.0)
    # at the origin: min(distance to the square's nearer (east) side, 36.06 - 8 off the island)
    assert f.signed_clearance_m(np.array([0.0, 0.0])) == pytest.approx(min(half_e, math.hypot(20, 30) - 8), abs=0.02)
    assert f.signed_clearance_m(np.array([20.0, 27.0])) == pytest.approx(-5.0, abs=1e-9)  # 3 m from the centre
    with pytest.raises(ValueError, match="origin"):
        fence_from_items(fence(), None)
    local_only = fence_from_items(_triangle(), None)
    assert local_only.signed_clearance_m(np.array([10.0, 10.0])) == pytest.approx(10.0)


def test_the_fence_survives_the_mission_store_and_seeds_a_server(tmp_path):
    store = MissionStore(tmp_path, StoreOwner("usv", 1, home_item=False))  # flight_plan() has no home item
    store.save(tuple(flight_plan()), 1, tuple(fence()))
    got = store.load()
    assert got is not None and got.fence == tuple(fence()) and got.items == tuple(flight_plan())
    server = MissionServer(*VEHICLE, accept_all)
    server.seed_fence(got.fence)
    assert server.fence_items == tuple(fence()) and server.revision == 0
    with pytest.raises(ValueError, match="invalid fence"):
        server.seed_fence(_triangle(4.0))
    assert server.fence_items == tuple(fence())
    store.save(tuple(flight_plan()), 0)  # a mission without a fence
    assert store.load().fence == ()  # type: ignore[union-attr]


def test_check_fence_accepts_the_example_and_refuses_a_short_polygon():
    assert check_fence(fence()) == (ACCEPTED, "")
    result, why = check_fence(fence()[:3])
    assert result == mavlink2.MAV_MISSION_INVALID_PARAM1 and "polygon of 4 has 3" in why
