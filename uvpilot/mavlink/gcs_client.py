"""Ground-station helpers over a :class:`~uvpilot.mavlink.transport.MavlinkEndpoint`.

Mission upload/download/clear (driving a :class:`MissionClient` with the event
loop's clock), COMMAND_LONG with retries, and waiting for a HEARTBEAT. Used by
the ``uvpilot mission`` command and by tests that play the ground station.

While a helper runs it reads the endpoint's receive queue itself; messages it
has no use for are discarded, so run one helper at a time per endpoint.

References
----------
MAVLink mission protocol, https://mavlink.io/en/services/mission.html;
command protocol, https://mavlink.io/en/services/command.html
"""

from __future__ import annotations

import asyncio
from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import UvpilotError
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_protocol import MissionClient, MissionProtocolParams
from uvpilot.mavlink.statustext import StatusTextReader
from uvpilot.mavlink.transport import MavlinkEndpoint

__all__ = [
    "MissionTransferError",
    "upload_mission",
    "download_mission",
    "clear_mission",
    "command_long",
    "wait_heartbeat",
]

_DEFAULT_TIMEOUT_S = 60.0


class MissionTransferError(UvpilotError, RuntimeError):
    """A mission operation ended with a MAV_MISSION_RESULT other than ACCEPTED (``result``)."""

    def __init__(self, operation: str, result: int) -> None:
        entry = mavlink2.enums["MAV_MISSION_RESULT"].get(result)
        name = entry.name if entry is not None else str(result)
        super().__init__(f"mission {operation} failed: {name}")
        self.operation = operation
        self.result = result


def _client(ep: MavlinkEndpoint, target_system: int, target_component: int,
            params: MissionProtocolParams) -> MissionClient:
    return MissionClient(target_system, target_component, params,
                         system_id=ep.source_system, component_id=ep.source_component)


async def _drive(ep: MavlinkEndpoint, client: MissionClient, start: list[mavlink2.MAVLink_message],
                 timeout_s: float, texts: list[str] | None = None) -> int:
    """Run a started MissionClient to completion; returns its result."""
    loop = asyncio.get_running_loop()
    give_up = loop.time() + timeout_s
    reader = StatusTextReader()
    for m in start:
        ep.send(m)
    while not client.done:
        now = loop.time()
        if now >= give_up:
            raise TimeoutError(f"mission {client.operation} did not finish within {timeout_s:g} s")
        wake = client.next_deadline_s
        wake = give_up if wake is None else min(wake, give_up)
        msg = await ep.recv(max(0.0, wake - now))
        now = loop.time()
        if msg is not None and texts is not None and msg.get_type() == "STATUSTEXT" \
                and msg.get_srcSystem() == client.target_system:
            if (text := reader.feed(msg)) is not None:
                texts.append(text)
        if msg is not None:
            for out in client.handle(msg, now):
                ep.send(out)
        for out in client.poll(now):
            ep.send(out)
    assert client.result is not None
    return client.result


async def upload_mission(ep: MavlinkEndpoint, items: Sequence[MissionItem], target_system: int,
                         target_component: int, timeout_s: float = _DEFAULT_TIMEOUT_S,
                         params: MissionProtocolParams = MissionProtocolParams(),
                         texts: list[str] | None = None) -> int:
    """Upload ``items``; returns the vehicle's MAV_MISSION_RESULT.

    MAV_MISSION_OPERATION_CANCELLED means the vehicle stopped answering (after
    the protocol's retries). Raises TimeoutError if ``timeout_s`` passes first.
    ``texts``, when given, receives the vehicle's STATUSTEXTs of the upload, whole (a
    refusal's reason: which item, and why).
    """
    client = _client(ep, target_system, target_component, params)
    start = client.start_upload(items, asyncio.get_running_loop().time())
    return await _drive(ep, client, start, timeout_s, texts)


