"""A world of many vehicles: fleet files, separations, and missions/fleet-three-boats.yaml flown
in one process and over MAVLink (one SITL world, three daemons), which must agree to the bit."""

from __future__ import annotations

import asyncio
import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import MissionError
from uvpilot.loading.fleet import Obstacle, describe_fleet, is_fleet_text, load_fleet, parse_fleet
from uvpilot.mavlink.gcs_client import command_long, upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.transport import open_endpoint
from uvpilot.service.ground_station import MissionProgress, announce_and_wait, watch_mission
from uvpilot.sitl.inprocess import run_mission
from uvpilot.sitl.trace import Trace
from uvpilot.sitl.world import SeparationMonitor, World, run_fleet

from conftest import ROOT, config_text
from conftest import free_udp_ports
from uvpilot.service.demo import stop_process

FLEET = ROOT / "missions" / "fleet-three-boats.yaml"


def _mission(start: str = "{north_m: 0, east_m: 0, heading_deg: 0}", dt: str = "", home: str = "") -> str:
    return f"""
      vehicle: usv
      vessel: thesis-3.1
      speed_mps: 1.5
      {home}
      waypoints: [[20, 0], [40, 0]]
      sim: {{start: {start}, duration_s: 60{dt}}}"""


def _fleet(*members: str, extra: str = "") -> str:
    body = "".join(f"""
  - name: {name}
    system_id: {sid}
    mission:{m}""" for name, sid, m in members)
    return f"vehicles:{body}\n{extra}"


# ------------------------------------------------------------------ the file

def test_a_fleet_file_is_told_from_a_mission_file():
    assert is_fleet_text(FLEET.read_text())
    assert not is_fleet_text((ROOT / "missions" / "lake-survey.yaml").read_text())
    assert not is_fleet_text("vehicles: [\n")  # not YAML at all


def test_the_shipped_fleet_reads_as_three_boats_on_one_home():
    f = load_fleet(FLEET)
    assert [(m.name, m.system_id, m.mission.vehicle) for m in f.members] == [
        ("alpha", 1, "usv"), ("bravo", 2, "usv"), ("charlie", 3, "usv")]
    assert len({m.mission.home for m in f.members}) == 1 and f.dt_s == 0.02 and f.duration_s == 500.0
    assert f.collision_distance_m == 3.0 and [o.name for o in f.obstacles] == ["buoy", "work boat"]


@pytest.mark.parametrize("text, where, what", [
    (_fleet(("a", 1, _mission()), ("a", 2, _mission())), ":11: vehicles[1].name", "'a' is taken"),
    (_fleet(("a", 1, _mission()), ("b", 1, _mission())), ":12: vehicles[1].system_id", "1 is a's"),
    (_fleet(("a", 1, _mission()), ("b", 2, _mission(home="home: {lat_deg: 31.3, lon_deg: 121.4}"))),
     ":13: vehicles[1].mission", "expected the same home as a"),
    (_fleet(("a", 1, _mission()), ("b", 2, _mission(dt=", dt_s: 0.05"))), ":13: vehicles[1].mission",
     "expected sim.dt_s 0.02 s"),
    (_fleet(("a", 1, _mission().replace("speed_mps: 1.5", "speed_mps: -1"))), ":7: vehicles[0].mission.speed_mps",
     "expected a number > 0"),
    (_fleet(("a", 0, _mission())), ":3: vehicles[0].system_id", "expected an integer >= 1"),
    ("vehicles: []\n", ":1: vehicles", "expected at least one vehicle"),
    (_fleet(("a", 1, _mission()), extra="obstacles: [{name: r, north_m: 1, east_m: 2, radius_m: 0}]"),
     ":11: obstacles[0].radius_m", "expected a number > 0"),
    (_fleet(("a", 1, _mission()), extra="obstacles: [{name: a, north_m: 1, east_m: 2, radius_m: 1}]"),
     ":11: obstacles[0].name", "'a' is taken"),
    (_fleet(("a", 1, _mission()), extra="colision_distance_m: 2"), ":11: colision_distance_m",
     "did you mean 'collision_distance_m'"),
    (_fleet(("a", 1, _mission()), extra="trace_every_s: 0.03"), ":11: trace_every_s",
     "expected a whole number of the vehicles' sim.dt_s (0.02 s), got 0.03"),
    (_fleet(("a", 1, _mission()), extra="trace_every_s: 0.01"), ":11: trace_every_s",
     "expected a whole number of the vehicles' sim.dt_s (0.02 s), got 0.01"),
    (_fleet(("a", 1, _mission()), extra="trace_every_s: 0"), ":11: trace_every_s", "expected a number > 0"),
])
def test_fleet_errors_name_the_file_line_and_field(text, where, what):
    with pytest.raises(MissionError) as ei:
        parse_fleet(text, "f.yaml", base_dir=ROOT)
    assert str(ei.value).startswith(f"f.yaml{where}: "), str(ei.value)
    assert what in str(ei.value), str(ei.value)


