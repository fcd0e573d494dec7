"""End to end over MAVLink: a daemon started with an empty synthesis cache and the adaptive FTC law
starts on los-heading and flies a lockstep mission with the SITL; the design is solved in its worker
process meanwhile and stored, and the daemon's log says when it started solving and when the law took
over. Real processes on 127.0.0.1, all stopped at the end.

Not asserted: that the mission completes. On lake-survey with this configuration the adaptive FTC's
fault decider reports a rudder fault about 1.4 s after the mission starts and the boat holds, with
the design cached from the start too (a finding of its own, not of the hand-over)."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from conftest import Stack
from uvpilot.loading.missions import load_mission
from uvpilot.mavlink.gcs_client import upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import announce_and_wait, start_mission

ROOT = Path(__file__).resolve().parents[1]


def _daemon_log(tmp_path: Path) -> str:
    logs = list((tmp_path / "daemon").glob("*-daemon.log"))
    return logs[0].read_text() if logs else ""


@pytest.mark.asyncio
async def test_a_start_without_its_design_flies_and_hands_the_law_over(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    cache = tmp_path / "xdg-cache"
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache))  # the daemon and its worker inherit it
    mpath = ROOT / "missions/lake-survey.yaml"
    stack = Stack(tmp_path, mpath, lockstep=True)
    stack.config.write_text(stack.config.read_text() + "control: {law: adaptive-ftc}\n")
    stack.start()
    try:
        ep = await open_endpoint(stack.gcs_url, source_system=255, source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
        try:
            assert await announce_and_wait(ep, 1, timeout_s=20.0) is not None, stack.logs()
            items = mission_to_items(load_mission(mpath))
            assert await upload_mission(ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
            assert await start_mission(ep, 1)
            deadline = time.monotonic() + 120.0  # a bound for a worker that never answers, not a pace
            while "takes over" not in _daemon_log(tmp_path) and time.monotonic() < deadline:
                await asyncio.sleep(0.05)
        finally:
            ep.close()
    finally:
        codes = stack.stop()
    assert codes == (0, 0), stack.logs()
    log = _daemon_log(tmp_path)
    lines = log.splitlines()

    def first(text: str) -> int:
        return next(i for i, line in enumerate(lines) if text in line)

    # on los-heading from the start, the design solved meanwhile, then handed over; whether before or
    # after the mission starts depends on how busy the machine is (tests/test_design_worker.py shows
    # the loop running while the worker solves)
    assert first("design not cached, flying los-heading until it is solved") < first("adaptive-ftc takes over"), log
    assert "mission started, 10 waypoints" in log
    assert "solving it in a worker process; los-heading flies meanwhile" in log
    # the worker solved Theorem 5 (Riccati) and (165) into the cache the daemon reads
    assert len(list((cache / "uvpilot" / "synthesis").glob("*.npz"))) == 2
