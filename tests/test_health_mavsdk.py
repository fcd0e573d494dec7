"""MAVSDK-Python's ``telemetry.health()`` and ``home()`` tell the truth about the daemon before arming.

MAVSDK reads is_global_position_ok from SYS_STATUS's GPS bit (present, enabled and
healthy), is_armable from the MAV_SYS_STATUS_PREARM_CHECK health bit, and
is_home_position_ok from HOME_POSITION having come. The daemon sets home from the SITL's
first position fix, the start of the mission's world: the interop home itself
(conftest.INTEROP_HOME_DEG), at the surface. Real daemon, SITL and libmavsdk on loopback.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest

from conftest import INTEROP_HOME_DEG, wait_vehicle_ready, write_global_mission

pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.action import ActionAsync  # noqa: E402
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(90)]


async def _health_when(tel: TelemetryAsync, pred, timeout_s: float):  # type: ignore[no-untyped-def]
    """The first health report for which ``pred`` holds (None if none within ``timeout_s``)."""
    async def first():  # type: ignore[no-untyped-def]
        async for h in tel.subscribe_health():
            if pred(h):
                return h
        return None

    try:
        return await asyncio.wait_for(first(), timeout_s)
    except asyncio.TimeoutError:
        return None


async def test_before_arming_mavsdk_sees_home_a_global_position_and_an_armable_vehicle(make_stack, tmp_path: Path):
    mission, _ = write_global_mission(tmp_path, [(25.0, 0.0)])
    stack = make_stack(mission, lockstep=True, path="straight")
    assert await asyncio.to_thread(wait_vehicle_ready, stack.gcs_port), stack.logs()
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpout://127.0.0.1:{stack.gcs_port}")
        system = await sdk.first_autopilot(20.0)
        assert system is not None, stack.logs()
        tel, action = TelemetryAsync(system), ActionAsync(system)
        try:
            ready = await _health_when(tel, lambda h: h.is_global_position_ok and h.is_home_position_ok
                                       and h.is_armable, 15.0)
            assert ready is not None, stack.logs()
            assert ready.is_local_position_ok  # MAVSDK reads it from the same GPS bit
            assert ready.is_gyrometer_calibration_ok and ready.is_accelerometer_calibration_ok
            assert not await tel.armed()
            home = await tel.home()
            lat0, lon0 = INTEROP_HOME_DEG
            # the first fix is the SITL's start, (0, 0) about home: 1e-7 deg of MAVLink's degE7 is 0.011 m
            assert abs(home.latitude_deg - lat0) <= 1e-7 and abs(home.longitude_deg - lon0) <= 1e-7, home
            assert abs(home.relative_altitude_m) <= 1e-3 and abs(home.absolute_altitude_m) <= 1e-3, home
            await action.arm()  # the pre-arm bit said it would be accepted: raises ActionError unless it is
        finally:
            for plugin in (tel, action):
                plugin.destroy()
    assert stack.stop() == (0, 0), stack.logs()
