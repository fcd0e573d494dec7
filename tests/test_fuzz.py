"""The fuzz generator: deterministic by seed, and every kind's bytes are what it claims to be."""

from __future__ import annotations

import math
import random
from itertools import islice

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.fuzz import (
    KINDS,
    UNKNOWN_MSG_IDS,
    FuzzGenerator,
    flip_bits,
    flood_packets,
    fuzz_stream,
    truncate,
    unknown_id_frame,
    zero_length_frame,
)
from uvpilot.mavlink.transport import EndpointStats, FrameParser

N = 3000  # about 300 packets of each class at the default weights


def _decode(data: bytes) -> mavlink2.MAVLink_message:
    """pymavlink's own check (CRC with CRC_EXTRA, length); raises MAVError on a bad frame."""
    return mavlink2.MAVLink(None, 250, 1).decode(bytearray(data))


def _ours(data: bytes) -> tuple[list[mavlink2.MAVLink_message], EndpointStats]:
    stats = EndpointStats()
    return FrameParser(mavlink2.MAVLink(None, 1, 1), stats).feed_datagram(data), stats


def _bit_distance(a: bytes, b: bytes) -> int:
    return sum(bin(x ^ y).count("1") for x, y in zip(a, b))


def _packets(seed: int = 11) -> list[tuple[str, bytes, bytes]]:
    g = FuzzGenerator(seed)
    out = []
    for _ in range(N):
        p = g.packet()
        out.append((p.kind, p.data, g.last_source))
    return out


def test_same_seed_same_stream_other_seed_other_stream() -> None:
    a = list(islice(fuzz_stream(5), 500))
    assert a == list(islice(fuzz_stream(5), 500))
    assert a != list(islice(fuzz_stream(6), 500))


def test_every_kind_class_occurs() -> None:
    seen = {kind.split(".")[0] for kind, _, _ in _packets()}
    assert seen == set(KINDS)


def test_bitflip_differs_in_1_to_3_bits_and_fails_the_crc() -> None:
    flips = [(d, src) for k, d, src in _packets() if k.startswith("bitflip.")]
    assert len(flips) > 100
    for data, src in flips:
        assert len(data) == len(src) and 1 <= _bit_distance(data, src) <= 3
        assert data[:mavlink2.HEADER_LEN_V2] == src[:mavlink2.HEADER_LEN_V2]  # framing intact: only the CRC fails
        _decode(src)  # the source frame was valid
        with pytest.raises(mavlink2.MAVError, match="CRC"):
            _decode(data)
        msgs, stats = _ours(data)
        assert msgs == [] and stats.rx_bad == 1


def test_truncated_is_a_strict_prefix_of_a_valid_frame_and_never_decodes() -> None:
    cut = [(d, src) for k, d, src in _packets() if k.startswith("truncated.")]
    assert len(cut) > 100
    for data, src in cut:
        assert 1 <= len(data) < len(src) and src.startswith(data)
        _decode(src)
        msgs, stats = _ours(data)
        assert msgs == [] and stats.rx_bad == 1  # one truncated tail, counted once


