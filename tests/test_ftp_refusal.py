"""MAVLink FTP requests are answered at once with refusals (uvpilot/mavlink/ftp_refusal.py), over real
MAVLink bytes: the payload header of https://mavlink.io/en/services/ftp.html, the reply's seq one more."""

from __future__ import annotations

import struct

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.ftp_refusal import ERR_FILE_NOT_FOUND, ERR_UNKNOWN_COMMAND, OP_ACK, OP_NAK, ftp_reply

HDR = struct.Struct("<HBBBBBBI")


def _wire(msg, src=(255, 190)):  # type: ignore[no-untyped-def]
    tx = mavlink2.MAVLink(None, *src)
    return mavlink2.MAVLink(None).decode(bytearray(msg.pack(tx)))


def _request(opcode: int, seq: int = 7, session: int = 0, data: bytes = b"", target=(1, 1)):  # type: ignore[no-untyped-def]
    body = (HDR.pack(seq, session, opcode, len(data), 0, 0, 0, 0) + data).ljust(251, b"\0")
    return _wire(mavlink2.MAVLink_file_transfer_protocol_message(0, *target, list(body)))


def _parsed(reply):  # type: ignore[no-untyped-def]
    back = _wire(reply, (1, 1))
    seq, session, opcode, size, req, _burst, _pad, offset = HDR.unpack_from(bytes(back.payload))
    return back, (seq, session, opcode, size, req, offset), bytes(back.payload)[12:12 + size]


def test_opening_the_parameter_file_is_refused_file_not_found_to_the_asker():
    # MAVProxy's parameter download: OpenFileRO (4) of @PARAM/param.pck
    back, (seq, session, opcode, size, req, _), data = _parsed(ftp_reply(_request(4, data=b"@PARAM/param.pck"), 1, 1))
    assert (back.target_system, back.target_component) == (255, 190)
    assert (seq, session, opcode, size, req) == (8, 0, OP_NAK, 1, 4) and data == bytes([ERR_FILE_NOT_FOUND])


def test_other_operations_are_unknown_and_ending_a_session_is_acknowledged():
    _, (_, _, opcode, _, req, _), data = _parsed(ftp_reply(_request(3, seq=65535), 1, 1))  # ListDirectory
    assert (opcode, req, data) == (OP_NAK, 3, bytes([ERR_UNKNOWN_COMMAND]))
    _, (seq, _, opcode, size, req, _), _ = _parsed(ftp_reply(_request(1, seq=65535), 1, 1))  # TerminateSession
    assert (seq, opcode, size, req) == (0, OP_ACK, 0, 1)  # seq wraps at 16 bits


def test_requests_for_others_and_replies_are_not_answered():
    assert ftp_reply(_request(4, target=(2, 1)), 1, 1) is None
    assert ftp_reply(_request(4, target=(1, 5)), 1, 1) is None
    assert ftp_reply(_request(4, target=(0, 0)), 1, 1) is not None  # broadcast
    assert ftp_reply(_request(OP_NAK), 1, 1) is None
