"""Thesis 5.3.1 scenario 1 over MAVLink: `uvpilot sitl --world` (three fixed-wings, lockstep) and three daemons,
each member in FOLLOW, the leader flying the formation's given speed and turn rate, the followers hearing it
only as GLOBAL_POSITION_INT and ATTITUDE on their peer links: the trajectories of the in-process run
(uvpilot.sitl.world.run_fleet), to the bit, through the obstacle's encounter at about 71 s.

ArduPlane has no FOLLOW mode; a fixed-wing's FOLLOW is asked for in PX4's form (AUTO.FOLLOW_TARGET,
DO_SET_MODE p2 = 4, p3 = 8) and shown as ArduPlane's GUIDED (15) in the HEARTBEAT (uvpilot/vehicles/modes.py).
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.fleet import load_fleet
from uvpilot.mavlink.gcs_client import command_long
from uvpilot.shipped import mission_file
from uvpilot.sitl.world import run_fleet
from uvpilot.vehicles.modes import Mode, decode_set_mode, encode_custom_mode
from uvpilot.vehicles.registry import vehicle_kind

from conftest import FleetWorld

CUSTOM = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
SET_MODE = mavlink2.MAV_CMD_DO_SET_MODE
OK = mavlink2.MAV_RESULT_ACCEPTED
PX4_AUTO, PX4_FOLLOW_TARGET = 4, 8
SECONDS = 90.0   # through the encounter (about 71 s), in a test's time


def test_a_fixedwing_s_follow_is_px4_s_follow_target_shown_as_guided() -> None:
    modes = vehicle_kind("fixedwing").modes
    assert decode_set_mode(CUSTOM, PX4_AUTO, PX4_FOLLOW_TARGET, modes) == Mode.FOLLOW
    assert decode_set_mode(CUSTOM, 15, 0, modes) == Mode.GUIDED           # 15 asked for is GUIDED
    assert encode_custom_mode(Mode.FOLLOW, "ardupilot", modes) == 15      # FOLLOW shown as the firmware's mode
    assert encode_custom_mode(Mode.FOLLOW, "px4", modes) == (PX4_FOLLOW_TARGET << 24) | (PX4_AUTO << 16)
    assert decode_set_mode(CUSTOM, 6, 0, modes) is None                   # Rover's FOLLOW is not ArduPlane's


def _config(name: str, sysid: int, ports: dict[str, tuple[int, int, int]], fleet: Path, log_dir: Path) -> str:
    ap, gcs, listen = ports[name]
    peers = ", ".join(f'"udpout:127.0.0.1:{p[2]}"' for n, p in ports.items() if n != name)
    return f"""vehicle: fixedwing
airframe: thesis-5.3
system_id: {sysid}
autopilot: {{url: "udpin:127.0.0.1:{ap}", heartbeat_timeout_s: 3}}
gcs: {{url: "udpin:127.0.0.1:{gcs}", heartbeat_timeout_s: 5}}
loop: {{rate_hz: 50, lockstep: true}}
speed_mps: 139
control: {{law: fw-mrac}}
log: {{dir: "{log_dir}"}}
formation: {{fleet: "{fleet}", member: {name}, listen: "udpin:127.0.0.1:{listen}", peers: [{peers}], frame_wait_s: 5}}
"""


async def _until_accepted(ep, sysid: int, cmd: int, params: tuple[float, ...]) -> int:  # type: ignore[no-untyped-def]
    r = -1
    for _ in range(20):  # retried while the vehicle says not yet (no origin yet)
        r = await command_long(ep, sysid, 1, cmd, params, timeout_s=0.5, retries=3)
        if r != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED:
            return r
        await asyncio.sleep(0.5)
    return r


@pytest.mark.slow
@pytest.mark.asyncio
async def test_scenario1_over_mavlink_is_the_in_process_formation_to_the_bit(tmp_path: Path) -> None:
    text = mission_file("thesis/formation-s1").read_text(encoding="utf-8")
    fleet_path = tmp_path / "formation-s1.yaml"
    fleet_path.write_text(text.replace("duration_s: 250", f"duration_s: {SECONDS:g}"))
    fleet = load_fleet(fleet_path)
    local = run_fleet(fleet)
    texts: list[str] = []

    def config_for(m, ports, log_dir):  # type: ignore[no-untyped-def]
        return _config(m.name, m.system_id, ports, fleet_path, log_dir)

    async with FleetWorld(tmp_path, fleet_path, fleet, config_for) as world:
        eps, logs = world.eps, world.logs
        # every aircraft armed first (an armed aircraft that flies nothing answers no frame: the world waits
        # at t = 0), then each put in FOLLOW at that same frame, the leader first
        for ep, m in zip(eps, fleet.members):
            r = await _until_accepted(ep, m.system_id, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, (1, 0, 0, 0, 0, 0, 0))
            assert r == OK, logs()
        for ep, m in zip(eps, fleet.members):
            r = await _until_accepted(ep, m.system_id, SET_MODE, (CUSTOM, PX4_AUTO, PX4_FOLLOW_TARGET, 0, 0, 0, 0))
            assert r == OK, logs()
        t_s, deadline = 0.0, asyncio.get_running_loop().time() + 600.0
        while t_s < SECONDS + 1.0 and asyncio.get_running_loop().time() < deadline:
            msg = await eps[0].recv(timeout_s=0.5)
            if msg is None:
                continue
            if msg.get_type() == "GLOBAL_POSITION_INT":
                t_s = msg.time_boot_ms / 1000.0
            elif msg.get_type() == "STATUSTEXT":
                texts.append(msg.text)
        assert t_s >= SECONDS + 1.0, logs()
    assert world.codes == [0] * len(world.procs), world.logs()
    assert not any("formation" in t for t in texts), texts   # nobody fell silent, held or was lost
    for m in fleet.members:
        over = world.truth(m.name)
        mine = local.runs[m.name].trace
        n = len(mine)
        assert len(over) >= n == int(SECONDS / 0.02), (m.name, len(over), n)   # one row per step
        for col in ("t_s", "north_m", "east_m", "up_m", "course_rad", "airspeed_mps", "phi_rad", "aileron_rad"):
            assert np.array_equal(over.column(col)[:n], mine.column(col)[:n]), (m.name, col)
    assert local.obstacle is not None and 69.0 < local.obstacle.t_s < 73.0   # the encounter is inside the run