def test_a_thinned_fleet_says_how_often_it_keeps_a_trace_row():
    f = parse_fleet(_fleet(("a", 1, _mission()), extra="trace_every_s: 1.5"), "f.yaml", base_dir=ROOT)
    assert f.trace_every_s == 1.5 and f.trace_every_steps == 75
    assert describe_fleet(f).endswith(", sim 60 s, a trace row every 1.5 s")
    every_step = parse_fleet(_fleet(("a", 1, _mission())), "f.yaml", base_dir=ROOT)
    assert every_step.trace_every_steps == 1 and describe_fleet(every_step).endswith(", sim 60 s")


def _boats_without_ids(n: int) -> str:
    """``n`` boats on a 50 m grid, none with a system id, each heading 30 m north for 4 s."""
    boats = "".join(f"""
  - name: v{i:03d}
    mission: {{vehicle: usv, vessel: thesis-3.1, home: {{lat_deg: 31.3, lon_deg: 121.4}}, speed_mps: 1.5,
              waypoints: [[{50 * (i // 16) + 30}, {50 * (i % 16)}]],
              sim: {{start: {{north_m: {50 * (i // 16)}, east_m: {50 * (i % 16)}, heading_deg: 0, speed_mps: 1.5}},
                    duration_s: 4}}}}""" for i in range(n))
    return f"vehicles:{boats}\n"


