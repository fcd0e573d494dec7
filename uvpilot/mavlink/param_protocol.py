"""MAVLink's parameter microservice, server side: messages in, messages out, no socket.

The ground station's side of the protocol (https://mavlink.io/en/services/parameter.html):

- PARAM_REQUEST_LIST: every parameter is streamed as PARAM_VALUE with ``param_count`` and its
  ``param_index``; :meth:`ParamServer.next_streamed` gives them one at a time so the daemon paces
  them (a ground station on UDP then loses none). A new request restarts the stream; a ground
  station that missed some asks again by index, as MAVProxy and MAVSDK do.
- PARAM_REQUEST_READ: by ``param_index`` (>= 0), or by ``param_id`` when the index is -1.
- PARAM_SET: answered by the PARAM_VALUE of the value now in force. ``param_type`` is the
  parameter's own or REAL32: a float carries any value, as ArduPilot takes it (pymavlink's
  ``param_set_send`` and MAVProxy's ``param load`` send REAL32 for every parameter), and an INT32
  parameter then needs a whole number. A set that is refused (unknown name, another type (INT32
  for a REAL32 parameter, UINT8, ...), a fraction for an INT32, NaN or infinity, out of range, a rule between fields, a parameter
  fixed while running) changes nothing: it is answered with the unchanged value in PARAM_VALUE, as
  ArduPilot does, a STATUSTEXT with the reason and a PARAM_ERROR (common.xml has it in the installed
  pymavlink: ``MAV_PARAM_ERROR_DOES_NOT_EXIST`` / ``VALUE_OUT_OF_RANGE`` / ``READ_ONLY``, and
  ``PERMISSION_DENIED`` for a wrong type). An unknown name has no value to answer with: PARAM_ERROR
  and the STATUSTEXT only.

``param_id`` is char[16], NUL-padded, with no terminator when the name has 16 characters;
pymavlink gives it as text with undecodable bytes replaced, so a name of bad bytes is an unknown
name, never an exception.

An INT32 value travels in the float ``param_value`` as the firmware the vehicle presents itself as
(``gcs.mode_encoding``) does: ArduPilot's C cast (the float of the integer, what MAVProxy reads) or
PX4's bytewise encoding (the integer's four bytes, what MAVSDK reads from any autopilot that is not
ArduPilot, MAV_AUTOPILOT_GENERIC included). A REAL32 value is the same either way.

What an accepted set means for the vehicle (its configuration, pipeline, store) is the caller's:
:meth:`ParamServer.handle` returns the new :class:`uvpilot.config.ServiceConfig`, and the caller
calls :meth:`ParamServer.accept` once it is in force.
"""

from __future__ import annotations

import struct
from collections import deque
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import ServiceConfig
from uvpilot.param_table import ParamRefused, ParamTable

__all__ = ["ParamServer", "ParamReply", "PARAM_MESSAGES", "param_name", "bytewise_encoding", "param_capabilities"]

#: the message types the server handles
PARAM_MESSAGES = frozenset({"PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"})
_PERMISSION_DENIED = mavlink2.MAV_PARAM_ERROR_PERMISSION_DENIED
_TYPE_NAMES = {mavlink2.MAV_PARAM_TYPE_REAL32: "REAL32", mavlink2.MAV_PARAM_TYPE_INT32: "INT32"}


def bytewise_encoding(mode_encoding: str) -> bool:
    """Whether INT32 values travel bytewise: as PX4 sends them, for a vehicle presented as PX4."""
    return mode_encoding == "px4"


def param_capabilities(mode_encoding: str) -> int:
    """AUTOPILOT_VERSION's capability bits for this server: float values, and the INT32 encoding."""
    encoding = (mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE if bytewise_encoding(mode_encoding)
                else mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)
    return mavlink2.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT | encoding


@dataclass
class ParamReply:
    """What one message asks of the vehicle: messages to send, refusal texts, a new configuration."""

    messages: list[Any] = field(default_factory=list)
    refusals: list[str] = field(default_factory=list)
    changed: ServiceConfig | None = None
    name: str = ""  # the parameter an accepted set changed