def test_absurd_frames_are_crc_valid_addressed_to_the_vehicle_and_absurd() -> None:
    absurd = [(k.split(".", 1)[1], d) for k, d, _ in _packets() if k.startswith("absurd.")]
    assert len(absurd) > 500
    variants = set()
    for variant, data in absurd:
        variants.add(variant)
        msg = _decode(data)
        assert (msg.target_system, getattr(msg, "target_component", 1)) == (1, 1)
        assert (msg.get_srcSystem(), msg.get_srcComponent()) == (66, mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        params = [getattr(msg, f"param{i}", 0.0) for i in range(1, 8)]
        if variant == "command_nonfinite":
            assert all(not math.isfinite(p) for p in params)
        elif variant == "command_huge":
            assert all(abs(p) >= 9.9e37 for p in params)  # 1e38 after float32 rounding
        elif variant == "set_mode":
            assert msg.custom_mode not in (4, 10)  # never a mode the vehicle flies
        elif variant == "mission_count_65535":
            assert msg.count == 65535
        elif variant == "mission_count_0_other_type":
            assert msg.count == 0 and msg.mission_type != mavlink2.MAV_MISSION_TYPE_MISSION
        elif variant == "mission_count_small":
            assert 1 <= msg.count <= 3
        elif variant == "item_seq_out_of_range":
            assert msg.seq >= 10_000
        elif variant == "item_nan":
            assert not math.isfinite(msg.param1) and math.isnan(msg.z)
        elif variant == "item_huge_coordinates":
            assert abs(msg.x) > 900_000_000 or abs(msg.y) > 1_800_000_000  # beyond 90 / 180 deg
        elif variant == "item_unknown_frame":
            assert msg.frame not in mavlink2.enums["MAV_FRAME"] or msg.frame >= 99
        elif variant == "mission_request_unknown":
            assert msg.seq >= 10_001
        elif variant == "request_unknown_message":
            assert msg.command == mavlink2.MAV_CMD_REQUEST_MESSAGE and int(msg.param1) not in mavlink2.mavlink_map
        elif variant == "message_interval_bad":
            assert not math.isfinite(msg.param2) or (msg.param2 < 0 and msg.param2 != -1)
        else:
            pytest.fail(f"unexpected variant {variant}")
    assert len(variants) == 13


def test_wrong_target_frames_are_valid_and_addressed_elsewhere() -> None:
    wrong = [d for k, d, _ in _packets() if k.startswith("wrong_target.")]
    assert len(wrong) > 100
    for data in wrong:
        msg = _decode(data)
        ts, tc = msg.target_system, getattr(msg, "target_component", None)
        assert ts != 1 or tc not in (0, 1)


def test_zero_length_frames_have_an_empty_payload_and_a_valid_crc() -> None:
    zero = [(k.split(".")[1], d) for k, d, _ in _packets() if k.startswith("zero_length.")]
    assert len(zero) > 50
    for name, data in zero:
        assert data[1] == 0 and len(data) == mavlink2.HEADER_LEN_V2 + 2  # 10 header + 0 payload + 2 CRC
        msg = _decode(data)
        assert msg.get_type() == name
        assert all(getattr(msg, f) in (0, 0.0, b"", "") for f in msg.get_fieldnames())  # read as all zeros


def test_zero_length_heartbeat_by_hand() -> None:
    f = zero_length_frame(mavlink2.MAVLINK_MSG_ID_HEARTBEAT, 7, 3, 4)
    assert f[:10] == bytes([0xFD, 0, 0, 0, 7, 3, 4, 0, 0, 0])
    assert _decode(f).type == 0
    bad = f[:-1] + bytes([f[-1] ^ 1])
    with pytest.raises(mavlink2.MAVError):
        _decode(bad)


def test_mavlink1_frames_decode_as_version_1() -> None:
    v1 = [d for k, d, _ in _packets() if k.startswith("mavlink1.")]
    assert len(v1) > 50
    for data in v1:
        assert data[0] == mavlink2.PROTOCOL_MARKER_V1
        msg = _decode(data)
        if msg.get_type() == "MISSION_COUNT":
            assert msg.count != 0  # MAVLink 1 has no mission_type: a count of 0 would clear the flight plan


def test_unknown_id_frames_are_counted_unknown_by_our_parser() -> None:
    unk = [d for k, d, _ in _packets() if k == "unknown_id"]
    assert len(unk) > 50
    for data in unk:
        msg_id = data[7] | data[8] << 8 | data[9] << 16
        assert msg_id in UNKNOWN_MSG_IDS and msg_id not in mavlink2.mavlink_map
        assert len(data) == mavlink2.HEADER_LEN_V2 + data[1] + 2
        msgs, stats = _ours(data)
        assert msgs == [] and stats.rx_unknown == 1


def test_random_and_benign() -> None:
    pk = _packets()
    rnd = [d for k, d, _ in pk if k == "random"]
    assert len(rnd) > 100 and all(1 <= len(d) <= 280 for d in rnd)
    assert sum(len(_ours(d)[0]) for d in rnd) == 0  # random bytes never pass a 16-bit CRC and a length check here
    benign = [(k.split(".")[1], d) for k, d, _ in pk if k.startswith("benign.")]
    assert len(benign) > 100
    for name, data in benign:
        assert _decode(data).get_type() == name


def test_flood_packets_are_valid_mavlink2_telemetry_from_other_systems() -> None:
    flood = flood_packets(3, 2000)
    assert flood == flood_packets(3, 2000)
    names = {p.kind for p in flood}
    assert names == {"HEARTBEAT", "ATTITUDE", "GLOBAL_POSITION_INT", "RADIO_STATUS", "PARAM_VALUE"}
    for p in flood[:500]:
        assert p.data[0] == mavlink2.PROTOCOL_MARKER_V2
        msg = _decode(p.data)
        assert msg.get_type() == p.kind and msg.get_srcSystem() in (2, 3, 42, 200)


def test_helpers_refuse_what_they_cannot_do() -> None:
    r = random.Random(0)
    with pytest.raises(ValueError):
        truncate(b"\xfd", r)
    with pytest.raises(ValueError):
        flip_bits(bytes(10), r)  # nothing after a 10-byte header
    with pytest.raises(ValueError):
        unknown_id_frame(mavlink2.MAVLINK_MSG_ID_HEARTBEAT, b"x", 0, 1, 1, 0)
    with pytest.raises(ValueError):
        FuzzGenerator(1, weights={"nonsense": 1.0})
    with pytest.raises(ValueError):
        FuzzGenerator(1, weights={"random": 0.0})
    only = FuzzGenerator(2, weights={"bitflip": 1.0})
    assert {p.kind.split(".")[0] for p in islice(only, 50)} == {"bitflip"}
