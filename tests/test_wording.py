"""Counts in messages take the noun's number ("1 waypoint", not "1 waypoints")."""

from __future__ import annotations

from uvpilot.cli import main
from uvpilot.wording import counted

from conftest import ROOT


def test_counted_takes_the_number_of_its_noun() -> None:
    assert counted(1, "waypoint") == "1 waypoint"
    assert (counted(0, "waypoint"), counted(4, "waypoint")) == ("0 waypoints", "4 waypoints")
    assert counted(2, "mission item") == "2 mission items" and counted(3, "axis", "axes") == "3 axes"


def test_a_one_waypoint_mission_says_one_waypoint(tmp_path, capsys) -> None:  # noqa: ANN001
    m = tmp_path / "one.yaml"
    m.write_text("vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.5\nwaypoints: [[10, 0]]\n")
    assert main(["mission", "validate", str(m)]) == 0
    assert "1 waypoint (local frame)" in capsys.readouterr().out


def test_mission_without_a_subcommand_names_them(capsys) -> None:  # noqa: ANN001
    import pytest

    with pytest.raises(SystemExit) as ei:
        main(["mission"])
    assert ei.value.code == 2
    assert "{validate,upload,convert}" in capsys.readouterr().err
    assert (ROOT / "missions").is_dir()
