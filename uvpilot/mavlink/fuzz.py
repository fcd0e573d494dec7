"""Seeded generators of hostile and flood MAVLink traffic for a vehicle's ground-station port.

Pure: no sockets, no clock; one :class:`random.Random` seeded by the caller, so a
seed always gives the same byte stream. Each packet comes as a
:class:`FuzzPacket` ``(kind, data)``; ``kind`` is ``"<class>"`` or
``"<class>.<variant>"`` with the classes of :data:`KINDS`:

``random``
    1..280 random bytes (sometimes starting with a start-of-frame byte).
``truncated``
    A valid MAVLink 2 frame cut after a random byte: a strict prefix.
``bitflip``
    A valid MAVLink 2 frame with 1..3 bits flipped in its payload or CRC, so the
    CRC no longer matches (CRC-16/MCRF4XX detects every error of up to 3 bits
    in frames this short).
``absurd``
    CRC-valid frames addressed to the vehicle whose values it must refuse:
    NaN/inf/huge COMMAND_LONG parameters, SET_MODE with modes that do not exist,
    MISSION_COUNT 65535 (above any vehicle's capacity), MISSION_COUNT 0 of a mission
    type the vehicle does not keep, small MISSION_COUNTs that open an upload the
    fuzzer never completes, MISSION_ITEM_INTs with a seq out of range, NaN
    parameters or coordinates beyond +-90/+-180 deg, MISSION_REQUESTs for items that
    do not exist, REQUEST_MESSAGE of message ids that do not exist,
    SET_MESSAGE_INTERVAL with negative (other than -1) or non-finite intervals.
``zero_length``
    MAVLink 2 frames with an empty payload and a valid CRC (MAVLink 2 reads them
    as all fields zero) of messages whose all-zero form asks nothing harmful.
``wrong_target``
    Valid, disruptive commands (disarm, HOLD, clear the mission, an empty upload)
    addressed to another system or component: the vehicle must ignore them.
``mavlink1``
    MAVLink 1 frames of benign and absurd messages.
``unknown_id``
    MAVLink 2 frames with a message id the common dialect does not define; their
    CRC cannot be checked without the id's CRC_EXTRA.
``benign``
    Telemetry-like traffic from other systems and a GCS heartbeat.

Values that are *legal* but disruptive when addressed to the vehicle (disarm,
HOLD, MISSION_CLEAR_ALL, MISSION_COUNT 0 of the flight plan, which is a clear) are
sent only with a wrong target: without MAVLink signing anyone who can reach the
port may legally give them, which is not what a fuzzer tests.

:func:`flood_packets` makes the telemetry-like flood (HEARTBEAT from other systems,
ATTITUDE, GLOBAL_POSITION_INT, RADIO_STATUS, PARAM_VALUE), all valid MAVLink 2.
"""

from __future__ import annotations

import math
import random
import struct
from collections.abc import Iterator, Mapping
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink2

__all__ = [
    "KINDS",
    "FuzzPacket",
    "FuzzGenerator",
    "fuzz_stream",
    "flood_packets",
    "flip_bits",
    "truncate",
    "zero_length_frame",
    "unknown_id_frame",
    "UNKNOWN_MSG_IDS",
]

KINDS: tuple[str, ...] = ("random", "truncated", "bitflip", "absurd", "zero_length", "wrong_target",
                          "mavlink1", "unknown_id", "benign")

_DEFAULT_WEIGHTS: Mapping[str, float] = {
    "random": 1.0, "truncated": 1.0, "bitflip": 1.0, "absurd": 3.0, "zero_length": 0.5,
    "wrong_target": 1.0, "mavlink1": 0.5, "unknown_id": 0.5, "benign": 1.5,
}

#: message ids the common dialect does not define (the MAVLink 2 id is 24 bits)
UNKNOWN_MSG_IDS: tuple[int, ...] = tuple(i for i in (1, 2, 3, 9999, 13000, 60000, 0xABCDE, 0xFFFFFF)
                                         if i not in mavlink2.mavlink_map)

_HEADER_V2 = mavlink2.HEADER_LEN_V2
_NONFINITE = (math.nan, math.inf, -math.inf)
_HUGE = (1e38, -1e38, 3.4e38)


class FuzzPacket(NamedTuple):
    """One datagram's worth of hostile bytes and what it is."""

    kind: str
    data: bytes

    @property
    def kind_class(self) -> str:
        return self.kind.split(".", 1)[0]


