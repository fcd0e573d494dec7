"""Mission protocol state machines wired together in memory, through real MAVLink packing."""

from __future__ import annotations

import dataclasses

import math
from collections import Counter

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_protocol import MissionClient, MissionProtocolParams, MissionServer

VEHICLE = (1, 1)
GCS = (255, 190)
ACCEPTED = mavlink2.MAV_MISSION_ACCEPTED
DT_S = 0.01


def wp(seq: int, north_m: float, east_m: float, current: int = 0) -> MissionItem:
    return MissionItem(seq, mavlink2.MAV_FRAME_LOCAL_NED, mavlink2.MAV_CMD_NAV_WAYPOINT, current, 1,
                       0.0, 2.0, 0.0, math.nan, round(north_m * 1e4), round(east_m * 1e4), 0.0)


def mission(n: int = 5) -> list[MissionItem]:
    speed = MissionItem(0, mavlink2.MAV_FRAME_MISSION, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 1, 1,
                        1.0, 1.5, -1.0, 0.0, 0, 0, 0.0)
    return [speed] + [wp(i, 10.0 * i, -7.25 * i) for i in range(1, n)]


def accept_all(item: MissionItem) -> int:
    return ACCEPTED


class Wire:
    """Both directions of a link: pack with the sender's ids, decode, optionally drop every n-th."""

    def __init__(self, drop_every: int = 0) -> None:
        self.drop_every = drop_every
        self._mav = {VEHICLE: mavlink2.MAVLink(None, *VEHICLE), GCS: mavlink2.MAVLink(None, *GCS)}
        self._rx = mavlink2.MAVLink(None, 0, 0)
        self._sent = Counter()
        self.log: list[tuple[float, tuple[int, int], str]] = []
        self.dropped = 0

    def carry(self, sender: tuple[int, int], msgs: list, t_s: float) -> list:
        out = []
        for m in msgs:
            mav = self._mav[sender]
            data = m.pack(mav)
            mav.seq = (mav.seq + 1) % 256
            self._sent[sender] += 1
            self.log.append((t_s, sender, m.get_type()))
            if self.drop_every and self._sent[sender] % self.drop_every == 0:
                self.dropped += 1
                continue
            out.append(self._rx.decode(bytearray(data)))
        return out


def run(server: MissionServer, client: MissionClient, start: list, wire: Wire | None = None,
        t0_s: float = 0.0, t_end_s: float = 60.0) -> Wire:
    """Exchange messages with zero latency; time advances in DT_S steps with polls in between."""
    wire = wire or Wire()
    t = t0_s
    to_server = wire.carry(GCS, start, t)
    while True:
        while to_server:
            to_client = []
            for m in to_server:
                to_client += wire.carry(VEHICLE, server.handle(m, t, m.get_srcSystem(), m.get_srcComponent()), t)
            to_server = []
            for m in to_client:
                to_server += wire.carry(GCS, client.handle(m, t), t)
        if client.done or t > t_end_s:
            return wire
        t = round(t + DT_S, 6)
        to_server = wire.carry(GCS, client.poll(t), t)
        to_client = wire.carry(VEHICLE, server.poll(t), t)
        for m in to_client:
            to_server += wire.carry(GCS, client.handle(m, t), t)


def new_pair(**server_kw: object) -> tuple[MissionServer, MissionClient]:
    server = MissionServer(*VEHICLE, server_kw.pop("accept_item", accept_all), **server_kw)
    return server, MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])


def download(server: MissionServer, **client_kw: object) -> tuple[MissionClient, Wire]:
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1], **client_kw)
    wire = run(server, client, client.start_download(0.0))
    return client, wire


