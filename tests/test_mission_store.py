"""Mission persistence: atomic, exact round trip, one vehicle's own; bad or foreign files set aside and reported."""

from __future__ import annotations

import json
import math
from datetime import datetime, timezone

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.mission_items import accept_quad_item, home_position_item
from uvpilot.service.mission_store import LEGACY_NAME, MissionStore, StoredMissionError, StoreOwner

BOAT = StoreOwner("usv", 1, home_item=True)
QUAD = StoreOwner("quadrotor", 1, home_item=True)
#: 2026-12-24 01:02:03 UTC as the clock gives it
SAVED_S = datetime(2026, 12, 24, 1, 2, 3, tzinfo=timezone.utc).timestamp()


def items() -> tuple[MissionItem, ...]:
    """Home, a speed change, a global waypoint (a boat's: MAV_FRAME_GLOBAL_INT, z 0)."""
    return (
        home_position_item(31.3, 121.4, 0.0),
        MissionItem(1, mavlink2.MAV_FRAME_MISSION, mavlink2.MAV_CMD_DO_CHANGE_SPEED, 0, 1, 1.0, 1.5, -1.0, 0.0, 0, 0, 0.0),
        MissionItem(2, mavlink2.MAV_FRAME_GLOBAL_INT, mavlink2.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 3.0, 0.0, math.nan,
                    313001234, 1214005678, 0.0),
    )


def store(tmp_path, owner: StoreOwner = BOAT, accept=None) -> MissionStore:  # type: ignore[no-untyped-def]
    return MissionStore(tmp_path, owner, accept, clock=lambda: SAVED_S)


def test_round_trip_is_exact_including_nan_and_names_the_vehicle_and_the_time(tmp_path):
    s = store(tmp_path)
    s.save(items(), 1)
    back = s.load()
    assert back is not None and back.items == items() and back.current_seq == 1  # NaN == NaN for MissionItem
    assert math.isnan(back.items[2].param4)
    assert back.owner == BOAT and back.saved_utc == "2026-12-24T01:02:03Z"
    assert back.describe() == "3-item mission saved 2026-12-24T01:02:03Z for usv sysid 1"
    assert s.path.name == "mission-usv-sys1.json"
    assert not list(tmp_path.glob("*.tmp"))  # the temporary file was renamed, not left behind


def test_no_file_is_no_mission(tmp_path):
    assert store(tmp_path / "none").load() is None


def test_vehicles_sharing_a_directory_never_see_each_others_mission(tmp_path):
    store(tmp_path, BOAT).save(items(), 0)  # the boat's daemon
    assert store(tmp_path, QUAD).load() is None  # the quadrotor's, started later with the same state dir
    assert store(tmp_path, StoreOwner("usv", 2, True)).load() is None  # another boat
    assert store(tmp_path, BOAT).load() is not None  # the boat's own is untouched


def test_a_mission_saved_for_another_vehicle_is_set_aside_and_reported_not_restored(tmp_path):
    boat = store(tmp_path, BOAT)
    boat.save(items(), 0)
    quad = store(tmp_path, QUAD, accept_quad_item)
    boat.path.rename(quad.path)  # copied by hand into the quadrotor's name
    with pytest.raises(StoredMissionError, match=r"mission-quadrotor-sys1.json: stored 3-item mission saved "
                                                 r"2026-12-24T01:02:03Z for usv sysid 1 not restored into "
                                                 r"quadrotor sysid 1: it was saved for usv sysid 1; moved to "
                                                 r"mission-quadrotor-sys1.json.misfit") as info:
        quad.load()
    assert info.value.moved_to == tmp_path / "mission-quadrotor-sys1.json.misfit"
    assert info.value.summary == ("stored 3-item mission saved 2026-12-24T01:02:03Z for usv sysid 1 not restored "
                                  "into quadrotor sysid 1: it was saved for usv sysid 1; set aside as "
                                  "mission-quadrotor-sys1.json.misfit")  # the STATUSTEXT's words
    assert info.value.moved_to.exists() and not quad.path.exists()  # renamed, not deleted
    assert quad.load() is None  # and not met again


def test_items_the_kind_does_not_fly_are_set_aside(tmp_path):
    quad = store(tmp_path, QUAD, accept_quad_item)
    quad.save(items(), 0)  # a boat's waypoint (GLOBAL_INT, altitude above sea level) under the quadrotor's name
    with pytest.raises(StoredMissionError, match=r"a quadrotor does not fly its item 2 \(command 16, frame 5\): "
                                                 r"MAV_MISSION_UNSUPPORTED_FRAME; moved to .*\.misfit"):
        quad.load()
    assert (tmp_path / "mission-quadrotor-sys1.json.misfit").exists()


