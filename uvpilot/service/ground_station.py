"""A small ground-station client: upload a mission, arm, start, and watch it fly.

Used by ``uvpilot mission upload`` and by the demo. It talks to the daemon exactly
as QGroundControl or MAVProxy would: mission protocol, COMMAND_LONG with
COMMAND_ACK, and the telemetry the vehicle streams.
"""

from __future__ import annotations

import asyncio
import math
import sys
import time
from dataclasses import dataclass, field
from typing import Callable, TextIO

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.gcs_client import command_long, upload_mission, wait_heartbeat
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.signing import SigningPolicy
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.mission import Mission

__all__ = ["MissionProgress", "upload_and_start", "start_mission", "watch_mission", "announce_and_wait",
           "GCS_SYSTEM_ID"]

GCS_SYSTEM_ID = 255
_RESULT_NAMES = {v: k for k, v in vars(mavlink2).items() if k.startswith("MAV_RESULT_") and isinstance(v, int)}
_MISSION_RESULT_NAMES = {v: k for k, v in vars(mavlink2).items()
                         if k.startswith("MAV_MISSION_") and isinstance(v, int) and k != "MAV_MISSION_TYPE_ALL"
                         and not k.startswith("MAV_MISSION_TYPE")}


@dataclass
class MissionProgress:
    """What a ground station saw of a mission."""

    total_items: int
    reached: list[int] = field(default_factory=list)
    current_seq: int = 0
    completed: bool = False
    xtrack_m: float = math.nan
    xtrack_samples: list[float] = field(default_factory=list)
    sim_time_s: float = 0.0
    statustext: list[str] = field(default_factory=list)
    stopped: str = ""  # why the watch ended before the mission completed ("" when it completed)


async def start_mission(ep: MavlinkEndpoint, target_system: int, out: TextIO = sys.stdout) -> bool:
    """Arm, then MAV_CMD_MISSION_START; say what was refused."""
    for cmd, params, what in (
        (mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0), "arm"),
        (mavlink2.MAV_CMD_MISSION_START, (0, 0, 0, 0, 0, 0, 0), "mission start"),
    ):
        result = await _command_retrying(ep, target_system, cmd, params)
        if result != mavlink2.MAV_RESULT_ACCEPTED:
            print(f"{what}: refused ({_RESULT_NAMES.get(result, result)})", file=out)
            return False
    return True


async def _command_retrying(ep: MavlinkEndpoint, target_system: int, cmd: int, params: tuple[float, ...],
                            retry_for_s: float = 5.0, retry_period_s: float = 0.1) -> int:
    """TEMPORARILY_REJECTED (e.g. no navigation yet) is asked again every ``retry_period_s`` for
    ``retry_for_s``: the vehicle says "not yet", so the next try is worth making soon."""
    loop = asyncio.get_running_loop()
    give_up = loop.time() + retry_for_s
    while True:
        result = await command_long(ep, target_system, 1, cmd, params, timeout_s=0.5, retries=3)
        if result != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED or loop.time() >= give_up:
            return result
        await asyncio.sleep(retry_period_s)


async def watch_mission(ep: MavlinkEndpoint, progress: MissionProgress, *, wall_timeout_s: float,
                        sim_timeout_s: float = math.inf,
                        on_update: Callable[[MissionProgress], None] | None = None) -> MissionProgress:
    """Follow MISSION_CURRENT / MISSION_ITEM_REACHED / NAV_CONTROLLER_OUTPUT until complete or timeout."""
    deadline = time.monotonic() + wall_timeout_s
    next_update = 0.0
    while time.monotonic() < deadline and not progress.completed and progress.sim_time_s <= sim_timeout_s:
        msg = await ep.recv(timeout_s=0.5)
        if msg is None:
            continue
        t = msg.get_type()
        if t == "MISSION_ITEM_REACHED":
            if msg.seq not in progress.reached:
                progress.reached.append(msg.seq)
        elif t == "MISSION_CURRENT":
            progress.current_seq = msg.seq
            if msg.mission_state == mavlink2.MISSION_STATE_COMPLETE:
                progress.completed = True
        elif t == "NAV_CONTROLLER_OUTPUT":
            progress.xtrack_m = float(msg.xtrack_error)
            progress.xtrack_samples.append(progress.xtrack_m)
        elif t in ("ATTITUDE", "GLOBAL_POSITION_INT"):
            progress.sim_time_s = msg.time_boot_ms / 1000.0
        elif t == "STATUSTEXT":
            progress.statustext.append(msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace"))
        now = time.monotonic()
        if on_update is not None and now >= next_update:
            on_update(progress)
            next_update = now + 1.0
    if not progress.completed:
        progress.stopped = (f"{progress.sim_time_s:.1f} s simulated passed the mission's {sim_timeout_s:g} s"
                            if progress.sim_time_s > sim_timeout_s
                            else f"the wall-clock limit of {wall_timeout_s:g} s passed")
    return progress


async def upload_and_start(mission: Mission, url: str, *, target_system: int = 1, start: bool = False,
                           timeout_s: float = 10.0, out: TextIO | None = None,
                           signing_key: bytes | None = None, home_item: bool = True) -> int:
    """``uvpilot mission upload``: 0 when the upload (and the start, if asked) was accepted.

    It reports on ``out`` (None: the standard output at the time of the call). With
    ``signing_key`` every packet is signed (MAVLink 2, link id 0) and only signed ones are taken.
    ``home_item``: the vehicle keeps its home as item 0 (ArduPilot's convention), so the
    mission's home is sent first; False: PX4's, no home item.
    """
    out = out if out is not None else sys.stdout
    signing = SigningPolicy(signing_key, 0) if signing_key is not None else None
    ep = await open_endpoint(url, source_system=GCS_SYSTEM_ID, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER,
                             name="gcs-client", signing=signing)
    try:
        hb = await announce_and_wait(ep, target_system, timeout_s)
        if hb is None:
            print(f"no HEARTBEAT from system {target_system} on {url} within {timeout_s:g} s", file=out)
            return 1
        items = mission_to_items(mission, home_item=home_item)
        texts: list[str] = []
        result = await upload_mission(ep, items, target_system, 1, timeout_s=timeout_s, texts=texts)
        if result != mavlink2.MAV_MISSION_ACCEPTED:
            reasons = [t for t in texts if t.startswith("mission item ")]  # what the vehicle said of the item
            why = f" ({'; '.join(reasons)})" if reasons else ""
            print(f"upload refused: {_MISSION_RESULT_NAMES.get(result, result)}{why}", file=out)
            return 1
        print(f"uploaded {len(items)} items to system {target_system}", file=out)
        if start and not await start_mission(ep, target_system, out):
            return 1
        if start:
            print("mission started", file=out)
        return 0
    finally:
        ep.close()


#: how often :func:`announce_and_wait` repeats its HEARTBEAT while no answer has come
ANNOUNCE_PERIOD_S = 0.2


async def announce_and_wait(ep: MavlinkEndpoint, target_system: int, timeout_s: float):  # type: ignore[no-untyped-def]
    """A udpin vehicle only learns our address when we speak: send GCS heartbeats while waiting.

    A uvpilot vehicle answers a ground station it has not heard before with its HEARTBEAT at once,
    so each beat (every 0.2 s) is answered within a round trip once the vehicle is up.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0,
                                                   mavlink2.MAV_STATE_ACTIVE, 3))
        try:
            return await wait_heartbeat(ep, timeout_s=min(ANNOUNCE_PERIOD_S, max(0.05, deadline - time.monotonic())),
                                        system_id=target_system)
        except TimeoutError:
            continue
    return None
