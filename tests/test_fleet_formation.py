"""Formations in a fleet file and in the in-process world: validation, a leader-follower survey,
a lost leader, and a consensus formation that loses a member.

The world passes each vehicle's GLOBAL_POSITION_INT and ATTITUDE values to the others
(uvpilot/sitl/formation_links.py), so what a follower hears is what it would hear over MAVLink.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.errors import MissionError
from uvpilot.loading.fleet import load_fleet, parse_fleet
from uvpilot.formation.neighbour import messages_from_nav, neighbour_from_messages
from uvpilot.models.signals import NavState
from uvpilot.sitl.world import run_fleet

from conftest import ROOT, SHIPPED_FORMATION as FORMATION

CONSENSUS = ROOT / "missions" / "fleet-usv-consensus.yaml"


def _boat(north: float, east: float, vehicle: str = "usv") -> str:
    body = ("vessel: thesis-3.1" if vehicle == "usv" else "airframe: thesis-4.1")
    up = "" if vehicle == "usv" else ", 2"
    return f"""
      vehicle: {vehicle}
      {body}
      speed_mps: 1.5
      waypoints: [[100, 0{up}]]
      sim: {{start: {{north_m: {north}, east_m: {east}, heading_deg: 0}}, duration_s: 60, dt_s: 0.02}}"""


def _fleet(formation: str, third: str = "usv") -> str:
    members = [("a", 1, _boat(0, 0)), ("b", 2, _boat(-15, -12)), ("c", 3, _boat(-15, 12, third))]
    body = "".join(f"\n  - name: {n}\n    system_id: {s}\n    mission:{m}" for n, s, m in members)
    return f"vehicles:{body}\nformation:\n{formation}"


_LF = """  kind: leader_follower
  leader: a
  avoidance: {d_max_m: 10, d_min_m: 5}
  members:
    - {name: b, forward_m: -15, right_m: -12}
    - {name: c, forward_m: -15, right_m: 12}
"""


def _line_of(text: str, needle: str) -> int:
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


@pytest.mark.parametrize("formation, needle, field, what", [
    (_LF.replace("leader: a", "leader: z"), "leader: z", "formation.leader", "expected a vehicle of the fleet"),
    (_LF.replace("{name: c, forward_m: -15, right_m: 12}", "{name: c, forward_m: -15, right_m: 12, leader: c}"),
     "leader: c}", "formation.members[1].leader", "'c' cannot follow itself"),
    (_LF.replace("{name: b, forward_m: -15, right_m: -12}", "{name: b, forward_m: -15, right_m: -12, leader: c}")
        .replace("{name: c, forward_m: -15, right_m: 12}", "{name: c, forward_m: -15, right_m: 12, leader: b}"),
     "name: b,", "formation.members[0].leader", "b -> c -> b is a cycle"),
    (_LF.replace("{name: b, forward_m: -15, right_m: -12}", "{name: b, forward_m: -3, right_m: -2}"),
     "name: b,", "formation.members[0].forward_m", "closer than the avoidance's d_min_m = 5"),
    (_LF.replace("right_m: 12}", "right_m: -10}"), "name: c,", "formation.members[1].forward_m",
     "the places of b and c are 2 m apart"),
    (_LF.replace("{name: b,", "{name: a,"), "name: a,", "formation.members[0].name", "'a' is the formation's leader"),
    (_LF + "  graph: [[a, b]]\n", "graph:", "formation.graph", "graph is for kind: consensus"),
    ("""  kind: consensus
  reference: {speed_mps: 1.5}
  avoidance: {d_max_m: 10, d_min_m: 5}
  members:
    - {name: a, forward_m: 10, right_m: 0}
    - {name: b, forward_m: 0, right_m: 10}
    - {name: c, forward_m: 0, right_m: -10}
  graph: [[a, b], [b, c]]
""", "graph:", "formation.graph", "losing b would split the graph"),
    (_LF + "  leader_motion: {speed_mps: 0, turn_rate_deg_s: 0.5}\n", "leader_motion:",
     "formation.leader_motion.speed_mps", "expected a number > 0"),
    (_LF + "  leader_motion: {speed_mps: 1.5, turn_deg_s: 0.5}\n", "leader_motion:",
     "formation.leader_motion.turn_deg_s", "unknown key 'turn_deg_s'"),
    ("""  kind: consensus
  reference: {speed_mps: 1.5}
  leader_motion: {speed_mps: 1.5}
  avoidance: {d_max_m: 10, d_min_m: 5}
  members:
    - {name: a, forward_m: 10, right_m: 0}