def test_a_fleet_in_one_process_may_leave_out_system_ids_and_hold_more_than_255_vehicles(tmp_path):
    fleet = parse_fleet(_boats_without_ids(256), "f.yaml", base_dir=ROOT)
    assert len(fleet.members) == 256 and {m.system_id for m in fleet.members} == {None}
    assert "256 vehicles: v000 (usv), v001 (usv), v002 (usv) and 253 more;" in describe_fleet(fleet)
    run = run_fleet(fleet)
    assert len(run.batched) == 256 and run.vehicles is not None and run.vehicles.distance_m == pytest.approx(50, abs=1)
    assert all(r.trace.column("north_m")[-1] > r.trace.column("north_m")[0] + 4.0 for r in run.runs.values())
    # served over MAVLink, each vehicle needs its system id: refused at the first without, before anything starts
    path = tmp_path / "boats.yaml"
    path.write_text(_boats_without_ids(2))
    out = subprocess.run([sys.executable, "-m", "uvpilot.cli", "sitl", "--world", str(path), "--lockstep",
                          "--connect", "udpout:127.0.0.1:9"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2, out.stderr
    assert f"{path}:2: vehicles[0]: missing required key 'system_id': a vehicle served over MAVLink needs its " \
           "own, 1..255" in out.stderr, out.stderr


def test_a_fleet_with_a_formation_needs_every_vehicles_system_id():
    text = (ROOT / "missions" / "fleet-usv-formation.yaml").read_text()
    line = next(i for i, ln in enumerate(text.splitlines(), 1) if ln.strip() == "system_id: 2")
    with pytest.raises(MissionError) as ei:
        parse_fleet(text.replace("    system_id: 2\n", ""), "f.yaml", base_dir=ROOT / "missions")
    assert str(ei.value).startswith(f"f.yaml:{line - 1}: vehicles[1]: missing required key 'system_id': a fleet "
                                    "with a formation needs each vehicle's"), str(ei.value)


def test_a_member_without_a_sim_world_is_refused():
    text = _fleet(("a", 1, _mission().replace("      sim: {start: {north_m: 0, east_m: 0, heading_deg: 0}, "
                                              "duration_s: 60}", "")))
    with pytest.raises(MissionError, match="vehicles\\[0\\].mission: a fleet member's mission needs a sim"):
        parse_fleet(text, "f.yaml", base_dir=ROOT)


def test_a_member_mission_may_be_a_file_beside_the_fleet(tmp_path):
    (tmp_path / "lane.yaml").write_text(_mission().replace("\n      ", "\n"))
    (tmp_path / "f.yaml").write_text("vehicles:\n  - {name: a, system_id: 4, mission: lane.yaml}\n"
                                     "  - {name: b, system_id: 5, mission: nothere.yaml}\n")
    with pytest.raises(MissionError, match=r"f.yaml:3: vehicles\[1\].mission: expected a mission file"):
        load_fleet(tmp_path / "f.yaml")
    (tmp_path / "f.yaml").write_text("vehicles:\n  - {name: a, system_id: 4, mission: lane.yaml}\n")
    f = load_fleet(tmp_path / "f.yaml")
    assert f.members[0].mission.source == str(tmp_path / "lane.yaml")


# ------------------------------------------------------------------ separations, by hand

def test_obstacles_move_at_their_velocity():
    o = Obstacle("ferry", 2070.0, 368.0, 10.0, north_mps=-20.0, east_mps=-5.0)  # (274)'s obstacle, as an example
    assert o.position_ne_m(0.0) == (2070.0, 368.0)
    assert o.position_ne_m(10.0) == (1870.0, 318.0)


def test_the_separation_monitor_keeps_the_closest_pair_and_clearance():
    mon = SeparationMonitor(["a", "b", "c"], [Obstacle("rock", 0.0, 10.0, 2.0)])
    # a-b 5 m apart (3-4-5), c far away; rock centre 10 m east of a: clearance 10 - 2 = 8 m for a
    mon.update(0.0, np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [100.0, 0.0, 0.0]]))
    assert mon.vehicles is not None and mon.vehicles.between == ("a", "b") and mon.vehicles.distance_m == 5.0
    assert mon.obstacle is not None and mon.obstacle.between == ("b", "rock")
    assert mon.obstacle.distance_m == pytest.approx(math.hypot(3.0, 6.0) - 2.0)
    # later, b and c closer (1 m, one above the other), and a inside the rock: both minima move
    mon.update(2.5, np.array([[0.0, 9.0, 0.0], [50.0, 0.0, 0.0], [50.0, 0.0, -1.0]]))
    assert (mon.vehicles.between, mon.vehicles.distance_m, mon.vehicles.t_s) == (("b", "c"), 1.0, 2.5)
    assert (mon.obstacle.between, mon.obstacle.distance_m, mon.obstacle.t_s) == (("a", "rock"), -1.0, 2.5)
    # a wider spacing afterwards changes neither
    mon.update(5.0, np.array([[0.0, 0.0, 0.0], [500.0, 0.0, 0.0], [-500.0, 0.0, 0.0]]))
    assert mon.vehicles.t_s == 2.5 and mon.obstacle.t_s == 2.5


