"""MAVSDK-Python's param plugin (the real libmavsdk) gets, sets and downloads the daemon's parameters.

The daemon presents itself as PX4 (``gcs.mode_encoding: px4``, as tests/test_interop_mavsdk.py), so
its INT32 values travel bytewise, which is what MAVSDK reads from an autopilot that is not ArduPilot.
"""

from __future__ import annotations

import asyncio
import struct
import time
from pathlib import Path

import pytest

from conftest import wait_vehicle_ready, write_global_mission
from test_params_mavlink import Gcs, _table

pytest.importorskip("mavsdk.asyncio")
from mavsdk.asyncio import ComponentType, Configuration, Mavsdk  # noqa: E402
from mavsdk.asyncio.plugins.param import ParamAsync  # noqa: E402
from mavsdk.plugins.param import ParamError  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(120)]


async def test_mavsdk_param_plugin_get_set_and_get_all_params(make_stack, tmp_path: Path) -> None:
    mission, _ = write_global_mission(tmp_path, [(30.0, 0.0)])
    stack = make_stack(mission, lockstep=False, state_dir=tmp_path / "state", mode_encoding="px4")
    assert await asyncio.to_thread(wait_vehicle_ready, stack.gcs_port), stack.logs()
    table, values = _table(stack)
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as sdk:
        await sdk.add_any_connection(f"udpout://127.0.0.1:{stack.gcs_port}")
        system = await sdk.first_autopilot(20.0)
        assert system is not None, stack.logs()
        param = ParamAsync(system)
        t0 = time.monotonic()
        every = await param.get_all_params()
        took_s = time.monotonic() - t0
        print(f"MAVSDK get_all_params: {len(every.int_params)} int + {len(every.float_params)} float "
              f"in {took_s:.3f} s")
        floats = {p.name: p.value for p in every.float_params}
        ints = {p.name: p.value for p in every.int_params}
        assert set(floats) | set(ints) == set(values)
        assert set(ints) == {s.name for s in table.specs if s.choices}
        assert all(ints[n] == int(values[n]) for n in ints), ints
        assert all(floats[n] == pytest.approx(values[n], rel=1e-6) for n in floats)
        assert took_s < 10.0

        assert await param.get_param_float("ALOS_KAPPA") == pytest.approx(2.1)
        await param.set_param_float("ALOS_KAPPA", 3.25)
        assert await param.get_param_float("ALOS_KAPPA") == 3.25
        assert await param.get_param_int("FS_GCS_ACTION") == 0
        await param.set_param_int("FS_GCS_ACTION", 1)  # return
        assert await param.get_param_int("FS_GCS_ACTION") == 1
        with pytest.raises(ParamError):
            await param.set_param_float("ALOS_KAPPA", -1.0)  # refused: the value stays
        assert await param.get_param_float("ALOS_KAPPA") == 3.25
    gcs = Gcs(stack.gcs_port)  # a second, plain client sees what MAVSDK set
    try:
        gcs.read("FS_GCS_ACTION")
        m = gcs.value_of("FS_GCS_ACTION")
        assert m is not None and struct.unpack("<i", struct.pack("<f", m.param_value))[0] == 1  # bytewise
    finally:
        gcs.close()
