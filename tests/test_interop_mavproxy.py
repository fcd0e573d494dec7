"""MAVProxy (the real mavproxy.py from PyPI) loads a waypoint file, arms and flies it through the daemon.

The daemon runs with the default ``gcs.mode_encoding: ardupilot``: its HEARTBEAT says
MAV_AUTOPILOT_GENERIC and MAV_TYPE_SURFACE_BOAT, so pymavlink names its custom modes
with ArduPilot Rover's table (HOLD 4, AUTO 10), and MAVProxy's ``mode AUTO`` sends
DO_SET_MODE(param1 = 1, param2 = 10, param3 = 0). MAVProxy is driven on its stdin, the
way a person types at its prompt; it is always stopped by the test.
"""

from __future__ import annotations

import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from conftest import wait_vehicle_ready, write_global_mission
from uvpilot.service.demo import stop_process

MAVPROXY = Path(sys.executable).parent / "mavproxy.py"
pytestmark = [pytest.mark.slow, pytest.mark.timeout(90),
              pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is not installed")]

#: a 30 m x 20 m box, 4 NAV_WAYPOINTs; about 70 s of simulated time at 1.5 m/s, so AUTO
#: spans several of the daemon's 1 Hz HEARTBEATs even in lockstep
WAYPOINTS_NE = [(30.0, 0.0), (60.0, 0.0), (60.0, 20.0), (30.0, 20.0)]


def _write_qgc_wpl(path: Path, waypoints_deg: list[tuple[float, float]]) -> None:
    """QGC WPL 110: seq, current, frame, command, param1-4, lat, lon, alt, autocontinue (tab-separated).

    Frame 6 is MAV_FRAME_GLOBAL_RELATIVE_ALT_INT; param2 is the 3 m acceptance radius;
    param4 (yaw) NaN leaves the heading to the guidance.
    """
    rows = [f"{i}\t0\t{mavlink2.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT}\t{mavlink2.MAV_CMD_NAV_WAYPOINT}\t0\t3\t0\tnan"
            f"\t{lat:.7f}\t{lon:.7f}\t0\t1" for i, (lat, lon) in enumerate(waypoints_deg)]
    path.write_text("QGC WPL 110\n" + "\n".join(rows) + "\n")


class _MavProxy:
    """mavproxy.py on a pipe: type a line, wait for a line matching a pattern."""

    def __init__(self, master: str, cwd: Path) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, str(MAVPROXY), "--master", master, "--source-system", "255", "--no-state",
             "--state-basedir", str(cwd)],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=cwd)
        self.lines: list[str] = []
        self._q: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())
            self._q.put(line.rstrip())

    def send(self, command: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float) -> re.Match[str] | None:
        deadline = time.monotonic() + timeout_s
        while (left := deadline - time.monotonic()) > 0:
            try:
                line = self._q.get(timeout=left)
            except queue.Empty:
                break
            m = re.search(pattern, line)
            if m is not None:
                return m
        return None

    def stop(self) -> int | None:
        if self.proc.stdin is not None and not self.proc.stdin.closed:
            self.proc.stdin.close()  # EOF at its prompt ends MAVProxy's input loop
        return stop_process(self.proc)

    def output(self) -> str:
        return "\n".join(self.lines[-60:])


def _wait(conn, mtype: str, timeout_s: float):  # type: ignore[no-untyped-def]
    return conn.recv_match(type=mtype, blocking=True, timeout=timeout_s)


def test_mavproxy_loads_a_waypoint_file_arms_and_flies_it_in_auto(make_stack, tmp_path: Path):
    mission, waypoints_deg = write_global_mission(tmp_path, WAYPOINTS_NE)
    stack = make_stack(mission, lockstep=True, path="straight")
    assert wait_vehicle_ready(stack.gcs_port), stack.logs()
    wpl = tmp_path / "box.waypoints"
    _write_qgc_wpl(wpl, waypoints_deg)
    mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
    try:
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        assert mp.expect(r"Mode HOLD", 10.0), mp.output()
        mp.send(f"wp load {wpl}")
        loaded = mp.expect(r"Sent all (\d+) waypoints", 10.0)
        assert loaded is not None and int(loaded.group(1)) == 4, mp.output()
        assert mp.expect(r"MISSION_ACK: TYPE_MISSION: ACCEPTED", 5.0), mp.output()
        mp.send("arm throttle")
        assert mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", 5.0), mp.output()
        assert mp.expect(r"(?:^|> )ARMED$", 5.0), mp.output()
        mp.send("mode AUTO")
        assert mp.expect(r"DO_SET_MODE: ACCEPTED", 5.0), mp.output()
        assert mp.expect(r"uvpilot: mission complete", 60.0), mp.output() + stack.logs()
        # the daemon's own account, on a second ground-station link
        watch = mavutil.mavlink_connection(f"udpout:127.0.0.1:{stack.gcs_port}", source_system=254,
                                           dialect="common")
        try:
            watch.mav.heartbeat_send(mavlink2.MAV_TYPE_GCS, mavlink2.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = _wait(watch, "HEARTBEAT", 5.0)
            mc = _wait(watch, "MISSION_CURRENT", 5.0)
        finally:
            watch.close()
    finally:
        rc = mp.stop()
    # the modes the prompt went through ("HOLD> ", ...; MAVProxy's own "MAV> " before a vehicle): MAVProxy
    # announces "Mode X" at most every 2 s, so a lockstep mission may start unannounced, but its prompt
    # follows every HEARTBEAT's mode
    prompts = [p for line in mp.lines for p in re.findall(r"(?<!\S)([A-Z]+)> ", line) if p != "MAV"]
    modes = [p for i, p in enumerate(prompts) if i == 0 or p != prompts[i - 1]]
    assert modes == ["HOLD", "AUTO", "HOLD"], mp.output()
    # MISSION_CURRENT changes that MAVProxy announced: items 1..3 while flying, none back to 0
    reported = [int(m.group(1)) for line in mp.lines if (m := re.search(r"(?:^|> )waypoint (\d+)$", line))]
    assert reported == [1, 2, 3], mp.output()
    assert hb is not None and hb.custom_mode == 4 and hb.autopilot == mavlink2.MAV_AUTOPILOT_GENERIC
    assert hb.base_mode & mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
    assert mc is not None and (mc.seq, mc.total, mc.mission_state) == (3, 4, mavlink2.MISSION_STATE_COMPLETE)
    assert rc is not None  # MAVProxy is gone (it ends on EOF at its prompt, or is killed)
    assert stack.stop() == (0, 0), stack.logs()
