"""Ground-station commands against a real ``uvpilot run`` + ``uvpilot sitl --lockstep``.

Each command is sent once (no retry, so a slow answer cannot hide behind a resend)
and its COMMAND_ACK must arrive within 0.5 s with the honest result. The vessel is
the thesis-3.1 USV in still water (no current, no waves), so its speed over ground
is its surge speed and a target is reached only by steering to it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.geo import geodetic_from_ned
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import home_position_item
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import announce_and_wait
from uvpilot.vehicles.modes import Mode

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]

HOME_LAT, HOME_LON = 31.3, 121.4
SIM_MISSION = f"""
vehicle: usv
vessel: thesis-3.1
home: {{lat_deg: {HOME_LAT}, lon_deg: {HOME_LON}}}
speed_mps: 1.5
waypoints: [[10, 0]]
sim: {{duration_s: 3000, start: {{north_m: 0, east_m: 0}}}}
"""
ACK_LIMIT_S = 0.5
ACC = mavlink2.MAV_RESULT_ACCEPTED
DENIED = mavlink2.MAV_RESULT_DENIED
#: StationParams.radius_m, the radius a GUIDED target or home counts as reached within
STATION_RADIUS_M = 3.0
M = mavlink2.MAV_FRAME_MISSION
L = mavlink2.MAV_FRAME_LOCAL_NED


@dataclass
class Gcs:
    """A pymavlink ground station that remembers what the vehicle last said."""

    ep: Any
    pos_ne: tuple[float, float] = (math.nan, math.nan)
    t_s: float = math.nan  # the vehicle's clock (sim time), from LOCAL_POSITION_NED
    speeds: list[tuple[float, float]] = field(default_factory=list)  # (t_s, speed over ground)
    track: list[tuple[float, float, float]] = field(default_factory=list)  # (t_s, north_m, east_m)
    vel_ne: tuple[float, float] = (math.nan, math.nan)
    mode: int = -1
    reached: list[int] = field(default_factory=list)
    current: list[int] = field(default_factory=list)
    statustext: list[str] = field(default_factory=list)

    def take(self, m: Any) -> None:
        t = m.get_type()
        if t == "LOCAL_POSITION_NED":
            self.pos_ne, self.vel_ne, self.t_s = (m.x, m.y), (m.vx, m.vy), m.time_boot_ms / 1000.0
            self.speeds.append((self.t_s, math.hypot(m.vx, m.vy)))
            self.track.append((self.t_s, m.x, m.y))
        elif t == "HEARTBEAT" and m.get_srcSystem() == 1:
            self.mode = int(m.custom_mode)
        elif t == "MISSION_ITEM_REACHED":
            self.reached.append(int(m.seq))
        elif t == "MISSION_CURRENT":
            self.current.append(int(m.seq))
        elif t == "STATUSTEXT":
            self.statustext.append(m.text if isinstance(m.text, str) else m.text.decode())

    async def pump(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            m = await self.ep.recv(timeout_s=left)
            if m is not None:
                self.take(m)

    async def until(self, cond: Any, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if cond():
                return True
            m = await self.ep.recv(timeout_s=0.1)
            if m is not None:
                self.take(m)
        return bool(cond())

    async def command(self, cmd: int, *params: float, as_int: bool = False, frame: int = 0) -> tuple[int, float]:
        """Send once; (MAV_RESULT, seconds to the ACK). COMMAND_INT carries params 5, 6 as int32 x, y."""
        p = [float(v) for v in params] + [0.0] * (7 - len(params))
        if as_int:
            msg = mavlink2.MAVLink_command_int_message(1, 1, frame, cmd, 0, 0, *p[:4], int(p[4]), int(p[5]), p[6])
        else:
            msg = mavlink2.MAVLink_command_long_message(1, 1, cmd, 0, *p)
        t0 = time.monotonic()
        self.ep.send(msg)
        while (left := t0 + 2.0 - time.monotonic()) > 0:
            m = await self.ep.recv(timeout_s=left)
            if m is None:
                continue
            self.take(m)
            if m.get_type() == "COMMAND_ACK" and m.command == cmd:
                return int(m.result), time.monotonic() - t0
        raise AssertionError(f"no COMMAND_ACK for command {cmd} within 2 s")

    def dist_to(self, n: float, e: float) -> float:
        return math.hypot(self.pos_ne[0] - n, self.pos_ne[1] - e)


def _wp(seq: int, n_m: float, e_m: float) -> MissionItem:
    return MissionItem(seq, L, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, math.nan,
                       int(round(n_m * 1e4)), int(round(e_m * 1e4)), 0.0)


def _jump_mission() -> list[MissionItem]:
    """0 home (ArduPilot's item 0: the daemon's default gcs.mode_encoding), 1 (15, 0), 2 (15, 15),
    3 DO_JUMP to 1 twice, 4 (0, 15); flown at the configuration's 1.5 m/s."""
    return [home_position_item(HOME_LAT, HOME_LON, 0.0),
            _wp(1, 15.0, 0.0), _wp(2, 15.0, 15.0),
            MissionItem(3, M, mavlink2.MAV_CMD_DO_JUMP, 0, 1, 1.0, 2.0, 0.0, 0.0, 0, 0, 0.0),
            _wp(4, 0.0, 15.0)]


