"""MAVSDK-Python 4.x (the real libmavsdk it bundles) flies a mission_raw upload through the daemon.

The daemon runs with ``gcs.mode_encoding: px4``: its HEARTBEAT says MAV_AUTOPILOT_GENERIC,
which MAVSDK decodes as PX4 custom modes, so HOLD is reported as AUTO.LOITER (MAVSDK
``HOLD``) and AUTO as AUTO.MISSION (MAVSDK ``MISSION``). MAVSDK's start sends
DO_SET_MODE(main 4, sub 4), which the daemon reads as PX4's AUTO.MISSION. MAVSDK sends no
home item for a MAV_AUTOPILOT_GENERIC vehicle (PX4's mission convention), which is what
``px4`` expects; with the default ``ardupilot`` item 0 is ArduPilot's home, so a mission
without one is refused, and one with it flies.
"""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import INTEROP_HOME_DEG, wait_vehicle_ready, write_global_mission

pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync, MissionRawError, MissionRawResult  # noqa: E402,E501
from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(90)]


#: two legs: 25 m north, then 20.6 m on to N 45 m, E 5 m (about 30 s at 1.5 m/s)
WAYPOINTS_NE = [(25.0, 0.0), (45.0, 5.0)]


def _items(waypoints_deg: list[tuple[float, float]], home: bool = False) -> list[MissionItem]:
    """MAVSDK raw items: NAV_WAYPOINTs in the relative-altitude global frame, 3 m acceptance radius.

    ``home``: ArduPilot's item 0 first, the home in MAV_FRAME_GLOBAL (as Mission Planner sends it).
    """
    lat0, lon0 = INTEROP_HOME_DEG
    first = [MissionItem(seq=0, frame=mavlink2.MAV_FRAME_GLOBAL, command=mavlink2.MAV_CMD_NAV_WAYPOINT, current=1,
                         autocontinue=1, param1=0.0, param2=0.0, param3=0.0, param4=0.0, x=int(round(lat0 * 1e7)),
                         y=int(round(lon0 * 1e7)), z=0.0, mission_type=mavlink2.MAV_MISSION_TYPE_MISSION)] * home
    return first + [MissionItem(seq=i, frame=mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                command=mavlink2.MAV_CMD_NAV_WAYPOINT, current=int(i == 0), autocontinue=1,
                                param1=0.0, param2=3.0, param3=0.0, param4=float("nan"),
                                x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=0.0,
                                mission_type=mavlink2.MAV_MISSION_TYPE_MISSION)
                    for i, (lat, lon) in enumerate(waypoints_deg, start=int(home))]


async def _until(pred, timeout_s: float, poll_s: float = 0.1) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pred():
            return True
        await asyncio.sleep(poll_s)
    return pred()


async def _fly(stack, waypoints_deg: list[tuple[float, float]],  # type: ignore[no-untyped-def]
               shown_when_started: FlightMode, home: bool = False
               ) -> tuple[list[FlightMode], list[tuple[int, int]], bool]:
    """Connect, upload with mission_raw, arm, start, wait until finished; the modes and progress MAVSDK saw."""
    assert await asyncio.to_thread(wait_vehicle_ready, stack.gcs_port), stack.logs()
    modes: list[FlightMode] = []
    progress: list[tuple[int, int]] = []
    total = len(waypoints_deg) + home  # MAVSDK counts the items it uploaded, the home item too

    async def record_modes(tel: TelemetryAsync) -> None:
        async for m in tel.subscribe_flight_mode():
            if not modes or modes[-1] != m:
                modes.append(m)

    async def record_progress(mr: MissionRawAsync) -> None:
        async for p in mr.subscribe_mission_progress():
            progress.append((p.current, p.total))

    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpout://127.0.0.1:{stack.gcs_port}")
        system = await sdk.first_autopilot(20.0)
        assert system is not None, stack.logs()
        assert await system.get_system_id() == 1
        tel, mr, action = TelemetryAsync(system), MissionRawAsync(system), ActionAsync(system)
        tasks = [asyncio.create_task(record_modes(tel)), asyncio.create_task(record_progress(mr))]
        try:
            assert await _until(lambda: bool(modes), 10.0), stack.logs()
            pos = await tel.position()  # GLOBAL_POSITION_INT: the SITL starts at home
            lat0, lon0 = INTEROP_HOME_DEG
            assert abs(pos.latitude_deg - lat0) < 1e-6 and abs(pos.longitude_deg - lon0) < 1e-6  # 0.11 m
            if home:  # ArduPilot's convention: without the home item 0 the upload is refused, nothing dropped
                with pytest.raises(MissionRawError, match="UNSUPPORTED"):
                    await mr.upload_mission(_items(waypoints_deg))
            assert await mr.upload_mission(_items(waypoints_deg, home)) == MissionRawResult.SUCCESS
            await action.arm()  # raises ActionError unless the daemon's COMMAND_ACK is ACCEPTED
            await mr.start_mission()  # DO_SET_MODE(AUTO.MISSION); raises MissionRawError unless accepted
            assert await _until(lambda: shown_when_started in modes[1:] or modes == [shown_when_started], 5.0), \
                (modes, stack.logs())
            done = await _until(lambda: progress[-1:] == [(total, total)], 60.0)
            assert done, (progress, modes, stack.logs())
            finished = False
            for _ in range(30):  # its own view, which may trail the progress callback by a message
                if finished := await mr.is_mission_finished():
                    break
                await asyncio.sleep(0.1)
            await asyncio.sleep(1.5)  # more than one HEARTBEAT period: the mode after completion has arrived
        finally:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            for plugin in (tel, mr, action):
                plugin.destroy()
    return modes, progress, finished


async def test_with_px4_encoding_mavsdk_flies_the_mission_and_shows_hold_mission_hold(make_stack, tmp_path: Path):
    mission, waypoints_deg = write_global_mission(tmp_path, WAYPOINTS_NE)
    stack = make_stack(mission, lockstep=True, path="straight", mode_encoding="px4")
    modes, progress, finished = await _fly(stack, waypoints_deg, FlightMode.MISSION)
    # HOLD (AUTO.LOITER), MISSION (AUTO.MISSION) once started, HOLD after the last waypoint; nothing else
    assert modes == [FlightMode.HOLD, FlightMode.MISSION, FlightMode.HOLD], modes
    # 0/2 flying to the first waypoint, 1/2 to the second, 2/2 finished; no step back to 0 after the end
    assert progress[-3:] == [(0, 2), (1, 2), (2, 2)] and finished, progress
    assert stack.stop() == (0, 0), stack.logs()


async def test_with_the_default_encoding_mavsdk_still_flies_but_cannot_name_the_mode(make_stack, tmp_path: Path):
    # Rover's numbers (< 2**16) are PX4 main mode 0 to MAVSDK: no name. The start is still
    # understood, because requests are decoded in both encodings whatever the setting. The
    # mission needs ArduPilot's home item 0, which MAVSDK does not add by itself here.
    mission, waypoints_deg = write_global_mission(tmp_path, WAYPOINTS_NE)
    stack = make_stack(mission, lockstep=True, path="straight")
    modes, progress, finished = await _fly(stack, waypoints_deg, FlightMode.UNKNOWN, home=True)
    assert modes == [FlightMode.UNKNOWN], modes
    assert progress[-1] == (3, 3) and finished, progress  # home and two waypoints, all done
    assert stack.stop() == (0, 0), stack.logs()