def test_a_world_steps_only_vehicles_of_one_period():
    m = load_fleet(FLEET).members[0].mission
    k = m.kind
    fast = k.plant(k.load_params(m.vessel), m.sim)
    slow = k.plant(k.load_params(m.vessel), dataclasses.replace(m.sim, dt_s=0.05))
    with pytest.raises(ValueError, match="one period"):
        World(["a", "b"], [fast, slow])


# ------------------------------------------------------------------ the shipped fleet in one process

@pytest.fixture(scope="module")
def fleet_run():
    fleet = load_fleet(FLEET)
    return fleet, run_fleet(fleet)


@pytest.mark.slow
def test_every_boat_completes_and_none_comes_closer_than_the_collision_distance(fleet_run):
    fleet, run = fleet_run
    assert run.completed and run.failures == []
    for m in fleet.members:
        s = run.runs[m.name].summary
        assert s.completed and s.waypoints_reached == s.waypoints_total == len(m.mission.route())
    # measured: alpha and bravo pass 7.5 m apart at 161 s, alpha passes the buoy with 3.6 m to spare
    assert run.vehicles is not None and run.vehicles.between == ("alpha", "bravo")
    assert 3.0 < run.vehicles.distance_m < 15.0
    assert run.obstacle is not None and 0.0 < run.obstacle.distance_m < 10.0
    d = run.as_dict()
    assert set(d["vehicles"]) == {"alpha", "bravo", "charlie"} and d["min_separation"]["between"] == ["alpha", "bravo"]


@pytest.mark.slow
def test_each_boat_flies_in_the_fleet_as_it_flies_alone(fleet_run):
    # nothing couples the boats (they only watch each other's separation): each trajectory is its solo run's
    fleet, run = fleet_run
    for m in fleet.members:
        alone = run_mission(m.mission).trace
        together = run.runs[m.name].trace
        n = len(alone)
        assert n > 1000 and len(together) >= n
        for col in ("t_s", "north_m", "east_m", "psi_rad", "u_mps", "r_rad_s"):
            assert np.array_equal(alone.column(col), together.column(col)[:n]), (m.name, col)


@pytest.mark.slow
def test_a_crossing_too_close_fails_the_run_and_says_who_and_when():
    text = FLEET.read_text().replace("start: {north_m: 80, east_m: 130, heading_deg: 270",
                                     "start: {north_m: 80, east_m: 90, heading_deg: 270")
    run = run_fleet(parse_fleet(text, str(FLEET)))
    assert not run.completed and all(r.summary.completed for r in run.runs.values())
    assert run.vehicles is not None and run.vehicles.distance_m < 3.0
    assert len(run.failures) == 1 and run.failures[0].startswith("alpha and bravo came within ")


