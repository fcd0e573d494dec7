"""Ground-station helpers over real UDP loopback against a MissionServer run by a small task."""

from __future__ import annotations

import asyncio
import dataclasses

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.gcs_client import (
    MissionTransferError,
    clear_mission,
    command_long,
    download_mission,
    upload_mission,
    wait_heartbeat,
)
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import accept_item, items_to_route, mission_to_items, waypoint_seqs
from uvpilot.mavlink.mission_protocol import MissionProtocolParams, MissionServer
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.loading.missions import parse_mission

pytestmark = [pytest.mark.asyncio, pytest.mark.timeout(20)]

VEHICLE_ID = (1, 1)

MISSION_YAML = """
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4}
speed_mps: 1.5
waypoints:
  - [31.3001804, 121.4001050]
  - {lat_deg: 31.3007215, lon_deg: 121.4001050, speed_mps: 1.2}
  - [31.3007215, 121.4002311]
"""


class Vehicle:
    """A MissionServer and a COMMAND_LONG responder behind a udpout endpoint."""

    def __init__(self, ignore_first_commands: int = 0, answer_commands: bool = True) -> None:
        self.server = MissionServer(*VEHICLE_ID, accept_item)
        self.confirmations: list[int] = []
        self.ignore_first = ignore_first_commands
        self.answer_commands = answer_commands
        self.ep = None
        self.task: asyncio.Task | None = None

    async def start(self, gcs_port: int) -> None:
        self.ep = await open_endpoint(f"udpout:127.0.0.1:{gcs_port}", source_system=VEHICLE_ID[0],
                                      source_component=VEHICLE_ID[1], name="vehicle")
        self.task = asyncio.create_task(self._run(), name="test-vehicle")

    async def _run(self) -> None:
        loop = asyncio.get_running_loop()
        next_hb = 0.0
        while True:
            now = loop.time()
            if now >= next_hb:
                self.ep.send(mavlink2.MAVLink_heartbeat_message(
                    mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC, 0, 0,
                    mavlink2.MAV_STATE_STANDBY, 3))
                next_hb = now + 0.2
            msg = await self.ep.recv(0.02)
            now = loop.time()
            if msg is not None:
                for out in self.server.handle(msg, now, msg.get_srcSystem(), msg.get_srcComponent()):
                    self.ep.send(out)
                if msg.get_type() == "COMMAND_LONG":
                    self.confirmations.append(msg.confirmation)
                    if self.answer_commands and len(self.confirmations) > self.ignore_first:
                        self.ep.send(mavlink2.MAVLink_command_ack_message(
                            msg.command, mavlink2.MAV_RESULT_ACCEPTED, 0, 0,
                            msg.get_srcSystem(), msg.get_srcComponent()))
            for out in self.server.poll(now):
                self.ep.send(out)

    async def stop(self) -> None:
        if self.task is not None:
            self.task.cancel()
            await asyncio.gather(self.task, return_exceptions=True)
        if self.ep is not None:
            await self.ep.aclose()


async def _setup(**vehicle_kw: object):
    gcs = await open_endpoint("udpin:127.0.0.1:0", source_system=255, source_component=190, name="gcs")
    vehicle = Vehicle(**vehicle_kw)
    await vehicle.start(gcs.local_address[1])
    return gcs, vehicle


async def test_wait_heartbeat_and_timeout() -> None:
    gcs, vehicle = await _setup()
    try:
        hb = await wait_heartbeat(gcs, 2.0, system_id=1)
        assert hb.type == mavlink2.MAV_TYPE_SURFACE_BOAT and hb.get_srcSystem() == 1
        with pytest.raises(TimeoutError):
            await wait_heartbeat(gcs, 0.3, system_id=99)  # nobody is system 99
    finally:
        await vehicle.stop()
        await gcs.aclose()


async def test_upload_download_clear_over_udp() -> None:
    m = parse_mission(MISSION_YAML, "<gcs>")
    items = mission_to_items(m)
    gcs, vehicle = await _setup()
    try:
        await wait_heartbeat(gcs, 2.0, system_id=1)  # the GCS now knows where the vehicle is
        assert await upload_mission(gcs, items, *VEHICLE_ID, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert vehicle.server.items == tuple(items)
        route = items_to_route(vehicle.server.items, m.home.lat_deg, m.home.lon_deg, 1.0)
        assert route == dataclasses.replace(m.route(), mission_seq=waypoint_seqs(m))
        assert await download_mission(gcs, *VEHICLE_ID, timeout_s=10.0) == items
        assert await clear_mission(gcs, *VEHICLE_ID, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert vehicle.server.items == () and vehicle.server.revision == 2
        assert await download_mission(gcs, *VEHICLE_ID, timeout_s=10.0) == []
    finally:
        await vehicle.stop()
        await gcs.aclose()


async def test_rejected_upload_returns_the_vehicle_result() -> None:
    loiter = MissionItem(0, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_LOITER_UNLIM, 1, 1,
                         0.0, 0.0, 0.0, 0.0, 313000000, 1214000000, 0.0)
    gcs, vehicle = await _setup()
    try:
        await wait_heartbeat(gcs, 2.0)
        assert await upload_mission(gcs, [loiter], *VEHICLE_ID, timeout_s=10.0) == mavlink2.MAV_MISSION_UNSUPPORTED
        assert vehicle.server.items == ()
    finally:
        await vehicle.stop()
        await gcs.aclose()


async def test_download_failure_raises() -> None:
    gcs, vehicle = await _setup()
    # a vehicle that never answers: 0.05 s timeout and 2 retries give up after 3 x 0.05 = 0.15 s
    await vehicle.stop()
    try:
        with pytest.raises(MissionTransferError) as err:
            await download_mission(gcs, *VEHICLE_ID, timeout_s=5.0,
                                   params=MissionProtocolParams(timeout_s=0.05, retries=2))
        assert err.value.result == mavlink2.MAV_MISSION_OPERATION_CANCELLED
    finally:
        await gcs.aclose()


async def test_command_long_retries_with_increasing_confirmation() -> None:
    gcs, vehicle = await _setup(ignore_first_commands=2)
    try:
        await wait_heartbeat(gcs, 2.0)
        result = await command_long(gcs, *VEHICLE_ID, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, [1.0],
                                    timeout_s=0.2, retries=3)
        assert result == mavlink2.MAV_RESULT_ACCEPTED
        assert vehicle.confirmations == [0, 1, 2]  # two attempts ignored, the third acknowledged
    finally:
        await vehicle.stop()
        await gcs.aclose()


async def test_command_long_times_out_after_retries() -> None:
    gcs, vehicle = await _setup(answer_commands=False)
    try:
        await wait_heartbeat(gcs, 2.0)
        with pytest.raises(TimeoutError):
            await command_long(gcs, *VEHICLE_ID, mavlink2.MAV_CMD_MISSION_START, timeout_s=0.1, retries=2)
        await asyncio.sleep(0.05)
        assert vehicle.confirmations == [0, 1, 2]  # 1 + retries attempts
    finally:
        await vehicle.stop()
        await gcs.aclose()