def truncate(frame: bytes, rng: random.Random) -> bytes:
    """A strict, non-empty prefix of ``frame`` (at least its start byte, at most all but the last)."""
    if len(frame) < 2:
        raise ValueError("a frame to truncate needs at least 2 bytes")
    return frame[:rng.randrange(1, len(frame))]


def flip_bits(frame: bytes, rng: random.Random, first: int = _HEADER_V2) -> bytes:
    """``frame`` with 1..3 distinct bits flipped at or after byte ``first`` (payload and CRC by default)."""
    n_bits = (len(frame) - first) * 8
    if n_bits < 3:
        raise ValueError("frame too short to flip bits after its header")
    out = bytearray(frame)
    for bit in rng.sample(range(n_bits), rng.randint(1, 3)):
        out[first + bit // 8] ^= 1 << (bit % 8)
    return bytes(out)


def _crc(header_and_payload: bytes, crc_extra: int) -> int:
    crc = mavlink2.x25crc(header_and_payload[1:])  # the CRC starts after the start-of-frame byte
    crc.accumulate(bytes([crc_extra]))
    return int(crc.crc)


def zero_length_frame(msg_id: int, seq: int, src_system: int, src_component: int) -> bytes:
    """A MAVLink 2 frame of ``msg_id`` with a zero-length payload and a valid CRC."""
    header = struct.pack("<BBBBBBBHB", mavlink2.PROTOCOL_MARKER_V2, 0, 0, 0, seq & 0xFF, src_system,
                         src_component, msg_id & 0xFFFF, msg_id >> 16)
    return header + struct.pack("<H", _crc(header, mavlink2.mavlink_map[msg_id].crc_extra))


def unknown_id_frame(msg_id: int, payload: bytes, seq: int, src_system: int, src_component: int,
                     crc: int) -> bytes:
    """A well-laid-out MAVLink 2 frame of a message id the dialect does not know; ``crc`` is arbitrary."""
    if msg_id in mavlink2.mavlink_map:
        raise ValueError(f"message id {msg_id} is known to the common dialect")
    if not 0 < len(payload) <= 255:
        raise ValueError("payload must be 1..255 bytes")
    header = struct.pack("<BBBBBBBHB", mavlink2.PROTOCOL_MARKER_V2, len(payload), 0, 0, seq & 0xFF, src_system,
                         src_component, msg_id & 0xFFFF, msg_id >> 16)
    return header + payload + struct.pack("<H", crc & 0xFFFF)


class FuzzGenerator:
    """Endless, seeded stream of :class:`FuzzPacket` (kinds in the module docstring).

    Parameters
    ----------
    seed:
        Same seed, same stream.
    target_system, target_component:
        The vehicle under test.
    fuzzer_system, fuzzer_component:
        Source ids of the fuzzer's own frames (other systems are used for benign traffic).
    weights:
        Relative frequency of each kind class (default: absurd frames 3x, others about 1x).

    Notes
    -----
    ``last_source`` is the valid frame the last ``truncated`` or ``bitflip`` packet was
    made from (empty for the other kinds), so tests can check what was done to it.
    """

    def __init__(self, seed: int, *, target_system: int = 1, target_component: int = 1,
                 fuzzer_system: int = 66, fuzzer_component: int = mavlink2.MAV_COMP_ID_MISSIONPLANNER,
                 weights: Mapping[str, float] | None = None) -> None:
        w = dict(_DEFAULT_WEIGHTS if weights is None else weights)
        unknown = set(w) - set(KINDS)
        if unknown:
            raise ValueError(f"unknown fuzz kinds {sorted(unknown)}; known: {KINDS}")
        if not any(v > 0 for v in w.values()) or any(v < 0 for v in w.values()):
            raise ValueError("weights must be >= 0 with at least one > 0")
        self._rng = random.Random(seed)
        self._kinds = [k for k in KINDS if w.get(k, 0.0) > 0]
        self._weights = [w[k] for k in self._kinds]
        self.target = (target_system, target_component)
        self.fuzzer = (fuzzer_system, fuzzer_component)
        self._mavs: dict[tuple[int, int], mavlink2.MAVLink] = {}
        self.last_source = b""

    # ------------------------------------------------------------ packing
    def _pack(self, msg: mavlink2.MAVLink_message, src: tuple[int, int] | None = None,
              mavlink1: bool = False) -> bytes:
        src = src or self.fuzzer
        mav = self._mavs.get(src)
        if mav is None:
            mav = self._mavs[src] = mavlink2.MAVLink(None, src[0], src[1])
        data = bytes(msg.pack(mav, force_mavlink1=mavlink1))
        mav.seq = (mav.seq + 1) % 256
        return data

    def _other_system(self) -> int:
        return self._rng.choice([s for s in (2, 3, 42, 200, 254) if s not in (self.target[0], self.fuzzer[0])])

    # ------------------------------------------------------------ kinds
    def packet(self) -> FuzzPacket:
        """The next packet."""
        kind = self._rng.choices(self._kinds, self._weights)[0]
        self.last_source = b""
        return getattr(self, f"_{kind}")()

    def __iter__(self) -> Iterator[FuzzPacket]:
        while True:
            yield self.packet()

    def _random(self) -> FuzzPacket:
        r = self._rng
        data = bytearray(r.randbytes(r.randint(1, 280)))
        if r.random() < 0.5:
            data[0] = r.choice((mavlink2.PROTOCOL_MARKER_V1, mavlink2.PROTOCOL_MARKER_V2))
        return FuzzPacket("random", bytes(data))

    def _truncated(self) -> FuzzPacket:
        variant, frame = self._valid_frame()
        self.last_source = frame
        return FuzzPacket(f"truncated.{variant}", truncate(frame, self._rng))

    def _bitflip(self) -> FuzzPacket:
        variant, frame = self._valid_frame()
        self.last_source = frame
        return FuzzPacket(f"bitflip.{variant}", flip_bits(frame, self._rng))

    def _valid_frame(self) -> tuple[str, bytes]:
        """A frame worth corrupting: benign telemetry or one of the absurd messages."""
        if self._rng.random() < 0.5:
            name, msg, src = self._benign_msg()
            return name, self._pack(msg, src)
        name, msg = self._absurd_msg()
        return name, self._pack(msg)

    def _absurd(self) -> FuzzPacket:
        name, msg = self._absurd_msg()
        return FuzzPacket(f"absurd.{name}", self._pack(msg))

    def _absurd_msg(self) -> tuple[str, mavlink2.MAVLink_message]:
        r = self._rng
        ts, tc = self.target
        pick = r.randrange(10)
        if pick == 0:
            cmd = r.choice((mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, mavlink2.MAV_CMD_DO_SET_MODE,
                            mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink2.MAV_CMD_REQUEST_MESSAGE))
            params = [r.choice(_NONFINITE) for _ in range(7)]
            return "command_nonfinite", mavlink2.MAVLink_command_long_message(ts, tc, cmd, 0, *params)
        if pick == 1:
            # 65535 is not a MAV_CMD; huge finite parameters must not overflow an int() conversion
            cmd = r.choice((0xFFFF, mavlink2.MAV_CMD_DO_SET_MODE, mavlink2.MAV_CMD_REQUEST_MESSAGE))
            params = [r.choice(_HUGE) for _ in range(7)]
            return "command_huge", mavlink2.MAVLink_command_long_message(ts, tc, cmd, r.randrange(256), *params)
        if pick == 2:
            mode = r.choice((r.randrange(16, 2**32), 2**32 - 1, 1, 2, 3))  # never HOLD (4) or AUTO (10)
            return "set_mode", mavlink2.MAVLink_set_mode_message(ts, r.randrange(256), mode)
        if pick == 3:
            return "mission_count_65535", mavlink2.MAVLink_mission_count_message(
                ts, tc, 0xFFFF, mavlink2.MAV_MISSION_TYPE_MISSION)
        if pick == 4:
            mtype = r.choice((mavlink2.MAV_MISSION_TYPE_FENCE, mavlink2.MAV_MISSION_TYPE_RALLY, 17, 254))
            return "mission_count_0_other_type", mavlink2.MAVLink_mission_count_message(ts, tc, 0, mtype)
        if pick == 5:
            # opens an upload from the fuzzer's ids; its items are all refused or out of sequence
            return "mission_count_small", mavlink2.MAVLink_mission_count_message(
                ts, tc, r.randint(1, 3), mavlink2.MAV_MISSION_TYPE_MISSION)
        if pick == 6:
            return self._bad_item()
        if pick == 7:
            seq = r.choice((0xFFFF, 60000, 10001))
            cls = r.choice((mavlink2.MAVLink_mission_request_int_message, mavlink2.MAVLink_mission_request_message))
            return "mission_request_unknown", cls(ts, tc, seq, mavlink2.MAV_MISSION_TYPE_MISSION)
        if pick == 8:
            wanted = r.choice([float(i) for i in UNKNOWN_MSG_IDS] + [16_777_216.0, -1.0])
            return "request_unknown_message", mavlink2.MAVLink_command_long_message(
                ts, tc, mavlink2.MAV_CMD_REQUEST_MESSAGE, 0, wanted, 0, 0, 0, 0, 0, 0)
        msg_id = r.choice((mavlink2.MAVLINK_MSG_ID_ATTITUDE, mavlink2.MAVLINK_MSG_ID_HEARTBEAT,
                           mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT))
        interval = r.choice((-2.0, -1e9, -3.4e38, math.nan, math.inf, -math.inf))
        return "message_interval_bad", mavlink2.MAVLink_command_long_message(
            ts, tc, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, 0, float(msg_id), interval, 0, 0, 0, 0, 0)

    def _bad_item(self) -> tuple[str, mavlink2.MAVLink_message]:
        r = self._rng
        ts, tc = self.target
        wp, frame = mavlink2.MAV_CMD_NAV_WAYPOINT, mavlink2.MAV_FRAME_GLOBAL_INT
        lat, lon = 313_000_000, 1_214_000_000
        variant = r.randrange(4)
        if variant == 0:
            return "item_seq_out_of_range", mavlink2.MAVLink_mission_item_int_message(
                ts, tc, r.choice((10_000, 60_000, 0xFFFF)), frame, wp, 0, 1, 0, 2, 0, math.nan, lat, lon, 0)
        seq = r.randint(0, 2)  # in range of the fuzzer's own small upload
        if variant == 1:
            p1 = r.choice(_NONFINITE)
            return "item_nan", mavlink2.MAVLink_mission_item_int_message(
                ts, tc, seq, frame, wp, 0, 1, p1, math.nan, math.nan, math.nan, lat, lon, math.nan)
        if variant == 2:
            x, y = r.choice(((2**31 - 1, lon), (-(2**31), lon), (lat, 2**31 - 1), (900_000_001, -1_800_000_001)))
            return "item_huge_coordinates", mavlink2.MAVLink_mission_item_int_message(
                ts, tc, seq, frame, wp, 0, 1, 0, 2, 0, math.nan, x, y, 0)
        return "item_unknown_frame", mavlink2.MAVLink_mission_item_int_message(
            ts, tc, seq, r.choice((99, 200, 255)), wp, 0, 1, 0, 2, 0, math.nan, lat, lon, 0)

    def _zero_length(self) -> FuzzPacket:
        # all-zero forms that ask nothing harmful: no MISSION_COUNT (0 = clear) or MISSION_CLEAR_ALL (target 0)
        msg_id = self._rng.choice((mavlink2.MAVLINK_MSG_ID_HEARTBEAT, mavlink2.MAVLINK_MSG_ID_COMMAND_LONG,
                                   mavlink2.MAVLINK_MSG_ID_SET_MODE, mavlink2.MAVLINK_MSG_ID_MISSION_ITEM_INT,
                                   mavlink2.MAVLINK_MSG_ID_MISSION_REQUEST_INT, mavlink2.MAVLINK_MSG_ID_ATTITUDE))
        name = mavlink2.mavlink_map[msg_id].msgname
        return FuzzPacket(f"zero_length.{name}",
                          zero_length_frame(msg_id, self._rng.randrange(256), *self.fuzzer))

    def _wrong_target(self) -> FuzzPacket:
        r = self._rng
        ts, tc = self.target
        other_sys = self._other_system()
        other_comp = r.choice([c for c in (2, 190, 250) if c != tc])
        to = r.choice(((other_sys, tc), (ts, other_comp), (other_sys, 0)))
        pick = r.randrange(4)
        if pick == 0:
            msg = mavlink2.MAVLink_command_long_message(to[0], to[1], mavlink2.MAV_CMD_COMPONENT_ARM_DISARM,
                                                        0, 0, 0, 0, 0, 0, 0, 0)
            name = "disarm"
        elif pick == 1:
            msg = mavlink2.MAVLink_set_mode_message(other_sys, 1, 4)
            name = "set_mode_hold"
        elif pick == 2:
            msg = mavlink2.MAVLink_mission_clear_all_message(to[0], to[1], mavlink2.MAV_MISSION_TYPE_MISSION)
            name = "mission_clear_all"
        else:
            msg = mavlink2.MAVLink_mission_count_message(to[0], to[1], 0, mavlink2.MAV_MISSION_TYPE_MISSION)
            name = "mission_count_0"
        return FuzzPacket(f"wrong_target.{name}", self._pack(msg))

    def _mavlink1(self) -> FuzzPacket:
        if self._rng.random() < 0.5:
            name, msg, src = self._benign_msg()
            return FuzzPacket(f"mavlink1.{name}", self._pack(msg, src, mavlink1=True))
        name, msg = self._absurd_msg()
        while name == "mission_count_0_other_type":  # MAVLink 1 drops mission_type: that would be a clear
            name, msg = self._absurd_msg()
        return FuzzPacket(f"mavlink1.{name}", self._pack(msg, mavlink1=True))

    def _unknown_id(self) -> FuzzPacket:
        r = self._rng
        msg_id = r.choice(UNKNOWN_MSG_IDS)
        frame = unknown_id_frame(msg_id, r.randbytes(r.randint(1, 255)), r.randrange(256), *self.fuzzer,
                                 crc=r.randrange(0x10000))
        return FuzzPacket("unknown_id", frame)

    def _benign(self) -> FuzzPacket:
        name, msg, src = self._benign_msg()
        return FuzzPacket(f"benign.{name}", self._pack(msg, src))

    def _benign_msg(self) -> tuple[str, mavlink2.MAVLink_message, tuple[int, int]]:
        r = self._rng
        if r.random() < 0.3:
            return "HEARTBEAT", mavlink2.MAVLink_heartbeat_message(
                mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, mavlink2.MAV_STATE_ACTIVE, 3), self.fuzzer
        name, msg = _telemetry(r)
        return name, msg, (self._other_system(), 1)


def fuzz_stream(seed: int, **kw: object) -> Iterator[FuzzPacket]:
    """``iter(FuzzGenerator(seed, **kw))``."""
    return iter(FuzzGenerator(seed, **kw))  # type: ignore[arg-type]


def _telemetry(r: random.Random) -> tuple[str, mavlink2.MAVLink_message]:
    pick = r.randrange(5)
    if pick == 0:
        return "HEARTBEAT", mavlink2.MAVLink_heartbeat_message(
            mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0, mavlink2.MAV_STATE_ACTIVE, 3)
    if pick == 1:
        return "ATTITUDE", mavlink2.MAVLink_attitude_message(
            r.randrange(2**32), r.uniform(-0.3, 0.3), r.uniform(-0.3, 0.3), r.uniform(-math.pi, math.pi),
            r.uniform(-0.1, 0.1), r.uniform(-0.1, 0.1), r.uniform(-0.5, 0.5))
    if pick == 2:
        return "GLOBAL_POSITION_INT", mavlink2.MAVLink_global_position_int_message(
            r.randrange(2**32), 313_000_000 + r.randrange(-10_000, 10_000), 1_214_000_000 + r.randrange(-10_000, 10_000),
            0, 0, r.randrange(-300, 300), r.randrange(-300, 300), 0, r.randrange(36_000))
    if pick == 3:
        return "RADIO_STATUS", mavlink2.MAVLink_radio_status_message(
            r.randrange(256), r.randrange(256), r.randrange(101), r.randrange(256), r.randrange(256),
            r.randrange(2**16), r.randrange(2**16))
    name = r.choice((b"CRUISE_SPEED", b"WP_RADIUS", b"ATC_STR_RAT_P", b"SYSID_THISMAV"))
    return "PARAM_VALUE", mavlink2.MAVLink_param_value_message(
        name, r.uniform(0, 10), mavlink2.MAV_PARAM_TYPE_REAL32, 300, r.randrange(300))


def flood_packets(seed: int, n: int, *, systems: tuple[int, ...] = (2, 3, 42, 200)) -> list[FuzzPacket]:
    """``n`` valid MAVLink 2 telemetry-like packets from ``systems`` (kind = message name), seeded."""
    if n < 0:
        raise ValueError("n must be >= 0")
    r = random.Random(seed)
    mavs = {s: mavlink2.MAVLink(None, s, 1) for s in systems}
    out = []
    for _ in range(n):
        mav = mavs[r.choice(systems)]
        name, msg = _telemetry(r)
        out.append(FuzzPacket(name, bytes(msg.pack(mav))))
        mav.seq = (mav.seq + 1) % 256
    return out
