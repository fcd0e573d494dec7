"""A quadrotor's mission uploaded to a boat: `uvpilot mission upload` names the item the boat refused, and why.

A real SITL and daemon on loopback (the lake survey's boat, lockstep, nothing flown); the upload is the
CLI in its own process, as a user runs it.
"""

from __future__ import annotations

import asyncio
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.asyncio]

ROOT = Path(__file__).resolve().parents[1]


async def test_a_quadrotor_mission_to_a_boat_is_refused_naming_the_takeoff_item(make_stack):
    stack = make_stack(ROOT / "missions/lake-survey.yaml", lockstep=True, path="straight")
    upload = await asyncio.create_subprocess_exec(
        sys.executable, "-m", "uvpilot.cli", "mission", "upload", str(ROOT / "missions/quad-example.yaml"),
        "--connect", stack.gcs_url, "--timeout", "20",
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT, cwd=ROOT)
    out, _ = await asyncio.wait_for(upload.communicate(), timeout=60)
    text = out.decode()
    assert upload.returncode == 1, text
    # item 0 is the home (ArduPilot's convention), 1 the leg speed, 2 the quadrotor's take-off (the mission's
    # local frame): a boat flies no NAV_TAKEOFF
    assert ("upload refused: MAV_MISSION_UNSUPPORTED (mission item 2 refused: NAV_TAKEOFF (22) in frame "
            "LOCAL_NED (1): MAV_MISSION_UNSUPPORTED)") in text, text
    assert stack.stop() == (0, 0), stack.logs()
