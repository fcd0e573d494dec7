"""MAVLink FTP answered with refusals: the daemon has no file system to serve, and says so at once.

Ground stations try MAVLink FTP before the older protocols: MAVProxy fetches the parameters as
``@PARAM/param.pck`` by FTP first and falls back to PARAM_REQUEST_LIST only when FTP fails, after
ten one-second retries when nothing answers. Every FILE_TRANSFER_PROTOCOL request addressed to this
vehicle is therefore answered (https://mavlink.io/en/services/ftp.html, the payload's header
``<HBBBBBBI``: seq, session, opcode, size, req_opcode, burst_complete, padding, offset; data after
byte 12): a NAK for opening a file (FileNotFound, there is none) and for any other operation
(UnknownCommand), an ACK for ending or resetting sessions (none is open). The reply's sequence
number is the request's plus one. AUTOPILOT_VERSION does not claim MAV_PROTOCOL_CAPABILITY_FTP.
Pure: a request in, the reply out.
"""

from __future__ import annotations

import struct
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

__all__ = ["ftp_reply", "OP_ACK", "OP_NAK", "ERR_UNKNOWN_COMMAND", "ERR_FILE_NOT_FOUND"]

_HEADER = struct.Struct("<HBBBBBBI")
OP_ACK, OP_NAK = 128, 129
_TERMINATE_SESSION, _RESET_SESSIONS = 1, 2
_OPEN_FILE_RO, _OPEN_FILE_WO, _CREATE_FILE = 4, 11, 6
ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 7, 10
_PAYLOAD_BYTES = 251


def ftp_reply(msg: Any, system_id: int, component_id: int) -> Any | None:
    """The FILE_TRANSFER_PROTOCOL answering ``msg``, or None when it is not a request to us (or too short)."""
    if msg.get_type() != "FILE_TRANSFER_PROTOCOL":
        return None
    if msg.target_system not in (0, system_id) or msg.target_component not in (0, component_id):
        return None
    payload = bytes(msg.payload)
    if len(payload) < _HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, offset = _HEADER.unpack_from(payload)
    if opcode in (OP_ACK, OP_NAK):
        return None  # a reply, not a request (another vehicle's, looped back)
    if opcode in (_TERMINATE_SESSION, _RESET_SESSIONS):
        reply_op, data = OP_ACK, b""
    elif opcode in (_OPEN_FILE_RO, _OPEN_FILE_WO, _CREATE_FILE):
        reply_op, data = OP_NAK, bytes([ERR_FILE_NOT_FOUND])
    else:
        reply_op, data = OP_NAK, bytes([ERR_UNKNOWN_COMMAND])
    header = _HEADER.pack((seq + 1) % 65536, session, reply_op, len(data), opcode, 0, 0, offset)
    body = (header + data).ljust(_PAYLOAD_BYTES, b"\0")
    return mavlink2.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                          list(body))