async def download_mission(ep: MavlinkEndpoint, target_system: int, target_component: int,
                           timeout_s: float = _DEFAULT_TIMEOUT_S,
                           params: MissionProtocolParams = MissionProtocolParams()) -> list[MissionItem]:
    """Download the vehicle's mission.

    Raises
    ------
    MissionTransferError
        If the download ended with a result other than ACCEPTED.
    TimeoutError
        If ``timeout_s`` passes first.
    """
    client = _client(ep, target_system, target_component, params)
    start = client.start_download(asyncio.get_running_loop().time())
    result = await _drive(ep, client, start, timeout_s)
    if result != mavlink2.MAV_MISSION_ACCEPTED:
        raise MissionTransferError("download", result)
    return list(client.items)


async def clear_mission(ep: MavlinkEndpoint, target_system: int, target_component: int,
                        timeout_s: float = _DEFAULT_TIMEOUT_S,
                        params: MissionProtocolParams = MissionProtocolParams()) -> int:
    """Clear the vehicle's mission; returns its MAV_MISSION_RESULT."""
    client = _client(ep, target_system, target_component, params)
    start = client.start_clear(asyncio.get_running_loop().time())
    return await _drive(ep, client, start, timeout_s)


async def command_long(ep: MavlinkEndpoint, target_system: int, target_component: int, command: int,
                       params: Sequence[float] = (), timeout_s: float = 0.5, retries: int = 3) -> int:
    """Send COMMAND_LONG and wait for its COMMAND_ACK; returns the MAV_RESULT.

    The command is resent up to ``retries`` times, ``confirmation`` counting
    the resends (0, 1, 2 ...), each after ``timeout_s`` without an answer. An
    ack matches by command id and by coming from ``target_system``. After
    MAV_RESULT_IN_PROGRESS the command is not resent; each progress ack
    extends the wait, by ``timeout_s`` times the attempts (as MAVSDK does),
    until the final result.

    Raises
    ------
    ValueError
        More than 7 params.
    TimeoutError
        No acknowledgement after all the attempts.
    """
    p = [float(v) for v in params]
    if len(p) > 7:
        raise ValueError(f"COMMAND_LONG takes at most 7 params, got {len(p)}")
    p += [0.0] * (7 - len(p))
    loop = asyncio.get_running_loop()
    for confirmation in range(min(retries, 255) + 1):
        ep.send(mavlink2.MAVLink_command_long_message(target_system, target_component, command,
                                                      confirmation, *p))
        deadline = loop.time() + timeout_s
        in_progress = False
        while True:
            remaining = deadline - loop.time()
            if remaining <= 0:
                break
            msg = await ep.recv(remaining)
            if msg is None or msg.get_type() != "COMMAND_ACK" or msg.command != command:
                continue
            if msg.get_srcSystem() != target_system:
                continue
            if getattr(msg, "target_system", 0) not in (0, ep.source_system):
                continue  # an ack meant for another ground station
            if msg.result == mavlink2.MAV_RESULT_IN_PROGRESS:
                in_progress = True
                deadline = loop.time() + timeout_s * (min(retries, 255) + 1)
                continue
            return int(msg.result)
        if in_progress:
            break  # the vehicle took it; resending would start it again
    raise TimeoutError(f"no COMMAND_ACK for command {command} from system {target_system}")


async def wait_heartbeat(ep: MavlinkEndpoint, timeout_s: float,
                         system_id: int | None = None) -> mavlink2.MAVLink_heartbeat_message:
    """The next HEARTBEAT (from ``system_id`` if given).

    Raises
    ------
    TimeoutError
        If none arrives within ``timeout_s``.
    """
    loop = asyncio.get_running_loop()
    deadline = loop.time() + timeout_s
    while True:
        remaining = deadline - loop.time()
        if remaining <= 0:
            raise TimeoutError(f"no HEARTBEAT within {timeout_s:g} s")
        msg = await ep.recv(remaining)
        if msg is None or msg.get_type() != "HEARTBEAT":
            continue
        if system_id is None or msg.get_srcSystem() == system_id:
            return msg