# ----------------------------------------------------------------- round trip
def test_upload_then_download_round_trip_is_equal() -> None:
    items = mission(5)
    server, client = new_pair()
    wire = run(server, client, client.start_upload(items, 0.0))
    assert client.done and client.result == ACCEPTED
    assert server.items == tuple(items)
    assert server.revision == 1 and server.accepted_uploads == 1
    # lossless upload of N items: COUNT, N x (REQUEST_INT, ITEM_INT), ACK = 2N + 2 messages
    assert len(wire.log) == 2 * 5 + 2
    assert [e.kind for e in server.pop_events()] == ["uploaded"]
    got, wire = download(server)
    assert got.result == ACCEPTED and got.items == tuple(items)
    # REQUEST_LIST, COUNT, N x (REQUEST_INT, ITEM_INT), final ACK from the GCS
    assert [k for _, _, k in wire.log][:2] == ["MISSION_REQUEST_LIST", "MISSION_COUNT"]
    assert wire.log[-1][1:] == (GCS, "MISSION_ACK") and len(wire.log) == 2 * 5 + 3


@pytest.mark.parametrize("drop_every", [3, 2])
def test_upload_and_download_survive_dropping_every_nth_message(drop_every: int) -> None:
    items = mission(8)
    server, client = new_pair()
    wire = Wire(drop_every=drop_every)
    run(server, client, client.start_upload(items, 0.0), wire)
    assert client.result == ACCEPTED and server.items == tuple(items)
    assert wire.dropped > 0
    kinds = Counter(k for _, _, k in wire.log)
    assert kinds["MISSION_REQUEST_INT"] > 8  # some requests had to be repeated
    got = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    run(server, got, got.start_download(0.0), Wire(drop_every=drop_every))
    assert got.result == ACCEPTED and got.items == tuple(items)


def test_lost_final_ack_is_recovered_by_resending_last_item() -> None:
    items = mission(3)
    server, client = new_pair()
    wire = Wire()
    orig = wire.carry
    acks_dropped = []

    def drop_first_ack(sender, msgs, t_s):
        kept = []
        for m in msgs:
            if m.get_type() == "MISSION_ACK" and not acks_dropped:
                acks_dropped.append(t_s)
                continue
            kept.append(m)
        return orig(sender, kept, t_s)

    wire.carry = drop_first_ack  # type: ignore[method-assign]
    run(server, client, client.start_upload(items, 0.0), wire)
    assert acks_dropped == [0.0]
    assert client.result == ACCEPTED and server.items == tuple(items)
    # the GCS waited timeout_s = 1.5 s for the ACK, resent item 2, and the vehicle re-acked it
    last_item_times = [t for t, s, k in wire.log if s == GCS and k == "MISSION_ITEM_INT"]
    assert last_item_times[-1] == pytest.approx(1.5)
    assert server.revision == 1  # the re-ack did not install the mission again


# ----------------------------------------------------------------- rejection and timeouts
def test_rejected_item_keeps_previous_mission() -> None:
    previous = mission(3)
    loiter = MissionItem(2, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_LOITER_UNLIM, 0, 1,
                         0.0, 0.0, 0.0, 0.0, 313000000, 1214000000, 0.0)

    def no_loiter(item: MissionItem) -> int:
        return mavlink2.MAV_MISSION_UNSUPPORTED if item.command == mavlink2.MAV_CMD_NAV_LOITER_UNLIM else ACCEPTED

    server, client = new_pair(accept_item=no_loiter, items=previous)
    assert server.revision == 1
    server.pop_events()
    new = mission(2) + [loiter, wp(3, 1.0, 1.0)]
    wire = run(server, client, client.start_upload(new, 0.0))
    assert client.result == mavlink2.MAV_MISSION_UNSUPPORTED
    assert server.items == tuple(previous) and server.revision == 1
    (event,) = server.pop_events()
    assert (event.kind, event.result) == ("upload_failed", mavlink2.MAV_MISSION_UNSUPPORTED)
    # items 0 and 1 were requested and accepted, item 2 refused: no request for item 3
    assert wire.log[-1][1:] == (VEHICLE, "MISSION_ACK")
    assert Counter(k for _, _, k in wire.log)["MISSION_REQUEST_INT"] == 3


