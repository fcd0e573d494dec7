"""Unbounded input gets a short, clear error: file size, long values, and files named by mistake."""

from __future__ import annotations

import pytest

from uvpilot.errors import ConfigError, MissionError
from uvpilot.loading.files import MAX_FILE_BYTES
from uvpilot.loading.missions import load_mission, parse_mission

MISSION = """vehicle: usv
vessel: {vessel}
speed_mps: 1.5
waypoints: [[10, 0]]
"""


def test_a_file_over_the_limit_is_refused_before_it_is_read(tmp_path) -> None:  # noqa: ANN001
    big = tmp_path / "big.yaml"
    with big.open("wb") as f:
        f.write(MISSION.format(vessel="thesis-3.1").encode())
        f.write(b"#" * (MAX_FILE_BYTES + 1))
    with pytest.raises(MissionError) as ei:
        load_mission(big)
    msg = str(ei.value)
    assert msg.startswith(f"{big}: the file is ") and "at most 4.2 MB" in msg


def test_a_huge_value_makes_a_short_error() -> None:
    text = MISSION.format(vessel="thesis-3.1").replace("speed_mps: 1.5", "speed_mps: " + "x" * 100_000)
    with pytest.raises(MissionError) as ei:
        parse_mission(text, "m.yaml")
    msg = str(ei.value)
    assert msg.startswith("m.yaml:3: speed_mps: expected a number > 0, got 'xxxx")
    assert "(a string of 100000 characters)" in msg and len(msg) < 300


def test_a_file_named_by_mistake_is_not_quoted(tmp_path) -> None:  # noqa: ANN001
    note = tmp_path / "notes.txt"
    note.write_text("my private note\nwith the password in it\n")
    mission = tmp_path / "m.yaml"
    mission.write_text(MISSION.format(vessel=str(note)))
    with pytest.raises((MissionError, ConfigError)) as ei:
        load_mission(mission)
    msg = str(ei.value)
    assert "expected a mapping of keys at the top level, got text" in msg
    assert "private" not in msg and "password" not in msg


def test_a_binary_file_says_so(tmp_path) -> None:  # noqa: ANN001
    blob = tmp_path / "m.yaml"
    blob.write_bytes(b"vehicle: usv\n\xff\xfe\x00garbage")
    with pytest.raises(MissionError, match=r"the file is not UTF-8 text \(invalid start byte at byte 13\)"):
        load_mission(blob)
