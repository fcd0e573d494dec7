"""Mission persistence: atomic, exact round trip, bad files set aside and reported."""

from __future__ import annotations

import json
import math

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.service.mission_store import MissionStore


def items() -> tuple[MissionItem, ...]:
    return (
        MissionItem(0, mavlink2.MAV_FRAME_MISSION, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 1.0, 1.5, -1.0, 0.0, 0, 0, 0.0),
        MissionItem(1, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 3.0, 0.0, math.nan,
                    313001234, 1214005678, 0.0),
    )


def test_round_trip_is_exact_including_nan(tmp_path):
    store = MissionStore(tmp_path)
    store.save(items(), 1)
    back = store.load()
    assert back is not None and back.items == items() and back.current_seq == 1  # NaN == NaN for MissionItem
    assert math.isnan(back.items[1].param4)
    assert not list(tmp_path.glob("*.tmp"))  # the temporary file was renamed, not left behind


def test_no_file_is_no_mission(tmp_path):
    assert MissionStore(tmp_path / "none").load() is None


@pytest.mark.parametrize("content", ["{not json", '{"version": 99, "current_seq": 0, "items": []}',
                                     '{"version": 1, "current_seq": 5, "items": []}'])
def test_a_bad_file_is_moved_aside_and_reported(tmp_path, content):
    store = MissionStore(tmp_path)
    store.save(items(), 0)
    if "current_seq\": 5" in content:
        doc = json.loads(store.path.read_text())
        doc["current_seq"] = 5
        content = json.dumps(doc)
    store.path.write_text(content)
    with pytest.raises(ValueError, match="unreadable stored mission"):
        store.load()
    assert (tmp_path / "mission.json.bad").exists() and not store.path.exists()
    assert store.load() is None


def test_a_kill_during_save_leaves_the_previous_mission(tmp_path, monkeypatch):
    store = MissionStore(tmp_path)
    store.save(items(), 0)

    def crash(*_a, **_k):  # the process dies between writing the temporary file and renaming it
        raise KeyboardInterrupt

    monkeypatch.setattr("uvpilot.service.mission_store.os.replace", crash)
    with pytest.raises(KeyboardInterrupt):
        store.save(items()[:1], 0)
    monkeypatch.undo()
    back = store.load()
    assert back is not None and back.items == items()