def test_a_mission_of_the_other_convention_is_set_aside(tmp_path):
    store(tmp_path, BOAT).save(items(), 0)
    px4 = store(tmp_path, StoreOwner("usv", 1, home_item=False))
    with pytest.raises(StoredMissionError, match=r"saved with item 0 home \(ArduPilot's\) mission items, this "
                                                 r"vehicle's gcs.mode_encoding has no home item \(PX4's\)"):
        px4.load()  # its item 0 would be flown as a waypoint


def test_a_file_from_before_stored_missions_named_their_vehicle_is_set_aside(tmp_path):
    legacy = tmp_path / LEGACY_NAME  # the shared state/mission.json of version 1
    doc = {"version": 1, "current_seq": 0, "items": json.loads(json.dumps([
        {k: (repr(v) if isinstance(v, float) and math.isnan(v) else v) for k, v in vars(it).items()}
        for it in items()]))}
    legacy.write_text(json.dumps(doc))
    with pytest.raises(StoredMissionError, match=r"mission.json: stored 3-item mission saved at an unknown time "
                                                 r"for an unnamed vehicle not restored into quadrotor sysid 1: the "
                                                 r"file \(version 1\) does not say which vehicle"):
        store(tmp_path, QUAD, accept_quad_item).load()
    assert (tmp_path / "mission.json.misfit").exists() and not legacy.exists()


def test_setting_aside_never_overwrites_an_earlier_file(tmp_path):
    quad = store(tmp_path, QUAD, accept_quad_item)
    for _ in range(2):
        quad.save(items(), 0)
        with pytest.raises(StoredMissionError):
            quad.load()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mission-quadrotor-sys1.json.misfit",
                                                         "mission-quadrotor-sys1.json.misfit.1"]


@pytest.mark.parametrize("content", ["{not json", '{"version": 99, "current_seq": 0, "items": []}', "current_seq 5",
                                     "no vehicle"])
def test_a_bad_file_is_moved_aside_and_reported(tmp_path, content):
    s = store(tmp_path)
    s.save(items(), 0)
    doc = json.loads(s.path.read_text())
    if content == "current_seq 5":
        doc["current_seq"] = 5
        content = json.dumps(doc)
    elif content == "no vehicle":
        del doc["vehicle"]
        content = json.dumps(doc)
    s.path.write_text(content)
    with pytest.raises(StoredMissionError, match="unreadable stored mission"):
        s.load()
    assert (tmp_path / "mission-usv-sys1.json.bad").exists() and not s.path.exists()
    assert s.load() is None


def test_a_kill_during_save_leaves_the_previous_mission(tmp_path, monkeypatch):
    s = store(tmp_path)
    s.save(items(), 0)

    def crash(*_a, **_k):  # the process dies between writing the temporary file and renaming it
        raise KeyboardInterrupt

    monkeypatch.setattr("uvpilot.service.mission_store.os.replace", crash)
    with pytest.raises(KeyboardInterrupt):
        s.save(items()[:1], 0)
    monkeypatch.undo()
    back = s.load()
    assert back is not None and back.items == items()


def test_the_shipped_boat_and_quadrotor_configs_in_one_state_dir_keep_their_missions_apart(tmp_path):
    from uvpilot import shipped
    from uvpilot.loading.configs import parse_config
    from uvpilot.loading.missions import load_mission
    from uvpilot.mavlink.mission_items import mission_to_items

    configs = []
    for name in ("usv-sitl", "quad-sitl"):
        path = shipped.resource_path(shipped.CONFIGS / f"{name}.yaml")
        text = path.read_text()
        text = text.replace(f"state: {{dir: {name}/state}}", f'state: {{dir: "{tmp_path}"}}')  # one directory
        configs.append(parse_config(text, str(path)))
    boat_cfg, quad_cfg = configs
    assert boat_cfg.state_dir == quad_cfg.state_dir == str(tmp_path)
    boat, quad = (MissionStore.for_config(c) for c in configs)
    survey = mission_to_items(load_mission(shipped.resource_path(shipped.MISSIONS / "lake-survey.yaml")))
    assert len(survey) == 12  # home, speed, 10 waypoints: the boat's 12-item mission
    boat.save(tuple(survey), 3)
    assert quad.load() is None  # the quadrotor finds no mission of its own
    restored = boat.load()
    assert restored is not None and restored.items == tuple(survey) and restored.current_seq == 3
    assert restored.describe().startswith("12-item mission saved ") and restored.describe().endswith(
        " for usv sysid 1")