""", "leader_motion:", "formation.leader_motion", "a consensus formation has no leader"),
])
def test_formation_errors_name_the_file_line_and_field(formation: str, needle: str, field: str, what: str) -> None:
    text = _fleet(formation)
    with pytest.raises(MissionError) as ei:
        parse_fleet(text, "f.yaml", base_dir=ROOT)
    msg = str(ei.value)
    assert msg.startswith(f"f.yaml:{_line_of(text, needle)}: {field}: "), msg
    assert what in msg, msg


def test_a_quadrotor_cannot_be_placed_in_a_formation() -> None:
    text = _fleet(_LF, third="quadrotor")
    with pytest.raises(MissionError, match=r"formation.members\[1\].name: 'c' is a quadrotor, which cannot fly"):
        parse_fleet(text, "f.yaml", base_dir=ROOT)


def test_a_leader_given_a_motion_must_be_able_to_fly_references() -> None:
    lf = (_LF.replace("leader: a", "leader: c").replace("{name: c, forward_m: -15, right_m: 12}",
                                                       "{name: a, forward_m: 15, right_m: 12}")
          + "  leader_motion: {speed_mps: 1.5, turn_rate_deg_s: 1}\n")
    text = _fleet(lf, third="quadrotor")
    with pytest.raises(MissionError, match=rf"f.yaml:{_line_of(text, 'leader_motion:')}: formation.leader_motion: "
                                           r"the leader 'c' is a quadrotor, which cannot fly speed and turn-rate"):
        parse_fleet(text, "f.yaml", base_dir=ROOT)


def test_what_a_follower_hears_is_what_global_position_int_and_attitude_carry() -> None:
    nav = NavState(12.3456, 101.23456, -57.891, 0.0, 1.23456, -0.5, 0.0, 0.0, 0.0, 0.7, 0.0, 0.0, 0.0123)
    msg = messages_from_nav(7, nav, 31.3, 121.4)
    assert (msg.vx_cm_s, msg.vy_cm_s, msg.time_boot_ms) == (123, -50, 12346)
    heard = neighbour_from_messages(msg, 31.3, 121.4)
    # degE7 is 1.1 cm in latitude and 0.95 cm in longitude at 31.3 deg: the position comes back within that
    assert heard.state.north_m == pytest.approx(101.23456, abs=0.006)
    assert heard.state.east_m == pytest.approx(-57.891, abs=0.005)
    assert heard.state.speed_mps == pytest.approx(math.hypot(1.23, 0.5), abs=1e-12)
    assert heard.state.heading_rad == pytest.approx(0.7, abs=1e-7) and heard.t_s == 12.346


@pytest.mark.slow
def test_the_shipped_formation_keeps_its_places_around_the_survey(shipped_formation_run) -> None:
    fleet, run = shipped_formation_run
    assert run.completed, run.failures
    d = run.as_dict()
    assert d["min_separation"]["distance_m"] > fleet.collision_distance_m
    # the buoy is inside charlie's avoidance range (d_max 10 m) and charlie stays clear of it
    clear = d["min_obstacle_clearance"]
    assert clear["between"] == ["charlie", "buoy"] and 0.0 < clear["distance_m"] < 10.0
    for name in ("bravo", "charlie"):
        s = d["formation"][name]
        assert s["status"] == "following"
        # once formed (five time constants of the gain rule), within 5 % of the 19.2 m spacing
        assert s["max_forward_error_m"] < 0.05 * 19.2 and s["max_lateral_error_m"] < 0.05 * 19.2


@pytest.mark.slow
def test_followers_of_a_silent_leader_hold_then_loiter_at_the_stated_times() -> None:
    """Leader silent from 100 s: stale once older than the 2 s timeout, then 10 s holding, then lost."""
    text = FORMATION.read_text() + "losses:\n  - {vehicle: alpha, at_s: 100}\n"
    fleet = parse_fleet(text, str(FORMATION), base_dir=FORMATION.parent)
    run = run_fleet(fleet)
    assert not run.completed
    for name in ("bravo", "charlie"):
        rec = run.formation[name]
        t = np.array(rec.t_s)
        status = np.array(rec.status)
        # the last message sent before 100 s is from t = 99.98 s; stale after 101.98 s
        first_hold = t[status == "holding"][0]
        assert first_hold == pytest.approx(99.98 + 2.0 + 0.02, abs=1e-6)
        assert rec.lost_at_s == pytest.approx(first_hold + 10.0, abs=1e-6)
        holding = (t >= first_hold) & (t < rec.lost_at_s)
        assert set(status[holding]) == {"holding"}
        assert run.runs[name].summary.completed is False


@pytest.mark.slow
def test_consensus_holds_the_diamond_when_a_member_is_lost() -> None:
    fleet = load_fleet(CONSENSUS)
    run = run_fleet(fleet)
    assert not run.failures
    assert run.formation["delta"].status[-1] == "lost"
    assert run.formation["delta"].lost_at_s == pytest.approx(150.0 + 2.0 + 10.0, abs=0.05)
    for name in ("alpha", "bravo", "charlie"):
        rec = run.formation[name]
        t = np.array(rec.t_s)
        x = np.array(rec.errors_m["disagreement_m"])
        assert rec.status[-1] == "following" and run.runs[name].summary.completed
        # formed before the loss and again after it, to within 0.5 m of agreement on where the diamond is
        assert np.all(x[(t >= 100.0) & (t < 150.0)] < 0.5)
        assert np.all(x[t >= 250.0] < 0.5)