def test_vehicle_cancels_after_retries_without_items() -> None:
    params = MissionProtocolParams()
    server = MissionServer(*VEHICLE, accept_all, params, items=mission(2))
    count = mavlink2.MAVLink_mission_count_message(1, 1, 3, 0)
    out = server.handle(count, 0.0, *GCS)
    assert [m.get_type() for m in out] == ["MISSION_REQUEST_INT"] and out[0].seq == 0
    sent: list[tuple[float, str, int]] = []
    t = 0.0
    while t < 3.0:
        t = round(t + DT_S, 6)
        for m in server.poll(t):
            sent.append((t, m.get_type(), getattr(m, "seq", getattr(m, "type", -1))))
    # recommended values: item timeout 0.25 s, 5 retries -> re-requests at 0.25 .. 1.25 s, cancel at 1.5 s
    assert sent == [(0.25 * k, "MISSION_REQUEST_INT", 0) for k in range(1, 6)] + [
        (1.5, "MISSION_ACK", mavlink2.MAV_MISSION_OPERATION_CANCELLED)]
    assert server.items == tuple(mission(2)) and not server.upload_in_progress


def test_client_retries_count_then_cancels_when_vehicle_is_silent() -> None:
    client = MissionClient(*VEHICLE)
    first = client.start_upload(mission(3), 0.0)
    assert [m.get_type() for m in first] == ["MISSION_COUNT"]
    sent = []
    t = 0.0
    while not client.done:
        t = round(t + DT_S, 6)
        sent += [(t, m.get_type()) for m in client.poll(t)]
    # timeout 1.5 s, 5 retries: MISSION_COUNT again at 1.5, 3.0, 4.5, 6.0, 7.5 s, cancel at 9.0 s
    assert sent == [(1.5 * k, "MISSION_COUNT") for k in range(1, 6)] + [(9.0, "MISSION_ACK")]
    assert client.result == mavlink2.MAV_MISSION_OPERATION_CANCELLED


def test_retried_count_is_answered_with_the_same_request() -> None:
    server = MissionServer(*VEHICLE, accept_all)
    count = mavlink2.MAVLink_mission_count_message(1, 1, 3, 0)
    a = server.handle(count, 0.0, *GCS)
    b = server.handle(count, 0.1, *GCS)
    assert [(m.get_type(), m.seq) for m in a + b] == [("MISSION_REQUEST_INT", 0)] * 2


def test_out_of_sequence_item_rerequested_and_duplicate_ignored() -> None:
    server = MissionServer(*VEHICLE, accept_all)
    items = mission(4)
    server.handle(mavlink2.MAVLink_mission_count_message(1, 1, 4, 0), 0.0, *GCS)
    (req1,) = server.handle(items[0].to_msg(1, 1), 0.01, *GCS)
    assert req1.seq == 1
    (again,) = server.handle(items[2].to_msg(1, 1), 0.02, *GCS)  # skipped item 1
    assert (again.get_type(), again.seq) == ("MISSION_REQUEST_INT", 1)
    assert server.handle(items[0].to_msg(1, 1), 0.03, *GCS) == []  # duplicate
    for i in (1, 2):
        (req,) = server.handle(items[i].to_msg(1, 1), 0.04, *GCS)
        assert req.seq == i + 1
    (ack,) = server.handle(items[3].to_msg(1, 1), 0.05, *GCS)
    assert (ack.get_type(), ack.type) == ("MISSION_ACK", ACCEPTED)
    assert server.items == tuple(items)


def test_second_gcs_is_denied_while_an_upload_runs() -> None:
    server = MissionServer(*VEHICLE, accept_all)
    server.handle(mavlink2.MAVLink_mission_count_message(1, 1, 3, 0), 0.0, *GCS)
    (ack,) = server.handle(mavlink2.MAVLink_mission_count_message(1, 1, 2, 0), 0.1, 254, 190)
    assert (ack.type, ack.target_system) == (mavlink2.MAV_MISSION_DENIED, 254)
    assert server.upload_in_progress


def test_count_above_limit_is_no_space_and_zero_count_clears() -> None:
    server = MissionServer(*VEHICLE, accept_all, MissionProtocolParams(max_items=4), items=mission(3))
    (ack,) = server.handle(mavlink2.MAVLink_mission_count_message(1, 1, 5, 0), 0.0, *GCS)
    assert ack.type == mavlink2.MAV_MISSION_NO_SPACE and len(server.items) == 3
    (ack,) = server.handle(mavlink2.MAVLink_mission_count_message(1, 1, 0, 0), 0.0, *GCS)
    assert ack.type == ACCEPTED and server.items == () and server.revision == 2


