"""Failsafes end to end: SITL process + daemon process + a pymavlink ground station on loopback.

Marked slow like the other end-to-end tests (each starts two processes and flies a few seconds).

The ground-station loss runs in real time: a ground station's silence in wall seconds is what it
tests (the link causes are judged on the wall clock in either loop). The fence breach runs in
lockstep: the fence is judged on simulated time there, so the breach is placed to the frame, and
the killed autopilot after it is the wall-clock fallback of a lockstep run.
"""

from __future__ import annotations

import asyncio
import math
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from uvpilot.mavlink.fence_items import circle_item
from uvpilot.mavlink.gcs_client import command_long, upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.mission_protocol import MissionClient
from uvpilot.mavlink.transport import MavlinkEndpoint, open_endpoint
from uvpilot.loading.missions import load_mission
from uvpilot.service.ground_station import announce_and_wait, start_mission
from uvpilot.vehicles.modes import Mode

pytestmark = [pytest.mark.slow, pytest.mark.asyncio]
ROOT = Path(__file__).resolve().parents[1]
SURVEY = ROOT / "missions/lake-survey.yaml"
FENCE = mavlink2.MAV_MISSION_TYPE_FENCE


#: the daemon's autopilot heartbeat timeout: two of the SITL's 1 s heartbeat periods. One period (1 s) raised
#: "autopilot lost" whenever a beat left a few ms late on a loaded machine (CRITICAL in a HEARTBEAT that should
#: have said ACTIVE)
AP_TIMEOUT_S = 2.0


def _stack(tmp_path: Path, failsafe_yaml: str) -> Stack:
    """A real-time stack whose service config ends with ``failsafe_yaml``."""
    stack = Stack(tmp_path, SURVEY, lockstep=False, speedup=1.0, heartbeat_timeout_s=AP_TIMEOUT_S)
    stack.config.write_text(stack.config.read_text() + failsafe_yaml)
    return stack.start()


