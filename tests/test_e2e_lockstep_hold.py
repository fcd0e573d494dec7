"""In lockstep, HOLD does not freeze the world: the SITL keeps stepping with the daemon's neutral demands.

A real SITL and daemon on loopback in lockstep fly the lake survey; the ground station pauses it
(MAV_CMD_DO_PAUSE_CONTINUE 0, HOLD). Before the fix the world stopped at the pause: GLOBAL_POSITION_INT
went on reporting the speed the boat had while its position and time_boot_ms never changed. Now
simulated time goes on and the boat coasts, slowing under its hull drag with the thrust neutral, and a
continue (1) resumes the mission. The lake's current is 0.25 m/s: with the thrust neutral the boat ends
drifting with the water at about that speed. Bounds, not a wall-clock race: the test waits (with a deadline) for
the simulated time to pass a mark.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.geo import ned_from_geodetic
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import command_long, upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import announce_and_wait, start_mission

pytestmark = [pytest.mark.asyncio]

ROOT = Path(__file__).resolve().parents[1]


async def _positions_for(ep, span_ms: int, wall_s: float = 60.0) -> list[tuple[int, float, float, float]]:  # type: ignore[no-untyped-def]
    """(time_boot_ms, lat, lon, ground speed) of every GLOBAL_POSITION_INT from the next one received until
    simulated time has gone ``span_ms`` past it."""
    import asyncio

    loop = asyncio.get_running_loop()
    deadline = loop.time() + wall_s
    out: list[tuple[int, float, float, float]] = []
    while loop.time() < deadline:
        msg = await ep.recv(max(0.0, min(0.5, deadline - loop.time())))
        if msg is None or msg.get_type() != "GLOBAL_POSITION_INT" or msg.get_srcSystem() != 1:
            continue
        out.append((int(msg.time_boot_ms), msg.lat * 1e-7, msg.lon * 1e-7, math.hypot(msg.vx, msg.vy) / 100.0))
        if msg.time_boot_ms >= out[0][0] + span_ms:
            return out
    raise AssertionError(f"simulated time did not go {span_ms} ms on (last {out[-1][0] if out else None} ms): "
                         "the world froze")


async def test_hold_in_lockstep_lets_the_world_run_and_the_boat_coast(make_stack):
    mpath = ROOT / "missions/lake-survey.yaml"
    stack = make_stack(mpath, lockstep=True, path="straight")
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, stack.logs()
        items = mission_to_items(load_mission(mpath))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1), stack.logs()
        flying = await _positions_for(ep, 20_000)                       # 20 s of the survey
        assert flying[-1][3] > 1.0, flying[-1]                            # under way (1.5 m/s cruise)
        assert await command_long(ep, 1, 1, mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, (0,)) == \
            mavlink2.MAV_RESULT_ACCEPTED
        paused = await _positions_for(ep, 30_000)       # 30 s simulated in HOLD
        t0, lat0, lon0, v0 = paused[0]
        t1, lat1, lon1, v1 = paused[-1]
        n, e = ned_from_geodetic(lat1, lon1, lat0, lon0)
        assert t1 - t0 >= 30_000                                          # the world ran on
        assert math.hypot(float(n), float(e)) > 1.0                       # the boat coasted on, not frozen
        assert abs(v1 - 0.25) < 0.05, (v0, v1)                            # drifting with the 0.25 m/s current
        assert math.hypot(float(n), float(e)) > 0.8 * 0.25 * (t1 - t0) / 1000.0
        assert await command_long(ep, 1, 1, mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, (1,)) == \
            mavlink2.MAV_RESULT_ACCEPTED
        resumed = await _positions_for(ep, 20_000)
        assert resumed[-1][3] > 1.0, resumed[-1]                          # under way again
    finally:
        ep.close()
    assert stack.stop() == (0, 0), stack.logs()
