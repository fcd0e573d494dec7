"""MAVLink 2 signing policy (uvpilot.mavlink.signing): signatures, replay and window rules, key files."""

from __future__ import annotations

import hashlib
import os
import struct
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.signing import (
    KEY_LEN, MAVLINK_EPOCH_UNIX_S, NEW_STREAM_WINDOW, TIMESTAMP_MAX, SigningCounters, SigningKeyError,
    SigningPolicy, Verdict, load_key, mavlink_timestamp, signature_of, split_signature,
)

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
#: 2026-01-01 00:00:00 UTC, a Unix time at which the tests pretend to run
NOW_S = 1_767_225_600.0
NOW_TS = (1_767_225_600 - 1_420_070_400) * 100_000


def x25(data: bytes) -> int:
    """CRC-16/MCRF4XX as MAVLink defines it (init 0xFFFF, reflected polynomial 0x8408), written out."""
    crc = 0xFFFF
    for b in data:
        tmp = b ^ (crc & 0xFF)
        tmp = (tmp ^ (tmp << 4)) & 0xFF
        crc = ((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4)) & 0xFFFF
    return crc


def hand_signed_heartbeat(key: bytes, link_id: int, ts: int, *, sysid: int = 7, compid: int = 1, seq: int = 0,
                          custom_mode: int = 5) -> bytes:
    """A signed HEARTBEAT built byte by byte from the mavlink.io frame layout, not with pymavlink."""
    # payload in wire order: custom_mode u32, type, autopilot, base_mode, system_status, mavlink_version
    payload = struct.pack("<IBBBBB", custom_mode, mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC,
                          0, mavlink2.MAV_STATE_ACTIVE, 3)
    header = bytes([0xFD, len(payload), 0x01, 0x00, seq, sysid, compid, 0, 0, 0])  # incompat flag 0x01: signed
    crc = x25(header[1:] + payload + bytes([50]))  # CRC_EXTRA of HEARTBEAT is 50
    body = header + payload + struct.pack("<H", crc) + bytes([link_id]) + ts.to_bytes(6, "little")
    return body + hashlib.sha256(key + body).digest()[:6]


def pymavlink_signed(msg: mavlink2.MAVLink_message, key: bytes, link_id: int, ts: int, *, sysid: int = 7,
                     compid: int = 1, seq: int = 0) -> bytes:
    mav = mavlink2.MAVLink(None, sysid, compid)
    mav.seq = seq
    mav.signing.secret_key, mav.signing.link_id, mav.signing.timestamp = key, link_id, ts
    mav.signing.sign_outgoing = True
    return msg.pack(mav)


def heartbeat(custom_mode: int = 5) -> mavlink2.MAVLink_message:
    return mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC, 0,
                                              custom_mode, mavlink2.MAV_STATE_ACTIVE, 3)


def arm_command() -> mavlink2.MAVLink_message:
    return mavlink2.MAVLink_command_long_message(1, 1, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                                 1, 0, 0, 0, 0, 0, 0)


def unsigned(msg: mavlink2.MAVLink_message, *, mavlink1: bool = False, sysid: int = 7) -> bytes:
    return msg.pack(mavlink2.MAVLink(None, sysid, 1), force_mavlink1=mavlink1)