class ParamServer:
    """The parameters of one vehicle (``table``, values from ``cfg``) for its ground stations."""

    def __init__(self, table: ParamTable, cfg: ServiceConfig, system_id: int, component_id: int,
                 bytewise: bool = False) -> None:
        self.table = table
        self.bytewise = bytewise
        self.cfg = cfg
        self.system_id = system_id
        self.component_id = component_id
        self._stream: deque[int] = deque()

    # ------------------------------------------------------------ messages in
    def for_us(self, msg: Any) -> bool:
        """A parameter message addressed to this vehicle (or broadcast)."""
        if msg.get_type() not in PARAM_MESSAGES:
            return False
        return (getattr(msg, "target_system", 0) in (0, self.system_id)
                and getattr(msg, "target_component", 0) in (0, self.component_id))

    def handle(self, msg: Any) -> ParamReply:
        """The reply to one parameter message (:meth:`for_us` first)."""
        mtype = msg.get_type()
        if mtype == "PARAM_REQUEST_LIST":
            self._stream = deque(range(len(self.table)))
            return ParamReply()
        if mtype == "PARAM_REQUEST_READ":
            return self._read(msg)
        return self._set(msg)

    def _read(self, msg: Any) -> ParamReply:
        index = int(msg.param_index)
        if index >= 0:
            if index >= len(self.table):
                return self._error(msg.param_id, index, mavlink2.MAV_PARAM_ERROR_DOES_NOT_EXIST,
                                   f"no parameter index {index} (0..{len(self.table) - 1})")
            return ParamReply([self.value_message(index)])
        name = param_name(msg.param_id)
        i = self.table.index(name)
        if i is None:
            return self._error(name, -1, mavlink2.MAV_PARAM_ERROR_DOES_NOT_EXIST, f"no parameter {name}")
        return ParamReply([self.value_message(i)])

    def _set(self, msg: Any) -> ParamReply:
        name = param_name(msg.param_id)
        i = self.table.index(name)
        if i is None:
            return self._error(name, -1, mavlink2.MAV_PARAM_ERROR_DOES_NOT_EXIST, f"no parameter {name}")
        spec = self.table.specs[i]
        value = float(msg.param_value)
        if self.bytewise and int(msg.param_type) == mavlink2.MAV_PARAM_TYPE_INT32:
            value = float(struct.unpack("<i", struct.pack("<f", value))[0])
        if int(msg.param_type) not in (spec.mav_type, mavlink2.MAV_PARAM_TYPE_REAL32):
            got = _TYPE_NAMES.get(int(msg.param_type), f"type {int(msg.param_type)}")
            return self._refused(i, _PERMISSION_DENIED,
                                 f"{name} is {_TYPE_NAMES[spec.mav_type]}, not {got}: unchanged")
        try:
            new = self.table.with_value(self.cfg, name, value)
        except ParamRefused as exc:
            return self._refused(i, exc.error, f"{exc}: unchanged")
        return ParamReply(changed=new, name=name)

    def accept(self, cfg: ServiceConfig, name: str) -> list[Any]:
        """``cfg`` is in force: the PARAM_VALUE that says the value of ``name`` now."""
        self.cfg = cfg
        i = self.table.index(name)
        assert i is not None
        return [self.value_message(i)]

    def _refused(self, index: int, error: int, text: str) -> ParamReply:
        """PARAM_ERROR, then the unchanged value's PARAM_VALUE.

        The error goes first so that a client which knows PARAM_ERROR ends its set on it, before it sees
        the old value: MAVSDK takes a PARAM_VALUE that differs from what it set for a stale answer and
        sends the set again, and the second refusal's PARAM_ERROR then answers its next request. A
        client that knows only PARAM_VALUE (MAVProxy, ArduPilot's way) still learns the value in force.
        """
        name = self.table.specs[index].name
        err = self._error(name, index, error, text)
        return ParamReply([*err.messages, self.value_message(index)], err.refusals)

    def _error(self, name: str, index: int, error: int, text: str) -> ParamReply:
        msg = mavlink2.MAVLink_param_error_message(0, 0, _wire_name(name), index, error)
        return ParamReply([msg], [f"param: {text}"])

    # ------------------------------------------------------------ messages out
    @property
    def streaming(self) -> bool:
        """Whether a PARAM_REQUEST_LIST's stream has values still to send."""
        return bool(self._stream)

    def next_streamed(self) -> Any | None:
        """The next PARAM_VALUE of the list being streamed, or None when it is done."""
        if not self._stream:
            return None
        return self.value_message(self._stream.popleft())

    def value_message(self, index: int) -> Any:
        spec = self.table.specs[index]
        value = spec.value_of(self.cfg)
        if self.bytewise and spec.mav_type == mavlink2.MAV_PARAM_TYPE_INT32:
            value = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        return mavlink2.MAVLink_param_value_message(_wire_name(spec.name), value, spec.mav_type,
                                                    len(self.table), index)


def param_name(param_id: Any) -> str:
    """The name in a received ``param_id``: up to the first NUL, at most 16 characters."""
    if isinstance(param_id, (bytes, bytearray)):
        param_id = bytes(param_id).decode("utf-8", errors="replace")
    return str(param_id).split("\x00", 1)[0][:16]


def _wire_name(name: str) -> bytes:
    return name.encode("utf-8", errors="replace")[:16]