@pytest.mark.slow
def test_uvpilot_sim_of_a_fleet_prints_each_boat_and_the_separations(tmp_path):
    out = subprocess.run([sys.executable, "-m", "uvpilot.cli", "sim", str(FLEET), "--json"], capture_output=True,
                         text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    import json

    d = json.loads(out.stdout)
    assert d["completed"] and set(d["vehicles"]) == {"alpha", "bravo", "charlie"}
    assert d["min_separation"]["between"] == ["alpha", "bravo"] and d["min_separation"]["distance_m"] > 3.0
    assert d["min_obstacle_clearance"]["distance_m"] > 0.0 and list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------ over MAVLink: one world, three daemons or one

def _daemon_config(member, ap_port: int, gcs_port: int, log_dir: Path) -> str:
    assert member.mission.guidance.path == "straight"
    return f"system_id: {member.system_id}\n" + config_text(ap_port=ap_port, gcs_port=gcs_port, log_dir=log_dir,
                                                            lockstep=True, path="straight")


async def _command(ep, sysid: int, cmd: int, p1: float = 0.0) -> int:  # type: ignore[no-untyped-def]
    for _ in range(20):
        r = await command_long(ep, sysid, 1, cmd, (p1, 0, 0, 0, 0, 0, 0), timeout_s=0.5, retries=3)
        if r != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED:
            return r
        await asyncio.sleep(0.5)
    return r


def _heartbeat_sources(tlog: Path, mav_type: int) -> list[tuple[int, int]]:
    """(system, component) of every HEARTBEAT of ``mav_type`` in a .tlog, sent or received."""
    conn = mavutil.mavlink_connection(str(tlog), dialect="common")
    out = []
    while (m := conn.recv_match(type="HEARTBEAT")) is not None:
        if m.type == mav_type:
            out.append((m.get_srcSystem(), m.get_srcComponent()))
    return out


@pytest.mark.slow
@pytest.mark.asyncio
@pytest.mark.parametrize("one_daemon", [False, True], ids=["a daemon each", "one daemon for all"])
async def test_the_fleet_over_mavlink_is_the_in_process_fleet_to_the_bit(fleet_run, tmp_path, one_daemon):
    fleet, local = fleet_run
    ports = free_udp_ports(2 * len(fleet.members))
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    procs: list[subprocess.Popen] = []  # type: ignore[type-arg]

    def popen(args: list[str], log: str) -> subprocess.Popen:  # type: ignore[type-arg]
        fh = (tmp_path / log).open("w")
        p = subprocess.Popen([sys.executable, "-m", "uvpilot.cli", *args], stdout=fh, stderr=subprocess.STDOUT,
                             cwd=tmp_path, env=env)
        procs.append(p)
        return p

    def logs() -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()[-2000:]}" for p in sorted(tmp_path.glob("*.log")))

    def log_dir(m) -> Path:  # type: ignore[no-untyped-def]
        return tmp_path / ("daemon" if one_daemon else f"daemon-{m.name}")  # one daemon: one shared directory

    eps = []
    try:
        configs = []
        for i, m in enumerate(fleet.members):
            cfg = tmp_path / f"{m.name}.yaml"
            cfg.write_text(_daemon_config(m, ports[2 * i], ports[2 * i + 1], log_dir(m)))
            configs.append(cfg)
        if one_daemon:
            popen(["run", *(a for c in configs for a in ("--config", str(c)))], "daemon.log")
        else:
            for m, cfg in zip(fleet.members, configs):
                popen(["run", "--config", str(cfg)], f"daemon-{m.name}.log")
        connects = [a for i in range(len(fleet.members)) for a in ("--connect", f"udpout:127.0.0.1:{ports[2 * i]}")]
        popen(["sitl", "--world", str(FLEET), *connects, "--lockstep", "--log", str(tmp_path / "sitl")], "sitl.log")
        for i, m in enumerate(fleet.members):
            ep = await open_endpoint(f"udpout:127.0.0.1:{ports[2 * i + 1]}", source_system=255,
                                     source_component=mavlink2.MAV_COMP_ID_MISSIONPLANNER)
            eps.append(ep)
            assert await announce_and_wait(ep, m.system_id, timeout_s=30.0) is not None, logs()
            items = mission_to_items(m.mission)
            assert await upload_mission(ep, items, m.system_id, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
        # arm every boat first: an armed boat that holds answers no frame, so the world waits at t = 0
        # until every boat has started, and all three start from the same frame as in-process
        for ep, m in zip(eps, fleet.members):
            assert await _command(ep, m.system_id, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == \
                mavlink2.MAV_RESULT_ACCEPTED, logs()
        for ep, m in zip(eps, fleet.members):
            assert await _command(ep, m.system_id, mavlink2.MAV_CMD_MISSION_START) == mavlink2.MAV_RESULT_ACCEPTED, \
                logs()
        progress = await asyncio.gather(*(
            watch_mission(ep, MissionProgress(len(mission_to_items(m.mission))), wall_timeout_s=240.0)
            for ep, m in zip(eps, fleet.members)))
        assert all(p.completed for p in progress), logs()
    finally:
        for ep in eps:
            ep.close()
        codes = [stop_process(p) for p in reversed(procs)]
    assert codes == [0] * len(procs), logs()
    for m in fleet.members:
        over = Trace.read_csv(tmp_path / "sitl" / f"sitl-truth-{m.name}.csv")
        mine = local.runs[m.name].trace
        n = min(len(over), len(mine))
        assert n > 10_000, (m.name, len(over), len(mine))
        for col in ("t_s", "north_m", "east_m", "psi_rad", "u_mps", "v_mps", "r_rad_s"):
            assert np.array_equal(over.column(col)[:n], mine.column(col)[:n]), (m.name, col)
        # each vehicle beats with its own system id on each of its links, and only there: its companion
        # HEARTBEAT (an onboard controller) to its autopilot, its vehicle HEARTBEAT (a boat) to its ground station
        tag = f"-sys{m.system_id}" if one_daemon else ""
        (ap_tlog,) = log_dir(m).glob(f"*{tag}-autopilot.tlog")
        (gcs_tlog,) = log_dir(m).glob(f"*{tag}-gcs.tlog")
        companion = _heartbeat_sources(ap_tlog, mavlink2.MAV_TYPE_ONBOARD_CONTROLLER)
        assert len(companion) >= 3 and set(companion) == {(m.system_id, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER)}
        boat = _heartbeat_sources(gcs_tlog, mavlink2.MAV_TYPE_SURFACE_BOAT)
        assert len(boat) >= 3 and set(boat) == {(m.system_id, 1)}


def _line_of(text: str, key: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith(f"{key}:"))


@pytest.mark.parametrize("clash", ["system id", "listening port", "state directory"])
def test_one_daemon_refuses_two_vehicles_that_would_clash_and_starts_nothing(tmp_path, clash):
    ap_a, gcs_a, ap_b, gcs_b = free_udp_ports(4)
    a = "system_id: 1\n" + config_text(ap_port=ap_a, gcs_port=gcs_a, log_dir=tmp_path / "logs", lockstep=True,
                                       state_dir=tmp_path / "state-a")
    b = "system_id: 2\n" + config_text(ap_port=ap_b, gcs_port=gcs_b, log_dir=tmp_path / "logs", lockstep=True,
                                       state_dir=tmp_path / "state-b")
    if clash == "system id":
        b, key, field, said = b.replace("system_id: 2", "system_id: 1"), "system_id", "system_id", "system id 1"
    elif clash == "listening port":  # b's ground stations on a's autopilot port
        b, key, field, said = b.replace(f":{gcs_b}", f":{ap_a}"), "gcs", "gcs.url", f"udp port {ap_a}"
    else:
        b, key, field, said = b.replace("state-b", "state-a"), "state", "state.dir", \
            f"state directory {tmp_path / 'state-a'}"
    (tmp_path / "a.yaml").write_text(a)
    (tmp_path / "b.yaml").write_text(b)
    out = subprocess.run([sys.executable, "-m", "uvpilot.cli", "run", "--config", str(tmp_path / "a.yaml"),
                          "--config", str(tmp_path / "b.yaml")], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().splitlines()[-1] == (
        f"uvpilot: {tmp_path / 'b.yaml'}:{_line_of(b, key)}: {field}: {said} is also {tmp_path / 'a.yaml'}'s; "
        "each vehicle of one daemon needs its own")
    # refused before anything started: no link opened, no log or state written
    assert "uvpilot daemon:" not in out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.yaml", "b.yaml"]


def test_a_link_override_is_refused_for_more_than_one_vehicle(tmp_path):
    out = subprocess.run([sys.executable, "-m", "uvpilot.cli", "run", "--config", "usv-sitl", "--config",
                          "usv-sitl", "--gcs", "udpin:127.0.0.1:14999"], capture_output=True, text=True, timeout=120,
                         cwd=tmp_path)
    assert out.returncode == 2 and "uvpilot: <command line>: --gcs: overrides the link of one vehicle" in out.stderr
    assert list(tmp_path.iterdir()) == []
