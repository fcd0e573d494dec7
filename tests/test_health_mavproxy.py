"""MAVProxy (the real mavproxy.py) reads the daemon's SYS_STATUS geofence bits as ArduPilot's.

MAVProxy's fence module starts believing the fence healthy and says "fence breach" on the
first SYS_STATUS whose MAV_SYS_STATUS_GEOFENCE health bit is clear, "fence present" and
"fence enabled" when those bits are set. With a fence about the boat's start the daemon
must say present, enabled and healthy (no breach); with the start inside an exclusion zone,
a breach. The stack and MAVProxy are real processes on loopback, always stopped.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from conftest import Stack, wait_vehicle_ready, write_global_mission
from test_interop_mavproxy import MAVPROXY, _MavProxy

pytestmark = [pytest.mark.slow, pytest.mark.timeout(90),
              pytest.mark.skipif(not MAVPROXY.exists(), reason="MAVProxy is not installed")]

#: the boat starts at the local origin (0, 0)
KEPT = "{type: inclusion, frame: local, center: [0, 0], radius_m: 100}"  # 100 m inside: kept
BREACHED = "{type: exclusion, frame: local, center: [0, 0], radius_m: 10}"  # 10 m inside an exclusion: breach


def _module_says(text: str) -> str:
    """A pattern for a line the fence module says: the whole line, after the mode prompt if any."""
    return rf"(?:^|> ){re.escape(text)}$"


def _fenced_stack(tmp_path: Path, zone: str) -> Stack:
    mission, _ = write_global_mission(tmp_path, [(30.0, 0.0)])
    stack = Stack(tmp_path, mission, lockstep=True)
    with stack.config.open("a") as fh:  # the configured fence of the service (docs/mavlink.md "Geofence")
        fh.write(f"failsafe:\n  fence:\n    zones:\n      - {zone}\n")
    return stack


def test_with_a_fence_about_the_boat_mavproxy_sees_it_present_enabled_and_no_breach(tmp_path: Path):
    stack = _fenced_stack(tmp_path, KEPT)
    mp = None
    try:
        stack.start()
        assert wait_vehicle_ready(stack.gcs_port), stack.logs()
        mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        assert mp.expect(_module_says("fence present"), 10.0), mp.output()
        assert mp.expect(_module_says("fence enabled"), 5.0), mp.output()
        # a later HEARTBEAT's answer: the SYS_STATUS handler that printed the two lines above has returned
        mp.send("arm throttle")
        assert mp.expect(r"(?:^|> )ARMED$", 10.0), mp.output()
        assert not any(re.search(_module_says("fence breach"), line) for line in mp.lines), mp.output()
    finally:
        if mp is not None:
            mp.stop()
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()


def test_with_the_boat_inside_an_exclusion_zone_mavproxy_reports_the_breach(tmp_path: Path):
    stack = _fenced_stack(tmp_path, BREACHED)
    mp = None
    try:
        stack.start()  # never "ready": the geofence failsafe makes it MAV_STATE_CRITICAL
        mp = _MavProxy(f"udpout:127.0.0.1:{stack.gcs_port}", tmp_path)
        assert mp.expect(r"online system 1", 20.0), mp.output() + stack.logs()
        # the fence module's own line, not the daemon's STATUSTEXT "failsafe: geofence breach: hold",
        # which can arrive first; the module says "fence present" before it in the same handler
        assert mp.expect(_module_says("fence breach"), 10.0), mp.output()
        assert any(re.search(_module_says("fence present"), line) for line in mp.lines), mp.output()
    finally:
        if mp is not None:
            mp.stop()
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()
