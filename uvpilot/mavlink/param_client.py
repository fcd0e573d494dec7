"""The ground station's side of the parameter protocol over a :class:`~uvpilot.mavlink.transport.MavlinkEndpoint`.

:func:`fetch_params` downloads every parameter (PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index
for any the stream lost, as MAVProxy and MAVSDK do); :func:`set_param` sets one and waits for the
PARAM_VALUE that says the value in force, with the reason of a refusal (the vehicle's STATUSTEXT
``param: ...``). Values are sent as REAL32, which carries any parameter (an INT32 one as its whole
number, as ArduPilot takes it). An INT32 value received is decoded C-cast when it is a whole float,
else bytewise (a small integer's bytes are a denormal float, never a whole one).

While a helper runs it reads the endpoint's queue itself; run one at a time per endpoint.
"""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.transport import MavlinkEndpoint

__all__ = ["ParamInfo", "SetResult", "fetch_params", "set_param", "decode_value"]

_INT32 = mavlink2.MAV_PARAM_TYPE_INT32
#: after a refusal's first message, how long its STATUSTEXT may take to follow, s
_REFUSAL_TAIL_S = 0.3


@dataclass(frozen=True)
class ParamInfo:
    value: float
    param_type: int
    index: int


@dataclass(frozen=True)
class SetResult:
    accepted: bool
    value: float | None  # what the vehicle says is in force (None: it never answered)
    reason: str = ""


def decode_value(msg: mavlink2.MAVLink_param_value_message) -> float:
    """A PARAM_VALUE's value: an INT32's integer whichever of the two encodings the vehicle uses."""
    v = float(msg.param_value)
    if int(msg.param_type) == _INT32 and v != int(v):
        return float(struct.unpack("<i", struct.pack("<f", v))[0])
    return v


def _param_id(msg: mavlink2.MAVLink_message) -> str:
    return str(msg.param_id).split("\x00", 1)[0]


async def fetch_params(ep: MavlinkEndpoint, target_system: int, target_component: int = 1,
                       timeout_s: float = 10.0) -> dict[str, ParamInfo]:
    """Every parameter of the vehicle, in index order; TimeoutError when some never came."""
    ep.send(mavlink2.MAVLink_param_request_list_message(target_system, target_component))
    got: dict[int, tuple[str, ParamInfo]] = {}
    count: int | None = None
    deadline = time.monotonic() + timeout_s
    while count is None or len(got) < count:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError(f"{len(got)} of {count if count is not None else '?'} parameters came within "
                               f"{timeout_s:g} s")
        msg = await ep.recv(timeout_s=min(0.5, left))
        if msg is None:  # quiet: ask for what is missing, by index
            if count is not None:
                for i in sorted(set(range(count)) - set(got))[:10]:
                    ep.send(mavlink2.MAVLink_param_request_read_message(target_system, target_component, b"", i))
            else:
                ep.send(mavlink2.MAVLink_param_request_list_message(target_system, target_component))
            continue
        if msg.get_type() != "PARAM_VALUE" or msg.get_srcSystem() != target_system:
            continue
        count = int(msg.param_count)
        got[int(msg.param_index)] = (_param_id(msg), ParamInfo(decode_value(msg), int(msg.param_type),
                                                                int(msg.param_index)))
    return dict(got[i] for i in sorted(got))


async def set_param(ep: MavlinkEndpoint, target_system: int, name: str, value: float, target_component: int = 1,
                    timeout_s: float = 3.0, attempts: int = 3) -> SetResult:
    """Set ``name``; accepted when the vehicle's PARAM_VALUE says ``value`` (as float32) is in force.

    A refusal is answered with the unchanged value (or, for an unknown name, a PARAM_ERROR alone)
    and a STATUSTEXT; its text (chunks joined) is the reason.
    """
    wanted = struct.unpack("<f", struct.pack("<f", value))[0]
    for _ in range(attempts):
        ep.send(mavlink2.MAVLink_param_set_message(target_system, target_component, name.encode(), value,
                                                   mavlink2.MAV_PARAM_TYPE_REAL32))
        deadline = time.monotonic() + timeout_s
        answered: float | None = None
        refused = False
        texts: dict[int, str] = {}
        while (left := deadline - time.monotonic()) > 0:
            msg = await ep.recv(timeout_s=left)
            if msg is None or msg.get_srcSystem() != target_system:
                continue
            mtype = msg.get_type()
            if mtype == "PARAM_VALUE" and _param_id(msg) == name:
                answered = decode_value(msg)
                if answered == wanted:
                    return SetResult(True, answered)
                refused = True
            elif mtype == "PARAM_ERROR" and _param_id(msg) == name:
                refused = True
            elif mtype == "STATUSTEXT" and (msg.text.startswith("param:") or msg.id in texts):
                texts[msg.id] = texts.get(msg.id, "") + msg.text
            if refused:  # the rest of the answer (the STATUSTEXT's chunks) follows at once
                deadline = min(deadline, time.monotonic() + _REFUSAL_TAIL_S)
        if refused:
            reason = " ".join(texts.values()) or "refused"
            return SetResult(False, answered, reason)
    return SetResult(False, None, f"no answer within {attempts} x {timeout_s:g} s")