class Gcs:
    """A ground station: heartbeats at 1 Hz while ``beating``, and a log of what it heard."""

    def __init__(self, ep: MavlinkEndpoint) -> None:
        self.ep = ep
        self.beating = True
        self.last_beat_s = -math.inf
        self._task = asyncio.create_task(self._beat(), name="test-gcs-heartbeat")

    async def _beat(self) -> None:
        while True:
            if self.beating:
                self.ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                                0, 0, mavlink2.MAV_STATE_ACTIVE, 3))
                self.last_beat_s = time.monotonic()
            await asyncio.sleep(1.0)

    def resume(self) -> float:
        """Beat now and every second after; returns when the first beat left."""
        self.ep.send(mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID,
                                                        0, 0, mavlink2.MAV_STATE_ACTIVE, 3))
        self.last_beat_s = time.monotonic()
        self.beating = True
        return self.last_beat_s

    async def wait(self, mtype: str, timeout_s: float, text: str | None = None):  # type: ignore[no-untyped-def]
        """The next ``mtype`` (a STATUSTEXT containing ``text``) and when it arrived, or (None, nan)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = await self.ep.recv(timeout_s=max(0.01, deadline - time.monotonic()))
            if m is None or m.get_type() != mtype:
                continue
            if text is None or text in (m.text if isinstance(m.text, str) else m.text.decode()):
                return m, time.monotonic()
        return None, math.nan

    async def fresh(self, mtype: str, timeout_s: float):  # type: ignore[no-untyped-def]
        """The first ``mtype`` sent after now: what queued up meanwhile is dropped."""
        while await self.ep.recv(timeout_s=0.01) is not None:
            pass
        return (await self.wait(mtype, timeout_s))[0]

    def close(self) -> None:
        self._task.cancel()
        self.ep.close()


async def _gcs(stack: Stack) -> Gcs:
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, "no HEARTBEAT from the daemon"
    return Gcs(ep)


async def _upload_fence(ep: MavlinkEndpoint, items: list, timeout_s: float = 10.0) -> int | None:
    client = MissionClient(1, 1)
    for m in client.start_upload(items, time.monotonic(), FENCE):
        ep.send(m)
    deadline = time.monotonic() + timeout_s
    while not client.done and time.monotonic() < deadline:
        msg = await ep.recv(timeout_s=0.05)
        now = time.monotonic()
        for m in (client.handle(msg, now) if msg is not None else []) + client.poll(now):
            ep.send(m)
    return client.result


async def test_ground_station_loss_returns_and_clears_after_clear_after_s(tmp_path):
    # 2 s, not 1 s: this GCS beats at 1 Hz, and a 1 s timeout raised (and cleared) the cause whenever one
    # period came a few ms late, which queued a stale "cleared" ahead of the one this test waits for
    stack = _stack(tmp_path, "failsafe: {gcs_timeout_s: 2, clear_after_s: 1, actions: {gcs_lost: return}}\n")
    gcs = await _gcs(stack)
    try:
        # MISSION_CURRENT at 10 Hz rather than its default 1 Hz, as a ground station may ask: read at the end
        assert await command_long(gcs.ep, 1, 1, mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL,
                                  (mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT, 100_000)) == mavlink2.MAV_RESULT_ACCEPTED
        items = mission_to_items(load_mission(SURVEY))
        assert await upload_mission(gcs.ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(gcs.ep, 1)
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.custom_mode == Mode.AUTO
        await asyncio.sleep(3.0)
        gcs.beating = False
        await asyncio.sleep(0.05)  # a beat already on its way has left
        silent_since = gcs.last_beat_s
        raised, t_raised = await gcs.wait("STATUSTEXT", 5.0, "failsafe: ground station lost: return")
        assert raised is not None, stack.logs()
        assert raised.severity == mavlink2.MAV_SEVERITY_CRITICAL
        # more than the 2 s timeout of silence; then within one 0.1 s monitor step, plus scheduling slack
        assert 2.0 <= t_raised - silent_since < 3.5, t_raised - silent_since  # not the 5 s default
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.custom_mode == Mode.RTL and hb.system_status == mavlink2.MAV_STATE_CRITICAL
        await asyncio.sleep(1.0)
        t_back = gcs.resume()
        cleared, t_cleared = await gcs.wait("STATUSTEXT", 4.0, "failsafe cleared: ground station lost")
        assert cleared is not None, stack.logs()
        assert 1.0 <= t_cleared - t_back < 3.0, t_cleared - t_back  # clear_after_s = 1 of good link
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        # the cause went; the vehicle does not resume the mission by itself
        assert hb is not None and hb.custom_mode in (Mode.RTL, Mode.HOLD)
        assert hb.system_status == mavlink2.MAV_STATE_ACTIVE
        mc, _ = await gcs.wait("MISSION_CURRENT", 2.0)
        assert mc is not None and mc.mission_state == mavlink2.MISSION_STATE_PAUSED
    finally:
        gcs.close()
        codes = stack.stop()
    assert codes[1] == 0, stack.logs()


def tlog_messages(daemon_dir: Path, link: str, types: list[str]) -> list:  # type: ignore[type-arg]
    """The messages of ``types`` in the daemon's ``link`` tlog ("autopilot" or "gcs"), in order, timestamped."""
    [tlog] = sorted(daemon_dir.glob(f"*-{link}.tlog"))
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    out = []
    while (m := conn.recv_match(type=types)) is not None:
        out.append(m)
    conn.close()
    return out


def frame_of_text(daemon_dir: Path, text: str):  # type: ignore[no-untyped-def]
    """The navigation frame (LOCAL_POSITION_NED) the daemon had last received when it sent the first STATUSTEXT
    holding ``text``, from its two tlogs (one clock). In lockstep that is the frame whose monitor tick raised it:
    the next frame waits for this one's demand, which the daemon sends after the text."""
    texts = [m for m in tlog_messages(daemon_dir, "gcs", ["STATUSTEXT"]) if text in m.text]
    assert texts, f"no STATUSTEXT with {text!r}"
    frames = [m for m in tlog_messages(daemon_dir, "autopilot", ["LOCAL_POSITION_NED"])
              if m._timestamp <= texts[0]._timestamp]
    assert frames, "no frame before the text"
    return frames[-1]


def _throttles(tlog: Path) -> list[tuple[float, float]]:
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    out = []
    while (m := conn.recv_match(type="SET_ACTUATOR_CONTROL_TARGET")) is not None:
        out.append((m._timestamp, float(m.controls[3])))
    return out