# ----------------------------------------------------------------- deprecated messages
def test_deprecated_float_upload_path() -> None:
    # float32 holds 12.5 m, 31.25 deg and 121.5 deg exactly; 31.3 deg becomes 31.299999237060547
    items = [
        MissionItem(0, mavlink2.MAV_FRAME_LOCAL_NED, mavlink2.MAV_CMD_NAV_WAYPOINT, 1, 1,
                    0.0, 0.0, 0.0, 0.0, 125000, -37500, 0.0),
        MissionItem(1, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1,
                    0.0, 0.0, 0.0, 0.0, 312500000, 1215000000, 0.0),
        MissionItem(2, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1,
                    0.0, 0.0, 0.0, 0.0, 313000000, 1215000000, 0.0),
    ]
    server = MissionServer(*VEHICLE, accept_all)
    legacy = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1], use_int=False)
    wire = run(server, legacy, legacy.start_upload(items, 0.0))
    assert legacy.result == ACCEPTED
    kinds = [k for _, _, k in wire.log]
    assert "MISSION_ITEM_INT" not in kinds and kinds.count("MISSION_ITEM") == 3
    # the first request is MISSION_REQUEST_INT; after a float item the vehicle mirrors the GCS
    assert kinds[1] == "MISSION_REQUEST_INT" and kinds.count("MISSION_REQUEST") == 2
    assert server.items[:2] == tuple(items[:2])
    # round(float32(31.3) * 1e7) = round(312999992.37) = 312999992
    assert server.items[2].x == 312999992 and server.items[2].frame == mavlink2.MAV_FRAME_GLOBAL_INT


@pytest.mark.parametrize("float_replies, reply_type", [(False, "MISSION_ITEM_INT"), (True, "MISSION_ITEM")])
def test_deprecated_request_download(float_replies: bool, reply_type: str) -> None:
    items = mission(3)
    server = MissionServer(*VEHICLE, accept_all, items=items, float_item_replies=float_replies)
    client, wire = download(server, use_int=False)
    kinds = [k for _, _, k in wire.log]
    assert kinds.count("MISSION_REQUEST") == 3 and kinds.count(reply_type) == 3
    assert client.result == ACCEPTED and client.items == tuple(items)  # these items survive float32


# ----------------------------------------------------------------- addressing, types, clear, current
@pytest.mark.parametrize("target, answered", [((1, 1), True), ((0, 0), True), ((1, 0), True),
                                               ((2, 1), False), ((1, 5), False), ((0, 7), False)])
def test_messages_for_another_target_are_ignored(target: tuple[int, int], answered: bool) -> None:
    server = MissionServer(*VEHICLE, accept_all, items=mission(2))
    msgs = [mavlink2.MAVLink_mission_count_message(*target, 3, 0),
            mavlink2.MAVLink_mission_request_list_message(*target, 0),
            mavlink2.MAVLink_mission_clear_all_message(*target, 0),
            mavlink2.MAVLink_mission_set_current_message(*target, 1)]
    for m in msgs:
        server2 = MissionServer(*VEHICLE, accept_all, items=mission(2))
        assert bool(server2.handle(m, 0.0, *GCS)) is answered
    assert server.items == tuple(mission(2))


@pytest.mark.parametrize("mission_type", [mavlink2.MAV_MISSION_TYPE_RALLY, 7])
def test_rally_and_unknown_types_are_unsupported(mission_type: int) -> None:  # FENCE: tests/test_fence_protocol.py
    server = MissionServer(*VEHICLE, accept_all)
    for m in (mavlink2.MAVLink_mission_count_message(1, 1, 3, mission_type),
              mavlink2.MAVLink_mission_request_list_message(1, 1, mission_type),
              mavlink2.MAVLink_mission_clear_all_message(1, 1, mission_type)):
        (ack,) = server.handle(m, 0.0, *GCS)
        assert (ack.type, ack.mission_type) == (mavlink2.MAV_MISSION_UNSUPPORTED, mission_type)
    assert not server.upload_in_progress and server.revision == 0