# ----------------------------------------------------------------- signature
def test_hand_built_frame_equals_pymavlink_and_verifies() -> None:
    ts = NOW_TS + 123
    frame = hand_signed_heartbeat(KEY, 3, ts)
    # 10 header + 9 payload + 2 CRC + 13 signature (link id 1, timestamp 6, signature 6)
    assert len(frame) == 34
    assert frame == pymavlink_signed(heartbeat(), KEY, 3, ts)
    assert split_signature(frame) == (3, ts, frame[-6:])
    assert signature_of(KEY, frame[:-6]) == hashlib.sha256(KEY + frame[:-6]).digest()[:6] == frame[-6:]
    policy = SigningPolicy(KEY)
    assert policy.check(frame, NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.stream_timestamp(3, 7, 1) == ts


def test_the_timestamp_is_little_endian_48_bit_in_10_us_units() -> None:
    ts = 0x0102030405  # 4 328 719 365 * 10 us = 43 287 s after 2015-01-01
    frame = hand_signed_heartbeat(KEY, 0, ts)
    assert frame[-12:-6] == bytes([0x05, 0x04, 0x03, 0x02, 0x01, 0x00])
    assert mavlink_timestamp(MAVLINK_EPOCH_UNIX_S + 43_287.19365) == ts
    assert mavlink_timestamp(MAVLINK_EPOCH_UNIX_S) == 0
    assert mavlink_timestamp(MAVLINK_EPOCH_UNIX_S + 1.0) == 100_000
    assert mavlink_timestamp(0.0) == 0  # a clock before 2015 (no RTC yet) clips, never goes negative
    assert mavlink_timestamp(1e12) == TIMESTAMP_MAX == 2 ** 48 - 1


@pytest.mark.parametrize("tamper", ["key", "payload_and_crc", "timestamp", "link_id", "signature"])
def test_bad_signatures_are_rejected_and_counted(tamper: str) -> None:
    ts = NOW_TS
    frame = bytearray(hand_signed_heartbeat(KEY, 0, ts))
    if tamper == "key":
        frame = bytearray(hand_signed_heartbeat(OTHER_KEY, 0, ts))
    elif tamper == "payload_and_crc":
        frame = bytearray(hand_signed_heartbeat(KEY, 0, ts, custom_mode=6))
        frame[-6:] = hand_signed_heartbeat(KEY, 0, ts, custom_mode=5)[-6:]  # the signature of another payload
    elif tamper == "timestamp":
        frame[-12] ^= 0x01
    elif tamper == "link_id":
        frame[-13] = 9
    else:
        frame[-1] ^= 0x80
    policy = SigningPolicy(KEY)
    assert policy.check(frame, NOW_S) is Verdict.REJECTED_BAD_SIGNATURE
    assert policy.counters == SigningCounters(rejected_bad_signature=1)
    assert policy.stream_timestamp(frame[-13], 7, 1) is None  # a forgery leaves no trace in the stream state


def test_a_forged_far_future_timestamp_does_not_lock_out_the_real_peer() -> None:
    # (pymavlink 2.4.50's check_signature stores the stream timestamp before comparing signatures)
    policy = SigningPolicy(KEY)
    assert policy.check(hand_signed_heartbeat(OTHER_KEY, 0, TIMESTAMP_MAX), NOW_S) is Verdict.REJECTED_BAD_SIGNATURE
    assert policy.check(hand_signed_heartbeat(KEY, 0, NOW_TS), NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.timestamp(NOW_S) == NOW_TS


# ----------------------------------------------------------------- replay
def test_replay_and_older_timestamps_are_rejected_per_stream() -> None:
    policy = SigningPolicy(KEY)
    first = hand_signed_heartbeat(KEY, 0, NOW_TS + 10)
    assert policy.check(first, NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.check(first, NOW_S) is Verdict.REJECTED_REPLAY  # the same bytes again
    assert policy.check(hand_signed_heartbeat(KEY, 0, NOW_TS + 9, seq=1), NOW_S) is Verdict.REJECTED_REPLAY
    assert policy.check(hand_signed_heartbeat(KEY, 0, NOW_TS + 11, seq=1), NOW_S) is Verdict.ACCEPTED_SIGNED
    # other link id or other component: other streams, each with its own last timestamp
    assert policy.check(hand_signed_heartbeat(KEY, 1, NOW_TS + 5), NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.check(hand_signed_heartbeat(KEY, 0, NOW_TS + 5, compid=2), NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.counters == SigningCounters(accepted_signed=4, rejected_replay=2)
    assert (policy.stream_timestamp(0, 7, 1), policy.stream_timestamp(1, 7, 1)) == (NOW_TS + 11, NOW_TS + 5)


@pytest.mark.parametrize("behind, verdict", [
    (0, Verdict.ACCEPTED_SIGNED),
    (NEW_STREAM_WINDOW, Verdict.ACCEPTED_SIGNED),  # exactly one minute (6 000 000 x 10 us) behind: still in
    (NEW_STREAM_WINDOW + 1, Verdict.REJECTED_REPLAY),
    (3600 * 100_000, Verdict.REJECTED_REPLAY),  # an hour-old recording
    (-3600 * 100_000, Verdict.ACCEPTED_SIGNED),  # ahead of us: the spec only bounds the past
])
def test_a_new_stream_must_be_within_one_minute_of_our_timestamp(behind: int, verdict: Verdict) -> None:
    policy = SigningPolicy(KEY)
    assert policy.check(hand_signed_heartbeat(KEY, 0, NOW_TS - behind), NOW_S) is verdict


def test_the_window_uses_our_timestamp_when_it_is_ahead_of_the_clock() -> None:
    policy = SigningPolicy(KEY)
    ahead = NOW_TS + 2 * NEW_STREAM_WINDOW
    assert policy.check(hand_signed_heartbeat(KEY, 0, ahead), NOW_S) is Verdict.ACCEPTED_SIGNED
    assert policy.timestamp(NOW_S) == ahead  # a newer correctly signed frame moves our timestamp up
    # a new stream at the wall clock's time is now two minutes behind our timestamp
    assert policy.check(hand_signed_heartbeat(KEY, 5, NOW_TS), NOW_S) is Verdict.REJECTED_REPLAY
    assert policy.next_timestamp(NOW_S) == ahead + 1


# ----------------------------------------------------------------- unsigned
@pytest.mark.parametrize("frame, verdict", [
    (unsigned(heartbeat()), Verdict.PASSED_UNSIGNED),
    (unsigned(heartbeat(), mavlink1=True), Verdict.PASSED_UNSIGNED),
    (unsigned(mavlink2.MAVLink_radio_status_message(200, 180, 90, 40, 35, 0, 0)), Verdict.PASSED_UNSIGNED),
    (unsigned(arm_command()), Verdict.REJECTED_UNSIGNED),
    (unsigned(arm_command(), mavlink1=True), Verdict.REJECTED_UNSIGNED),
    (unsigned(mavlink2.MAVLink_mission_count_message(1, 1, 3, 0)), Verdict.REJECTED_UNSIGNED),
    (unsigned(mavlink2.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0, 1, 2, 0, 0, 0, 0, 0, 0, 0,
                                                                     0, 0)), Verdict.REJECTED_UNSIGNED),
])
def test_only_heartbeat_and_radio_status_pass_unsigned(frame: bytes, verdict: Verdict) -> None:
    policy = SigningPolicy(KEY)
    assert policy.check(frame, NOW_S) is verdict
    assert getattr(policy.counters, verdict.value) == 1 and policy.counters.accepted_signed == 0


def test_counters_summary_and_total() -> None:
    c = SigningCounters(accepted_signed=9, rejected_unsigned=2, rejected_bad_signature=1, rejected_replay=3,
                        passed_unsigned=4)
    assert c.rejected == 6
    assert c.summary() == "signed 9, rejected unsigned 2 badsig 1 replay 3, unsigned ok 4"


# ----------------------------------------------------------------- outgoing timestamp
def test_outgoing_timestamps_start_at_the_clock_and_never_go_back() -> None:
    policy = SigningPolicy(KEY)
    assert policy.next_timestamp(NOW_S) == NOW_TS
    assert policy.next_timestamp(NOW_S) == NOW_TS + 1  # same instant: one more
    assert policy.next_timestamp(NOW_S - 100.0) == NOW_TS + 2  # the clock stepped back 100 s
    assert policy.next_timestamp(NOW_S + 1.0) == NOW_TS + 100_000


def test_policy_arguments_and_repr_do_not_show_the_key() -> None:
    with pytest.raises(ValueError):
        SigningPolicy(KEY[:31])
    with pytest.raises(ValueError):
        SigningPolicy(KEY, link_id=256)
    text = repr(SigningPolicy(KEY, 4))
    assert "link_id=4" in text and KEY.hex() not in text and str(KEY) not in text


# ----------------------------------------------------------------- key files
def write_key(path: Path, data: bytes, mode: int) -> Path:
    path.write_bytes(data)
    os.chmod(path, mode)
    return path


def test_load_key_reads_32_raw_bytes(tmp_path: Path) -> None:
    assert load_key(write_key(tmp_path / "k", KEY, 0o600)) == KEY
    assert load_key(write_key(tmp_path / "r", KEY, 0o400)) == KEY
    assert KEY_LEN == 32


@pytest.mark.parametrize("mode", [0o644, 0o640, 0o604, 0o660, 0o606, 0o610])
def test_load_key_refuses_a_file_open_to_group_or_others(tmp_path: Path, mode: int) -> None:
    p = write_key(tmp_path / "key", KEY, mode)
    with pytest.raises(SigningKeyError) as ei:
        load_key(p)
    msg = str(ei.value)
    assert f"permissions {mode:04o}" in msg and "too open" in msg and f"chmod 600 {p}" in msg


@pytest.mark.parametrize("data, says", [
    (KEY[:31], "it holds 31"),
    (KEY + b"\n", "it holds 33"),
    (KEY.hex().encode() + b"\n", "xxd -r -p"),
    (b"", "it holds 0"),
])
def test_load_key_refuses_the_wrong_size_without_showing_the_content(tmp_path: Path, data: bytes, says: str) -> None:
    p = write_key(tmp_path / "key", data, 0o600)
    with pytest.raises(SigningKeyError) as ei:
        load_key(p)
    assert "exactly 32 raw bytes" in str(ei.value) and says in str(ei.value)
    assert KEY.hex() not in str(ei.value)


def test_load_key_missing_or_not_a_file(tmp_path: Path) -> None:
    with pytest.raises(SigningKeyError, match="does not exist"):
        load_key(tmp_path / "nope")
    d = tmp_path / "dir"
    d.mkdir(mode=0o700)
    with pytest.raises(SigningKeyError, match="not a regular file"):
        load_key(d)