async def test_uploaded_fence_breach_holds_and_a_killed_autopilot_stops_thrust(tmp_path):
    # lockstep: the fence is judged on the frames' simulated time (uvpilot/supervisor/monitor_clock.py), so the
    # breach is placed to the frame; the autopilot link is judged on the wall clock, which is what still sees the
    # SITL killed once its frames, and with them the simulated time, have stopped
    stack = Stack(tmp_path, SURVEY, lockstep=True, heartbeat_timeout_s=AP_TIMEOUT_S)
    fs = "failsafe: {clear_after_s: 1, fence: {margin_m: 2, clear_m: 1}}\n"
    stack.config.write_text(stack.config.read_text() + fs)
    stack.start()
    gcs = await _gcs(stack)
    try:
        # an 8 m circle about home: the first lane (north 20 m, east 10 m) leaves it; breach at 6 m from home
        fence = [circle_item((0.0, 0.0), 8.0, inclusion=True, frame=mavlink2.MAV_FRAME_LOCAL_NED, seq=0)]
        assert await _upload_fence(gcs.ep, fence) == mavlink2.MAV_MISSION_ACCEPTED
        items = mission_to_items(load_mission(SURVEY))
        assert await upload_mission(gcs.ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(gcs.ep, 1)
        breach, _ = await gcs.wait("STATUSTEXT", 20.0, "failsafe: geofence breach: hold")
        assert breach is not None, stack.logs()
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.custom_mode == Mode.HOLD and hb.system_status == mavlink2.MAV_STATE_CRITICAL
        # the world flies on in HOLD (every frame answered, neutral): let it run 3.5 s of simulated time past the
        # breach (read on the telemetry the ground station gets) before the autopilot dies
        pos = await gcs.fresh("LOCAL_POSITION_NED", 2.0)
        assert pos is not None
        t_held_ms = pos.time_boot_ms + 3500
        while pos is not None and pos.time_boot_ms < t_held_ms:
            pos, _ = await gcs.wait("LOCAL_POSITION_NED", 2.0)
        assert pos is not None, stack.logs()
        # the autopilot dies: stop thrust, said within its heartbeat timeout (+ up to 1 s of heartbeat phase)
        assert stack.sitl is not None
        stack.sitl.kill()
        stack.sitl.wait(5)
        t_killed = time.time()
        lost, _ = await gcs.wait("STATUSTEXT", AP_TIMEOUT_S + 4.0, "autopilot link lost: stop thrust")
        assert lost is not None, stack.logs()
        t_lost = time.time()
        assert t_lost - t_killed < AP_TIMEOUT_S + 1.0 + 0.5
        hb, _ = await gcs.wait("HEARTBEAT", 2.0)
        assert hb is not None and hb.system_status == mavlink2.MAV_STATE_CRITICAL
        # no position now: the breach stands on the last known one, it is not "cleared" on no evidence
        cleared, _ = await gcs.wait("STATUSTEXT", 2.0, "failsafe cleared: geofence")
        assert cleared is None
    finally:
        gcs.close()
        codes = stack.stop()
    assert codes[1] == 0, stack.logs()
    daemon = tmp_path / "daemon"
    # raised on the first 0.1 s tick (simulated) past the margin: 6 m out at that frame, not yet at the tick before,
    # and less than 0.1 s of the 1.5 m/s leg (plus the 0.25 m/s current) beyond
    frames = {m.time_boot_ms: m for m in tlog_messages(daemon, "autopilot", ["LOCAL_POSITION_NED"])}
    t_breach_ms = frame_of_text(daemon, "failsafe: geofence breach: hold").time_boot_ms
    assert t_breach_ms % 100 == 0
    at, before = frames[t_breach_ms], frames[t_breach_ms - 100]
    assert math.hypot(before.x, before.y) <= 6.0 < math.hypot(at.x, at.y) < 6.0 + 0.1 * (1.5 + 0.25) + 0.01, \
        (before.x, before.y, at.x, at.y)
    # neutral thrust: surge decays with m11/d11 = 0.80 s; 3 s after the breach (3.7 time constants) what is left
    # is the 0.25 m/s current plus < 0.1 m/s of coasting
    later = frames[t_breach_ms + 3000]
    assert math.hypot(later.vx, later.vy) < 0.5, (later.vx, later.vy)
    # not progressing along the mission: no item reached after the breach
    t_text = next(m._timestamp for m in tlog_messages(daemon, "gcs", ["STATUSTEXT"]) if "geofence breach" in m.text)
    assert [m.seq for m in tlog_messages(daemon, "gcs", ["MISSION_ITEM_REACHED"]) if m._timestamp > t_text] == []
    throttles = _throttles(next(daemon.glob("*-autopilot.tlog")))
    assert max(th for _, th in throttles) > 0.1  # it was driving before the breach
    assert all(th == 0.0 for t, th in throttles if t >= t_lost)