def test_clear() -> None:
    server = MissionServer(*VEHICLE, accept_all, items=mission(4))
    server.pop_events()
    client = MissionClient(*VEHICLE, system_id=GCS[0], component_id=GCS[1])
    run(server, client, client.start_clear(0.0))
    assert client.result == ACCEPTED and server.items == () and server.revision == 2
    assert [e.kind for e in server.pop_events()] == ["cleared"]
    got, _ = download(server)
    assert got.result == ACCEPTED and got.items == ()


def test_set_current() -> None:
    items = mission(4)
    server = MissionServer(*VEHICLE, accept_all, items=items)
    (cur,) = server.handle(mavlink2.MAVLink_mission_set_current_message(1, 1, 2), 0.0, *GCS)
    assert (cur.get_type(), cur.seq, cur.total) == ("MISSION_CURRENT", 2, 4)
    assert server.current_seq == 2
    (txt,) = server.handle(mavlink2.MAVLink_mission_set_current_message(1, 1, 4), 0.0, *GCS)
    assert txt.get_type() == "STATUSTEXT" and txt.severity == mavlink2.MAV_SEVERITY_WARNING
    assert server.current_seq == 2
    got, _ = download(server)
    assert [it.current for it in got.items] == [0, 0, 1, 0]  # the current flag follows set_current
    assert server.set_current(0) and not server.set_current(-1)


def test_with_a_home_item_the_server_keeps_it_as_uploaded_and_leaves_it_out_of_the_total() -> None:
    items = mission(4)  # read as item 0 the home and items 1..3 the mission
    server = MissionServer(*VEHICLE, accept_all, items=items, home_item=True)
    (cur,) = server.handle(mavlink2.MAVLink_mission_set_current_message(1, 1, 3), 0.0, *GCS)
    assert (cur.seq, cur.total) == (3, 3)  # the last item's seq is the total
    got, _ = download(server)
    assert [dataclasses.replace(it, current=0) for it in got.items] == \
        [dataclasses.replace(it, current=0) for it in items]  # item 0 too, exactly


def test_seed_validates_numbering() -> None:
    server = MissionServer(*VEHICLE, accept_all)
    bad = mission(3)
    bad[2] = wp(5, 1.0, 1.0)
    with pytest.raises(ValueError, match="seq 5"):
        server.seed(bad)
    server.seed(mission(3), current_seq=1)
    assert server.current_seq == 1 and server.revision == 1


def test_a_refused_item_is_named_in_a_statustext_before_the_ack() -> None:
    """A ground station learns which item was refused and why, not only the MAV_MISSION_RESULT."""
    from uvpilot.mavlink.statustext import StatusTextReader

    takeoff = MissionItem(1, mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, mavlink2.MAV_CMD_NAV_TAKEOFF, 0, 1,
                          0.0, 0.0, 0.0, math.nan, 313000000, 1214000000, 10.0)

    def no_takeoff(item: MissionItem) -> int:
        return mavlink2.MAV_MISSION_UNSUPPORTED if item.command == mavlink2.MAV_CMD_NAV_TAKEOFF else ACCEPTED

    server, client = new_pair(accept_item=no_takeoff)
    texts: list[str] = []
    reader = StatusTextReader()
    wire = Wire()
    original = client.handle

    def handle(m, t):  # noqa: ANN001, ANN202 - what a ground station shows while the upload runs
        if m.get_type() == "STATUSTEXT" and (text := reader.feed(m)) is not None:
            texts.append(text)
        return original(m, t)

    client.handle = handle  # type: ignore[method-assign]
    run(server, client, client.start_upload(mission(1) + [takeoff], 0.0), wire)
    assert client.result == mavlink2.MAV_MISSION_UNSUPPORTED
    assert texts == ["mission item 1 refused: NAV_TAKEOFF (22) in frame GLOBAL_RELATIVE_ALT_INT (6): "
                     "MAV_MISSION_UNSUPPORTED"]
    kinds = [k for _, sender, k in wire.log if sender == VEHICLE]
    assert kinds[-3:] == ["STATUSTEXT", "STATUSTEXT", "MISSION_ACK"]  # 98 bytes: two chunks, then the ACK
