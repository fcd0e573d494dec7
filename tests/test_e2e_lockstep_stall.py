"""In lockstep, a daemon whose own GNC step stalls past ``nav_stale_s`` is not told its autopilot fell silent.

The world sends the next frame only once it has the step's demand, so the wait for a frame starts when the
daemon has handled the last one (``Supervisor.handled``), not when that frame came. A real daemon and SITL on
loopback fly a short lockstep mission; a ``sitecustomize`` on the daemon's path makes its 100th GNC step take
0.7 s (nav_stale_s is 0.5 s), as an import in a first step once did (a formation follower's first FOLLOW
step). Before the fix the monitor's next tick found no frame for 0.7 s and stopped the thrust (nav_stale).
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import write_global_mission
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, start_mission, watch_mission
from uvpilot.vehicles.failsafe_actions import Cause

pytestmark = [pytest.mark.asyncio, pytest.mark.timeout(120)]

_STALL = textwrap.dedent("""
    import sys, time
    if sys.orig_argv[1:4] == ["-m", "uvpilot.cli", "run"]:  # the daemon; the SITL is left alone
        from uvpilot.supervisor.param_ramp import RampedPipeline
        _step, _n = RampedPipeline.step, [0]
        def step(self, nav, dt_s):
            _n[0] += 1
            if _n[0] == 100:
                time.sleep(0.7)
                print("test: GNC step 100 stalled 0.7 s", file=sys.stderr, flush=True)
            return _step(self, nav, dt_s)
        RampedPipeline.step = step
""")


async def test_a_step_that_stalls_past_nav_stale_s_is_not_a_silent_autopilot(make_stack, tmp_path: Path,
                                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(_STALL)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(p for p in (str(hook), os.environ.get("PYTHONPATH")) if p))
    mission, _ = write_global_mission(tmp_path, [(40.0, 0.0)])
    stack = make_stack(mission, lockstep=True)
    ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
    try:
        assert await announce_and_wait(ep, 1, timeout_s=30.0) is not None, stack.logs()
        items = mission_to_items(load_mission(mission))
        assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        assert await start_mission(ep, 1), stack.logs()
        progress = await watch_mission(ep, MissionProgress(len(items)), wall_timeout_s=60.0)
        assert progress.completed, stack.logs()
    finally:
        ep.close()
    assert stack.stop() == (0, 0), stack.logs()
    log = (stack.tmp / "daemon.log").read_text()
    assert "test: GNC step 100 stalled 0.7 s" in log, log[-3000:]  # the stall did happen
    assert Cause.NAV_STALE.value not in log, log[-3000:]
