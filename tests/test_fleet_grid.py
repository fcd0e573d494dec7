"""A fleet file's ``grid:`` entry: one mission flown by many vehicles, each from its own place.

A grid's vehicle must be what a fleet file reads when that vehicle is written out by hand with
the moved numbers, its flight the same to the bit; its errors name the file, the line and the key.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from uvpilot.errors import MissionError
from uvpilot.loading.fleet import describe_fleet, load_fleet, parse_fleet
from uvpilot.loading.fleet_grid import GridSpec, grid_places
from uvpilot.loading.missions import parse_mission
from uvpilot.sitl.world import run_fleet

from conftest import ROOT

SQUARE = [[40, 0], [40, 40], [0, 40], [0, 0]]


def _square(n0: float = 0.0, e0: float = 0.0, seed: int = 5, frame: str = "") -> str:
    wps = [[n + n0, e + e0] for n, e in SQUARE]
    return f"""vehicle: usv
vessel: thesis-3.1
{frame}home: {{lat_deg: 31.3, lon_deg: 121.4}}
speed_mps: 1.5
waypoints: {wps}
return_to_launch: true
sim: {{start: {{north_m: {n0}, east_m: {e0}, heading_deg: 0, speed_mps: 1.5}}, duration_s: 40, seed: {seed}}}
"""


def _grid(tmp_path: Path, keys: str, mission: str | None = None, before: str = "", after: str = "") -> Path:
    (tmp_path / "square.yaml").write_text(mission if mission is not None else _square())
    path = tmp_path / "grid.yaml"
    path.write_text(f"vehicles:\n{before}  - grid:\n{keys}      mission: square.yaml\n{after}")
    return path


def _line(path: Path, needle: str) -> int:
    return next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if needle in ln)


def _same_mission(a, b) -> bool:
    """Equal but for where they were read from (the source and the waypoints' lines)."""
    def bare(m):  # type: ignore[no-untyped-def]
        return dataclasses.replace(m, source="", waypoints=tuple(dataclasses.replace(w, line=0) for w in m.waypoints))
    return bare(a) == bare(b)


def test_the_places_go_row_by_row_with_names_numbered_from_1_and_consecutive_ids():
    places = grid_places(GridSpec("boat", 5, 3, 80.0, 60.0, first_system_id=10))
    assert [(p.name, p.system_id, p.north_m, p.east_m) for p in places] == [
        ("boat-1", 10, 0.0, 0.0), ("boat-2", 11, 0.0, 60.0), ("boat-3", 12, 0.0, 120.0),
        ("boat-4", 13, 80.0, 0.0), ("boat-5", 14, 80.0, 60.0)]
    assert [p.name for p in grid_places(GridSpec("v", 1000, 40, 1.0, 1.0))][::999] == ["v-0001", "v-1000"]


def test_each_grid_vehicle_is_the_vehicle_written_out_with_its_moved_numbers(tmp_path):
    path = _grid(tmp_path, "      name: boat\n      count: 5\n      spacing_m: {north_m: 80, east_m: 60}\n"
                           "      system_ids_from: 10\n")
    fleet = load_fleet(path)
    # 5 vehicles: ceil(sqrt(5)) = 3 columns, so boat-5 is row 1, column 1: 80 m north, 60 m east
    for k, (n0, e0) in enumerate([(0, 0), (0, 60), (0, 120), (80, 0), (80, 60)]):
        m = fleet.members[k]
        assert (m.name, m.system_id) == (f"boat-{k + 1}", 10 + k)
        by_hand = parse_mission(_square(n0, e0, seed=5 + k), "by-hand.yaml", base_dir=ROOT)
        assert _same_mission(m.mission, by_hand), m.name
    # the return to launch goes to each one's own start
    assert fleet.members[4].mission.launch_ne() == (80.0, 60.0)
    assert describe_fleet(fleet).startswith(f"{path}: ok: fleet 'grid', 5 vehicles: boat-1 (usv, system 10), ")


def test_a_grid_flies_as_the_same_vehicles_written_out_one_by_one(tmp_path):
    path = _grid(tmp_path, "      name: b\n      count: 4\n      columns: 2\n      spacing_m: 70\n")
    by_hand = "vehicles:\n" + "".join(
        f"  - name: b-{k + 1}\n    mission:\n" + "".join(f"      {ln}\n" for ln in _square(n0, e0, 5 + k).splitlines())
        for k, (n0, e0) in enumerate([(0, 0), (0, 70), (70, 0), (70, 70)]))
    grid_run = run_fleet(load_fleet(path))
    hand_run = run_fleet(parse_fleet(by_hand, "by-hand.yaml", base_dir=ROOT))
    assert list(grid_run.runs) == list(hand_run.runs) == ["b-1", "b-2", "b-3", "b-4"]
    for name, run in grid_run.runs.items():
        other = hand_run.runs[name].trace
        assert len(run.trace) == len(other) > 1000
        for col in ("t_s", "north_m", "east_m", "psi_rad", "u_mps", "r_rad_s"):
            assert np.array_equal(run.trace.column(col), other.column(col)), (name, col)
        untimed = {"wall_time_s": 0.0, "real_time_factor": 0.0}
        assert dataclasses.replace(run.summary, **untimed) == dataclasses.replace(hand_run.runs[name].summary, **untimed)
    # the boats fly their squares apart: none came nearer than the spacing less the squares' overlap
    assert grid_run.vehicles is not None and grid_run.vehicles.distance_m > 20.0


@pytest.mark.parametrize("keys, needle, field, what", [
    ("      name: boat\n      count: 0\n      spacing_m: 10\n", "count:", "vehicles[0].grid.count",
     "expected an integer >= 1, got 0"),
    ("      name: boat\n      count: 3\n      columns: 0\n      spacing_m: 10\n", "columns:", "vehicles[0].grid.columns",
     "expected an integer >= 1"),
    ("      name: boat\n      count: 3\n", "- grid:", "vehicles[0].grid", "missing required key 'spacing_m'"),
    ("      name: boat\n      count: 3\n      spacing_m: -5\n", "spacing_m:", "vehicles[0].grid.spacing_m",
     "expected a number > 0"),
    ("      name: boat\n      count: 3\n      spacing_m: {north_m: 5, west_m: 2}\n", "spacing_m:",
     "vehicles[0].grid.spacing_m.west_m", "unknown key 'west_m'"),
    ("      name: boat\n      count: 10\n      spacing_m: 5\n      system_ids_from: 250\n", "system_ids_from:",
     "vehicles[0].grid.system_ids_from", "expected an integer >= 1 and <= 246, got 250"),
    ("      name: boat\n      count: 300\n      spacing_m: 5\n      system_ids_from: 1\n", "system_ids_from:",
     "vehicles[0].grid.system_ids_from", "a grid of 300 vehicles cannot have system ids"),
    ("      name: boat\n      count: 3\n      spacing_m: 5\n      colums: 2\n", "colums:",
     "vehicles[0].grid.colums", "did you mean 'columns'"),
    ("      name: boat\n      count: 3\n      spacing_m: 100000\n", "mission:", "vehicles[0].grid.mission",
     "boat-2: moved by (0, 100000) m, the waypoint (40, 100000) m lies beyond 100 km of home"),
])
def test_a_bad_grid_is_refused_at_its_line_and_key(tmp_path, keys, needle, field, what):
    path = _grid(tmp_path, keys)
    with pytest.raises(MissionError) as ei:
        load_fleet(path)
    msg = str(ei.value)
    assert msg.startswith(f"{path}:{_line(path, needle)}: {field}: "), msg
    assert what in msg, msg


def test_a_grid_of_a_global_frame_mission_is_refused_at_its_mission(tmp_path):
    glob = _square(frame="frame: global\n").replace(str([[float(n), float(e)] for n, e in SQUARE]),
                                                    "[[31.3004, 121.4], [31.3004, 121.4004], [31.3, 121.4004]]")
    assert "31.3004" in glob
    path = _grid(tmp_path, "      name: boat\n      count: 2\n      spacing_m: 10\n", mission=glob)
    with pytest.raises(MissionError, match=rf"^{path}:{_line(path, 'mission:')}: vehicles\[0\].grid.mission: "
                                           r"boat-1: only a mission in frame local can be moved"):
        load_fleet(path)


def test_a_grid_and_a_vehicle_of_its_own_may_not_share_a_name_or_an_id(tmp_path):
    own = "  - name: boat-2\n    system_id: 7\n    mission: square.yaml\n"
    path = _grid(tmp_path, "      name: boat\n      count: 3\n      spacing_m: 100\n      system_ids_from: 1\n",
                 before=own)
    with pytest.raises(MissionError, match=rf"^{path}:{_line(path, '    name: boat')}: vehicles\[1\].grid.name: "
                                           r"expected a name no other vehicle has; 'boat-2' is taken"):
        load_fleet(path)
    path = _grid(tmp_path, "      name: boat\n      count: 3\n      spacing_m: 100\n      system_ids_from: 5\n",
                 before=own.replace("boat-2", "mine"))
    with pytest.raises(MissionError, match=rf"^{path}:{_line(path, 'system_ids_from')}: "
                                           r"vehicles\[1\].grid.system_ids_from: expected a system id no other "
                                           r"vehicle has; 7 is mine's"):
        load_fleet(path)


def test_a_grid_without_ids_cannot_be_served_over_mavlink_and_says_which_key_it_needs(tmp_path):
    path = _grid(tmp_path, "      name: boat\n      count: 3\n      spacing_m: 100\n")
    assert [m.system_id for m in load_fleet(path).members] == [None] * 3
    with pytest.raises(MissionError, match=rf"^{path}:{_line(path, '- grid:')}: vehicles\[0\].grid: missing "
                                           r"required key 'system_ids_from': a vehicle served over MAVLink"):
        load_fleet(path, need_system_ids=True)
    path = _grid(tmp_path, "      name: boat\n      count: 3\n      spacing_m: 100\n", after="    name: x\n")
    with pytest.raises(MissionError, match=r"vehicles\[0\].name: unknown key 'name'; allowed keys: grid"):
        load_fleet(path)