async def test_ground_station_commands_modes_and_do_jump(make_stack, tmp_path: Path) -> None:
    mpath = tmp_path / "world.yaml"
    mpath.write_text(SIM_MISSION)
    stack = make_stack(mpath, lockstep=True)
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, stack.logs()
        gcs = Gcs(ep)
        assert await gcs.until(lambda: math.isfinite(gcs.pos_ne[0]), 20.0), stack.logs()
        latencies: list[float] = []

        async def expect(result: int, cmd: int, *params: float, **kw: Any) -> None:
            got, dt = await gcs.command(cmd, *params, **kw)
            latencies.append(dt)
            assert got == result, (cmd, got, result, stack.logs())
            assert dt < ACK_LIMIT_S, (cmd, dt)

        # lockstep runs faster than real time: position at 50 Hz (wall) for enough samples per sim second
        await expect(ACC, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL, mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20_000)
        # state forbids / unknown, before anything is flown
        await expect(DENIED, mavlink2.MAV_CMD_DO_REPOSITION, -1, 0, 0, 0, HOME_LAT, HOME_LON, 0)  # not GUIDED
        await expect(mavlink2.MAV_RESULT_UNSUPPORTED, mavlink2.MAV_CMD_DO_SET_SERVO, 1, 1500)
        for not_0_or_1 in (math.nan, 7.0, -3.0):  # DO_PAUSE_CONTINUE is 0 (pause) or 1 (continue), nothing else
            await expect(DENIED, mavlink2.MAV_CMD_DO_PAUSE_CONTINUE, not_0_or_1)
        await expect(mavlink2.MAV_RESULT_FAILED, mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, 3)  # no mission yet
        assert await upload_mission(ep, _jump_mission(), 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        await expect(mavlink2.MAV_RESULT_FAILED, mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, 5)  # 5 items: 0..4
        await expect(DENIED, mavlink2.MAV_CMD_MISSION_START, 0, 0)  # not armed
        for _ in range(20):  # arm waits for the autopilot's ack (<= 0.4 s); retry only "not yet"
            got, dt = await gcs.command(mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            assert dt < ACK_LIMIT_S
            if got != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED:
                break
            await gcs.pump(0.5)
        assert got == ACC, stack.logs()
        await expect(DENIED, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 1, 1.0, -1)  # HOLD: nothing to apply it to

        # DO_JUMP repeat 2: the body 1, 2 is flown three times, then 4
        await expect(ACC, mavlink2.MAV_CMD_MISSION_START, 0, 0)
        assert await gcs.until(lambda: 4 in gcs.reached, 120.0), (gcs.reached, stack.logs())
        assert gcs.reached == [1, 2, 1, 2, 1, 2, 4]
        assert await gcs.until(lambda: gcs.mode == Mode.HOLD, 5.0)

        # DO_SET_MISSION_CURRENT in AUTO re-routes from that item
        gcs.reached.clear()
        gcs.current.clear()
        await expect(ACC, mavlink2.MAV_CMD_MISSION_START, 0, 0)  # from item 0: item 1 is ~21 m away
        await expect(ACC, mavlink2.MAV_CMD_DO_SET_MISSION_CURRENT, 4)
        assert await gcs.until(lambda: 4 in gcs.current, 2.0)
        assert await gcs.until(lambda: 4 in gcs.reached, 60.0), (gcs.reached, stack.logs())
        assert gcs.reached == [4]  # item 1 was being flown to; the jump cut it short

        # DO_REPOSITION as COMMAND_INT with the change-mode flag: GUIDED, fly there, keep station
        target = (-60.0, 100.0)
        lat, lon = geodetic_from_ned(*target, HOME_LAT, HOME_LON)
        await expect(ACC, mavlink2.MAV_CMD_DO_REPOSITION, -1, mavlink2.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, 0,
                     round(float(lat) * 1e7), round(float(lon) * 1e7), 0, as_int=True,
                     frame=mavlink2.MAV_FRAME_GLOBAL_INT)
        await expect(DENIED, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 1, 5.0, -1)  # > 8 N / 2.436 kg/s = 3.28 m/s
        # DO_CHANGE_SPEED on the way: 0.8 m/s. From 8 s after it (10 surge time constants
        # m11/d11 = 0.8 s; the PI loop has no steady error) the speed over ground, averaged over
        # the next 24 s, must be within 0.1 m/s of it: still water, so it is the surge speed plus only
        # the sway of small heading corrections on the straight leg to the target (117 m away). The
        # average is the distance between the window's first and last frames over their time apart:
        # in lockstep the telemetry comes at wall-clock rates, so how many frames fall in a simulated
        # window depends on how fast the machine runs the world.
        await expect(ACC, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 1, 0.8, -1)
        t_cmd = gcs.t_s
        assert await gcs.until(lambda: gcs.mode == Mode.GUIDED, 3.0)
        assert await gcs.until(lambda: gcs.t_s > t_cmd + 32.0, 60.0)
        window = [(t, n, e) for t, n, e in gcs.track if t_cmd + 8.0 <= t <= t_cmd + 32.0]
        (t_a, n_a, e_a), (t_b, n_b, e_b) = window[0], window[-1]
        assert t_b - t_a >= 12.0, window  # at least half the window between its first and last frames
        mean_mps = math.hypot(n_b - n_a, e_b - e_a) / (t_b - t_a)
        assert abs(mean_mps - 0.8) < 0.1, (mean_mps, window)
        assert await gcs.until(lambda: gcs.dist_to(*target) <= STATION_RADIUS_M, 120.0), (gcs.pos_ne, stack.logs())
        await gcs.pump(3.0)
        assert gcs.dist_to(*target) <= STATION_RADIUS_M  # it stays: neutral inside the dead band
        # a second target while GUIDED needs no flag
        await expect(ACC, mavlink2.MAV_CMD_DO_REPOSITION, 1.5, 0, 0, 0, float(lat), float(lon), 0)

        # RTL: back to where it was armed (0, 0) and keep station there
        await expect(ACC, mavlink2.MAV_CMD_NAV_RETURN_TO_LAUNCH)
        assert await gcs.until(lambda: gcs.mode == Mode.RTL, 3.0)
        assert await gcs.until(lambda: gcs.dist_to(0.0, 0.0) <= STATION_RADIUS_M, 120.0), (gcs.pos_ne, stack.logs())
        await expect(DENIED, mavlink2.MAV_CMD_DO_REPOSITION, -1, 0, 0, 0, float(lat), float(lon), 0)  # RTL, no flag
        await expect(ACC, mavlink2.MAV_CMD_DO_SET_MODE, 1, Mode.HOLD)
        assert max(latencies) < ACK_LIMIT_S
        print(f"max ACK latency {max(latencies) * 1000:.1f} ms over {len(latencies)} commands; "
              f"speed after DO_CHANGE_SPEED 0.8: {mean_mps:.3f} m/s ({len(window)} frames)")
    finally:
        ep.close()
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()
