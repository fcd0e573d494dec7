"""A formation flown over MAVLink: one daemon per vehicle, followers in FOLLOW, their leader's
state heard only as GLOBAL_POSITION_INT and ATTITUDE on the peer links.

The pure parts (the peer messages, the ``formation:`` section, the supervisor's FOLLOW with
injected time) are tested here with no socket; the end-to-end test flies
missions/fleet-usv-formation.yaml with ``uvpilot sitl --world --lockstep`` and three daemons and
requires the trajectories of the in-process run (uvpilot.sitl.world.run_fleet) to the bit.
"""

from __future__ import annotations

import asyncio
import math
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.errors import ConfigError
from uvpilot.formation import impedance
from uvpilot.formation.neighbour import messages_from_nav, neighbour_from_messages
from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.formation_member import load_vehicle_config, parse_vehicle_config
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.gcs_client import command_long, upload_mission
from uvpilot.mavlink.mission_items import mission_to_items
from uvpilot.mavlink.peer_state import PeerAssembler, peer_messages
from uvpilot.models.signals import NavState
from uvpilot.service.ground_station import MissionProgress, watch_mission
from uvpilot.supervisor.events import (AnswerGcs, AwaitNeighbours, ControlTick, FromGcs, FromPeer, MonitorTick,
                                       NeighboursWaited, SendAutopilot, SendPeers)
from uvpilot.supervisor.supervisor import Supervisor
from uvpilot.vehicles.modes import Mode

from conftest import ROOT, SHIPPED_FORMATION, FleetWorld, config_text
from test_supervisor import DENIED, OK, texts, wire

FORMATION = SHIPPED_FORMATION
SET_MODE = mavlink2.MAV_CMD_DO_SET_MODE
CUSTOM = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
FOLLOW = 6  # ArduPilot Rover's FOLLOW (mode.h), what MAVProxy's `mode FOLLOW` sends


# ------------------------------------------------------------------ the peer messages

def _nav(t_s: float, north_m: float, east_m: float, vn: float, ve: float, yaw: float, r: float) -> NavState:
    return NavState(t_s, north_m, east_m, 0.0, vn, ve, 0.0, 0.0, 0.0, yaw, 0.0, 0.0, r)


@pytest.mark.parametrize("nav", [
    _nav(12.34, 101.23456, -57.891, 1.23456, -0.5, 0.7, 0.0123),
    _nav(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    _nav(388.02, -250.5, 350.25, -400.0, 1.0, -3.1, -0.7),  # vx beyond int16 cm/s: clamped on both paths
])
def test_what_crosses_the_peer_link_decodes_to_what_the_in_process_world_hands_over(nav: NavState) -> None:
    # the in-process world (formation_links) calls messages_from_nav then neighbour_from_messages on the values;
    # over MAVLink the same values are packed, sent as bytes, paired again and decoded by the same function
    sent = messages_from_nav(3, nav, 31.3, 121.4)
    pairs = PeerAssembler()
    got = [pairs.add(wire(m, 3, 1)) for m in peer_messages(sent)]
    assert got[0] is None and got[1] == sent
    assert neighbour_from_messages(got[1], 31.3, 121.4) == neighbour_from_messages(sent, 31.3, 121.4)


def test_halves_of_different_frames_or_senders_are_not_paired() -> None:
    a = peer_messages(messages_from_nav(1, _nav(1.0, 1, 2, 0, 0, 0, 0), 31.3, 121.4))
    b = peer_messages(messages_from_nav(1, _nav(1.02, 1, 2, 0, 0, 0, 0), 31.3, 121.4))
    c = peer_messages(messages_from_nav(2, _nav(1.02, 1, 2, 0, 0, 0, 0), 31.3, 121.4))
    pairs = PeerAssembler()
    assert pairs.add(wire(a[0], 1)) is None and pairs.add(wire(b[1], 1)) is None  # 1000 ms with 1020 ms
    assert pairs.add(wire(c[0], 2)) is None  # another sender's half
    done = pairs.add(wire(b[0], 1))
    assert done is not None and (done.system_id, done.time_boot_ms) == (1, 1020)


# ------------------------------------------------------------------ the formation: section

def _member_yaml(member: str, system_id: int, *, fleet: str = str(FORMATION), extra: str = "",
                 vehicle: str = "vehicle: usv\nvessel: thesis-3.1\n") -> str:
    return (vehicle + f"system_id: {system_id}\nspeed_mps: 1.5\n"
            'autopilot: {url: "udpin:127.0.0.1:14550"}\ngcs: {url: "udpin:127.0.0.1:14560"}\n'
            f"formation:\n  fleet: {fleet}\n  member: {member}\n"
            '  listen: "udpin:127.0.0.1:14601"\n  peers: ["udpout:127.0.0.1:14600"]\n' + extra)


def test_a_member_reads_its_place_leader_gains_and_peers_from_the_fleet(tmp_path: Path) -> None:
    (tmp_path / "fleets").mkdir()
    (tmp_path / "fleets" / "f.yaml").write_text(FORMATION.read_text())
    (tmp_path / "bravo.yaml").write_text(_member_yaml("bravo", 2, fleet="fleets/f.yaml", extra="  frame_wait_s: 2\n"))
    cfg = load_vehicle_config(tmp_path / "bravo.yaml")  # the fleet is found beside the configuration
    f = cfg.formation
    assert f is not None and f.member == "bravo" and f.follows and f.fleet == str(tmp_path / "fleets" / "f.yaml")
    assert dict(f.system_ids) == {"alpha": 1, "bravo": 2, "charlie": 3}
    assert f.spec.leader_of("bravo") == "alpha" and f.reference_speed_mps == 1.5  # alpha's mission speed
    assert (f.spec.neighbour_timeout_s, f.spec.hold_s, f.spec.lost_action) == (2.0, 10.0, "loiter")
    assert [o.name for o in f.obstacles] == ["buoy"] and f.frame_wait_s == 2.0
    assert f.listen is not None and f.listen.url == "udpin:127.0.0.1:14601"
    assert [p.url for p in f.peers] == ["udpout:127.0.0.1:14600"]
    lead = parse_vehicle_config(_member_yaml("alpha", 1), "alpha.yaml").formation
    assert lead is not None and not lead.follows


def _line(text: str, needle: str) -> int:
    return next(i for i, ln in enumerate(text.splitlines(), 1) if needle in ln)


@pytest.mark.parametrize("member, sid, extra, needle, field, what", [
    ("zulu", 4, "", "member:", "formation.member",
     "expected a vehicle of fleet-usv-formation.yaml (alpha, bravo, charlie), got 'zulu'"),
    ("bravo", 3, "", "system_id:", "system_id", "bravo is system 2 in fleet-usv-formation.yaml; this vehicle is "
                                                "system 3"),
    ("bravo", 2, "  frame_wait_s: 0\n", "frame_wait_s", "formation.frame_wait_s", "expected a number > 0"),
    ("bravo", 2, "  listenn: x\n", "listenn", "formation.listenn", "did you mean 'listen'"),
    ("bravo", 2, "  signing_key_file: /nonexistent/formation.key\n", "signing_key_file",
     "formation.signing_key_file", "signing key file /nonexistent/formation.key does not exist"),
])
def test_formation_errors_name_the_file_line_and_field(member: str, sid: int, extra: str, needle: str,
                                                       field: str, what: str) -> None:
    text = _member_yaml(member, sid, extra=extra)
    with pytest.raises(ConfigError) as ei:
        parse_vehicle_config(text, "m.yaml")
    msg = str(ei.value)
    assert msg.startswith(f"m.yaml:{_line(text, needle)}: {field}: "), msg
    assert what in msg, msg


def test_the_formation_key_signs_every_peer_link_and_the_listening_one(tmp_path: Path) -> None:
    key = tmp_path / "formation.key"
    key.write_bytes(bytes(32))
    key.chmod(0o600)
    (tmp_path / "bravo.yaml").write_text(_member_yaml("bravo", 2, extra="  signing_key_file: formation.key\n"))
    f = load_vehicle_config(tmp_path / "bravo.yaml").formation  # the key file is found beside the configuration
    assert f is not None and f.listen is not None
    assert [link.signing_key_file for link in (f.listen, *f.peers)] == [str(key.resolve())] * 2
    assert parse_vehicle_config(_member_yaml("bravo", 2), "m.yaml").formation.listen.signing_key_file is None
    key.chmod(0o644)
    with pytest.raises(ConfigError, match=r"bravo.yaml:\d+: formation.signing_key_file: permissions 0644"):
        load_vehicle_config(tmp_path / "bravo.yaml")


def test_a_bad_peer_url_and_a_missing_fleet_are_refused_at_their_lines(tmp_path: Path) -> None:
    text = _member_yaml("bravo", 2).replace('"udpout:127.0.0.1:14600"', '"udpout:127.0.0.1:99999"')
    with pytest.raises(ConfigError, match=r"^m.yaml:\d+: formation.peers\[0\]: expected a port number 1..65535"):
        parse_vehicle_config(text, "m.yaml")
    text = _member_yaml("bravo", 2, fleet="nowhere.yaml")
    (tmp_path / "m.yaml").write_text(text)
    with pytest.raises(ConfigError, match=rf"m.yaml:{_line(text, 'fleet:')}: formation.fleet: expected a fleet "
                                          rf"file, found none at {tmp_path / 'nowhere.yaml'}"):
        load_vehicle_config(tmp_path / "m.yaml")


def test_a_kind_that_cannot_follow_is_refused(tmp_path: Path) -> None:
    # the fleet's bravo made a quadrotor would be refused by the fleet itself; a quadrotor configuration for
    # bravo, a boat in the fleet, is refused for the kind it is
    text = _member_yaml("bravo", 2, vehicle="vehicle: quadrotor\nairframe: thesis-4.1\n")
    with pytest.raises(ConfigError) as ei:
        parse_vehicle_config(text, "m.yaml")
    assert str(ei.value).startswith(f"m.yaml:{_line(text, 'member:')}: formation.member: bravo is a usv in "
                                    "fleet-usv-formation.yaml; this vehicle is a quadrotor"), str(ei.value)


# ------------------------------------------------------------------ the supervisor in FOLLOW, time injected

ORIGIN = (47.3977, 8.5456)  # what Bench.up's GPS_GLOBAL_ORIGIN says


class Member:
    """A formation member's supervisor, its autopilot and its leader's peer link make-believe; ``t`` in s."""

    def __init__(self, text: str) -> None:
        from test_supervisor import Bench

        self.bench = Bench.__new__(Bench)
        cfg = parse_vehicle_config(text, "m.yaml")
        vessel = load_vessel("thesis-3.1")
        self.bench.cfg = cfg
        self.bench.sup = Supervisor(cfg, vessel, build_autopilot(cfg.adapter, cfg.rate_hz),
                                    cfg.kind.pipeline(vessel, cfg))
        self.bench.t, self.bench.boot_ms = 0.0, 1000
        self.sup = self.bench.sup
        self.bench.up(armed=True, at=(-15.0, -12.0))

    def at(self, t_s: float) -> "Member":
        self.bench.t = t_s
        return self

    def own_frame(self, t_s: float) -> list:  # type: ignore[type-arg]
        """Our autopilot's frame of world time ``t_s``: standing in our place, heading north."""
        ms = int(round(t_s * 1000))
        self.bench.autopilot(mavlink2.MAVLink_local_position_ned_message(ms, -15.0, -12.0, 0.0, 1.5, 0.0, 0.0))
        return self.bench.autopilot(mavlink2.MAVLink_attitude_message(ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0))

    def leader(self, t_s: float) -> list:  # type: ignore[type-arg]
        """Alpha's state of world time ``t_s`` on the peer link: 1.5 m/s north from (0, 0)."""
        nav = _nav(t_s, 1.5 * t_s, 0.0, 1.5, 0.0, 0.0, 0.0)
        out = []
        for m in peer_messages(messages_from_nav(1, nav, *ORIGIN)):
            out += self.bench.do(FromPeer(wire(m, 1, 1)))
        return out

    def command(self, cmd: int, *params: float) -> list:  # type: ignore[type-arg]
        """A ground station's COMMAND_LONG to this vehicle (its own system id); the actions."""
        p = (list(params) + [0.0] * 7)[:7]
        msg = mavlink2.MAVLink_command_long_message(self.sup.cfg.system_id, 1, cmd, 0, *p)
        return self.bench.do(FromGcs(wire(msg, 255, 190)))

    def result(self, cmd: int, *params: float) -> int:
        [ack] = [a for a in self.command(cmd, *params) if isinstance(a, AnswerGcs)]
        return ack.result

    def follow(self) -> int:
        return self.result(SET_MODE, CUSTOM, FOLLOW, 0)


def _fly(m: Member, t_end_s: float, leader_heard) -> list[tuple[float, str]]:  # type: ignore[no-untyped-def]
    """Real time: every 0.125 s (exact in binary) our frame, the leader's state when heard, a control tick."""
    return _fly_from(m, 0.0, t_end_s, leader_heard)


def test_a_follower_whose_leader_falls_silent_holds_then_is_lost_and_loiters() -> None:
    m = Member(_member_yaml("bravo", 2))
    m.at(0.0).leader(0.0)
    assert m.follow() == OK and m.sup.mode == Mode.FOLLOW
    said = _fly(m, 4.0, lambda t: True)
    assert said == [] and m.sup.system_status() == mavlink2.MAV_STATE_ACTIVE
    speed = m.sup.last_out.diag["speed_ref_mps"]
    # silent from 5 s: the state of 5.0 s is stale once older than the 2 s timeout (first at 7.125 s), then the
    # member holds its last speed and heading for hold_s = 10 s, and is lost at 17.125 s
    said = _fly(m, 20.0, lambda t: t <= 5.0)
    said = [(t, x) for t, x in said if t > 4.0]
    assert said[0] == (7.125, "uvpilot: formation: alpha silent, holding")
    assert said[1] == (17.125, "uvpilot: formation lost: loiter")
    assert m.sup.mode == Mode.HOLD and not m.sup.gnc.active
    assert m.sup.system_status() == mavlink2.MAV_STATE_CRITICAL  # until a ground station commands a mode
    assert m.result(SET_MODE, CUSTOM, int(Mode.HOLD), 0) == OK
    assert m.sup.system_status() == mavlink2.MAV_STATE_ACTIVE
    assert speed > 0.0


def test_while_holding_the_member_keeps_its_speed_turns_not_and_says_it_is_critical() -> None:
    m = Member(_member_yaml("bravo", 2))
    m.at(0.0).leader(0.0)
    assert m.follow() == OK
    _fly(m, 7.0, lambda t: t <= 5.0)
    last = m.sup.last_out.diag["speed_ref_mps"]
    said = [x for _, x in _fly_from(m, 7.0, 7.5, lambda t: False)]
    assert said == ["uvpilot: formation: alpha silent, holding"]
    d = m.sup.last_out.diag
    assert d["turn_rate_ref_rad_s"] == 0.0 and d["speed_ref_mps"] == last
    assert m.sup.mode == Mode.FOLLOW and m.sup.system_status() == mavlink2.MAV_STATE_CRITICAL
    hb = m.sup.heartbeat()
    assert hb.custom_mode == FOLLOW and hb.system_status == mavlink2.MAV_STATE_CRITICAL


def _fly_from(m: Member, t0_s: float, t_end_s: float, leader_heard) -> list[tuple[float, str]]:  # type: ignore[no-untyped-def]
    said = []
    for k in range(int(t0_s * 8) + 1, int(t_end_s * 8) + 1):
        t = k / 8
        m.at(t).own_frame(t)
        if leader_heard(t):
            m.leader(t)
        said += [(t, x) for x in texts(m.bench.do(ControlTick(0.125)))]
    return said


def test_a_members_filters_are_sampled_when_its_daemon_starts_not_in_its_first_follow_step(monkeypatch) -> None:
    # the impedance filters' zero-order hold (scipy's expm, and scipy's import) took 0.3 s in a daemon's first
    # FOLLOW step: long enough to trip the 0.5 s navigation-stale failsafe in lockstep (a CI failure)
    m = Member(_member_yaml("bravo", 2))
    monkeypatch.setattr(impedance, "zoh", lambda *a: pytest.fail("a filter sampled in the loop"))
    m.at(0.0).leader(0.0)
    assert m.follow() == OK
    dt = m.sup.period_s  # the daemon's control tick is its loop period
    for k in range(1, 11):
        m.at(k * dt).own_frame(k * dt)
        m.leader(k * dt)
        assert texts(m.bench.do(ControlTick(dt))) == []
    assert m.sup.mode == Mode.FOLLOW and "speed_ref_mps" in m.sup.last_out.diag  # follow steps were flown


def test_a_leader_heard_again_while_holding_is_followed_again() -> None:
    m = Member(_member_yaml("bravo", 2))
    m.at(0.0).leader(0.0)
    assert m.follow() == OK
    said = _fly(m, 20.0, lambda t: t <= 5.0 or t >= 8.0)
    assert said == [(7.125, "uvpilot: formation: alpha silent, holding"),
                    (8.0, "uvpilot: formation: alpha heard, following")]
    assert m.sup.mode == Mode.FOLLOW and m.sup.system_status() == mavlink2.MAV_STATE_ACTIVE


CONSENSUS = ROOT / "missions" / "fleet-usv-consensus.yaml"


def _neighbour(m: Member, sysid: int, t_s: float, north0_m: float, east0_m: float) -> None:
    """A consensus neighbour's state of world time ``t_s``: 1.5 m/s along the formation's 030 deg from its start."""
    vn, ve = 1.5 * math.cos(math.radians(30.0)), 1.5 * math.sin(math.radians(30.0))
    nav = _nav(t_s, north0_m + vn * t_s, east0_m + ve * t_s, vn, ve, math.radians(30.0), 0.0)
    for msg in peer_messages(messages_from_nav(sysid, nav, *ORIGIN)):
        m.bench.do(FromPeer(wire(msg, sysid, 1)))


def test_a_consensus_member_flies_on_one_neighbour_and_holds_only_when_both_are_silent() -> None:
    # bravo hears alpha and delta on the ring (fleet-usv-consensus.yaml); losing delta at 5 s leaves alpha, so it
    # keeps following; alpha silent after 10 s too: stale once older than 2 s (first at 12.125 s), it holds its
    # heading for hold_s = 10 s and is then lost (22.125 s) and loiters
    m = Member(_member_yaml("bravo", 2, fleet=str(CONSENSUS)))
    assert m.sup.formation is not None and set(m.sup.formation.watched) == {"alpha", "delta"}
    _neighbour(m.at(0.0), 1, 0.0, 0.0, 0.0)
    _neighbour(m, 4, 0.0, -45.0, -5.0)
    assert m.follow() == OK and m.sup.mode == Mode.FOLLOW
    said = []
    for k in range(1, 25 * 8 + 1):
        t = k / 8
        m.at(t).own_frame(t)
        if t <= 10.0:
            _neighbour(m, 1, t, 0.0, 0.0)
        if t <= 5.0:
            _neighbour(m, 4, t, -45.0, -5.0)
        said += [(t, x) for x in texts(m.bench.do(ControlTick(0.125)))]
        if t == 9.0:  # delta stale, alpha heard: following on alpha alone
            assert m.sup.formation_status == "following" and m.sup.system_status() == mavlink2.MAV_STATE_ACTIVE
            assert m.sup.last_out.diag["speed_ref_mps"] > 0.0
    assert [t for t, _ in said] == [12.125, 22.125], said
    assert said[0][1].startswith("uvpilot: formation: ") and said[0][1].endswith("silent, holding")
    assert said[1][1] == "uvpilot: formation lost: loiter"
    assert m.sup.mode == Mode.HOLD and m.sup.system_status() == mavlink2.MAV_STATE_CRITICAL


def test_a_lost_member_whose_formation_says_return_returns_to_launch(tmp_path: Path) -> None:
    fleet = tmp_path / "f.yaml"
    fleet.write_text(FORMATION.read_text().replace("lost_action: loiter", "lost_action: return"))
    m = Member(_member_yaml("bravo", 2, fleet=str(fleet)))
    m.at(0.0).leader(0.0)
    assert m.follow() == OK
    said = _fly(m, 18.0, lambda t: t <= 5.0)
    assert (17.125, "uvpilot: formation lost: return") in said
    assert (17.125, "uvpilot: returning to launch (formation lost)") in said
    assert m.sup.mode == Mode.RTL and m.sup.system_status() == mavlink2.MAV_STATE_CRITICAL


def test_follow_is_refused_by_the_leader_and_by_a_vehicle_outside_a_formation() -> None:
    lead = Member(_member_yaml("alpha", 1))
    actions = lead.command(SET_MODE, CUSTOM, FOLLOW, 0)
    assert texts(actions) == ["uvpilot: FOLLOW refused: alpha leads"] and lead.sup.mode == Mode.HOLD
    assert [a.result for a in actions if isinstance(a, AnswerGcs)] == [DENIED]
    from test_supervisor import BOAT, Bench

    plain = Bench(BOAT, load_vessel("thesis-3.1"))
    plain.up(armed=True)
    assert plain.command(SET_MODE, CUSTOM, FOLLOW, 0) == DENIED
    # PX4's AUTO.FOLLOW_TARGET (main 4, sub 8) is the same request in the other encoding
    bravo = Member(_member_yaml("bravo", 2))
    bravo.at(0.0).leader(0.0)
    assert bravo.result(SET_MODE, CUSTOM, 4, 8) == OK and bravo.sup.mode == Mode.FOLLOW


def test_in_lockstep_a_follow_step_waits_for_its_leaders_state_of_the_same_frame() -> None:
    m = Member(_member_yaml("bravo", 2).replace("speed_mps: 1.5\n", "speed_mps: 1.5\nloop: {lockstep: true}\n"))
    m.at(0.0).leader(1.1)  # the leader's state of our present frame (Bench.up's, 1100 ms)
    first = m.command(SET_MODE, CUSTOM, FOLLOW, 0)
    assert m.sup.mode == Mode.FOLLOW
    assert any(isinstance(a, SendAutopilot) for a in first)  # in: the frame is answered at once
    # the next frame comes before the leader's state of it: its step waits, nothing goes to the autopilot
    actions = m.at(0.1).own_frame(1.12)
    [sent] = [a for a in actions if isinstance(a, SendPeers)]
    own = PeerAssembler()
    [pm] = [p for p in (own.add(wire(x, 2, 1)) for x in sent.msgs) if p is not None]
    assert pm.system_id == 2 and pm.time_boot_ms == 1120
    assert AwaitNeighbours(1120, 0.5) in actions and not any(isinstance(a, SendAutopilot) for a in actions)
    assert not m.sup.neighbours_ready(1120)
    m.leader(1.12)
    assert m.sup.neighbours_ready(1120)
    done = m.bench.do(NeighboursWaited(1120))
    assert any(isinstance(a, SendAutopilot) for a in done) and m.sup.formation_status == "following"
    # the leader's state first, then our frame: stepped at once
    m.leader(1.14)
    actions = m.own_frame(1.14)
    assert any(isinstance(a, SendAutopilot) for a in actions)
    assert not any(isinstance(a, AwaitNeighbours) for a in actions)
    # a wait that ran out: stepped on what was heard (here still fresh, so following)
    actions = m.own_frame(1.16)
    assert AwaitNeighbours(1160, 0.5) in actions
    done = m.bench.do(NeighboursWaited(1160))
    assert any(isinstance(a, SendAutopilot) for a in done) and m.sup.formation_status == "following"
    # the monitor tick says our present frame again, for a peer that was not listening yet
    [again] = [a for a in m.bench.do(MonitorTick()) if isinstance(a, SendPeers)]
    assert [x.time_boot_ms for x in again.msgs] == [1160, 1160]


# ------------------------------------------------------------------ end to end: one world, three daemons

def _member_config(member, ports: dict[str, tuple[int, int, int]], log_dir: Path) -> str:  # type: ignore[no-untyped-def]
    """A daemon for ``member``: its autopilot and ground-station links, its guidance as its mission's, its peers."""
    ap, gcs, listen = ports[member.name]
    text = config_text(ap_port=ap, gcs_port=gcs, log_dir=log_dir, lockstep=True, path="hermite")
    if member.name == "alpha":  # alpha's mission widens the lookahead
        text = text.replace("lookahead: {min_m: 2, max_m: 6,", "lookahead: {min_m: 4, max_m: 10,")
    peers = ", ".join(f'"udpout:127.0.0.1:{p[2]}"' for name, p in ports.items() if name != member.name)
    return (f"system_id: {member.system_id}\n" + text +
            f'formation: {{fleet: "{FORMATION}", member: {member.name}, listen: "udpin:127.0.0.1:{listen}", '
            f"peers: [{peers}], frame_wait_s: 5}}\n")


async def _set_mode(ep, sysid: int, main: int, sub: int = 0) -> int:  # type: ignore[no-untyped-def]
    """DO_SET_MODE as MAVProxy sends it; retried every 0.1 s (for 10 s) while the vehicle says not yet (no
    origin yet)."""
    for _ in range(100):
        r = await command_long(ep, sysid, 1, SET_MODE, (CUSTOM, main, sub, 0, 0, 0, 0), timeout_s=0.5, retries=3)
        if r != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED:
            return r
        await asyncio.sleep(0.1)
    return r


async def _command(ep, sysid: int, cmd: int, p1: float = 0.0) -> int:  # type: ignore[no-untyped-def]
    for _ in range(100):  # every 0.1 s for 10 s while the vehicle says not yet
        r = await command_long(ep, sysid, 1, cmd, (p1, 0, 0, 0, 0, 0, 0), timeout_s=0.5, retries=3)
        if r != mavlink2.MAV_RESULT_TEMPORARILY_REJECTED:
            return r
        await asyncio.sleep(0.1)
    return r


async def _listen(ep, seen: dict) -> None:  # type: ignore[no-untyped-def,type-arg]
    """What a ground station sees of a follower: its HEARTBEATs' modes and states, its STATUSTEXTs."""
    while True:
        msg = await ep.recv(timeout_s=0.5)
        if msg is None:
            continue
        if msg.get_type() == "HEARTBEAT":
            seen.setdefault("beats", set()).add((msg.get_srcSystem(), msg.custom_mode, msg.system_status))
        elif msg.get_type() == "STATUSTEXT":
            seen.setdefault("texts", []).append(msg.text)


@pytest.mark.slow
@pytest.mark.asyncio
async def test_the_formation_over_mavlink_is_the_in_process_formation_to_the_bit(tmp_path: Path,
                                                                                shipped_formation_run) -> None:
    fleet, local = shipped_formation_run
    listeners: list[asyncio.Task] = []  # type: ignore[type-arg]
    seen: dict[str, dict] = {m.name: {} for m in fleet.members}  # type: ignore[type-arg]
    async with FleetWorld(tmp_path, FORMATION, fleet, _member_config) as world:
        for m in fleet.members:
            vc = load_vehicle_config(world.config_path(m.name))  # the daemon flies what the in-process run flies
            assert vc.control == m.mission.control
            if m.name == "alpha":
                assert vc.guidance == m.mission.guidance
        eps, logs = world.eps, world.logs
        alpha_ep, follower_eps = eps[0], eps[1:]
        try:
            items = mission_to_items(fleet.members[0].mission)
            assert await upload_mission(alpha_ep, items, 1, 1, timeout_s=10.0) == mavlink2.MAV_MISSION_ACCEPTED
            # every boat armed first: an armed boat that holds answers no frame, so the world waits at t = 0
            for ep, m in zip(eps, fleet.members):
                assert await _command(ep, m.system_id, mavlink2.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == OK, logs()
            assert await _command(alpha_ep, 1, mavlink2.MAV_CMD_MISSION_START) == OK, logs()
            for ep, m in zip(follower_eps, fleet.members[1:]):
                assert await _set_mode(ep, m.system_id, FOLLOW) == OK, logs()  # MAVProxy: `sysid N`, `mode FOLLOW`
                listeners.append(asyncio.create_task(_listen(ep, seen[m.name])))
            progress = await watch_mission(alpha_ep, MissionProgress(len(items)),
                                           wall_timeout_s=240.0)  # its own failure, with logs, before pytest's 300 s
            assert progress.completed, logs()
        finally:
            for t in listeners:
                t.cancel()
            await asyncio.gather(*listeners, return_exceptions=True)
    assert world.codes == [0] * len(world.procs), world.logs()
    # the in-process run ends when alpha's mission does; over MAVLink alpha then holds and the world waits
    for m in fleet.members:
        over = world.truth(m.name)
        mine = local.runs[m.name].trace
        n = min(len(over), len(mine))
        assert n > 15_000 and len(mine) - n <= 1, (m.name, len(over), len(mine))
        for col in ("t_s", "north_m", "east_m", "psi_rad", "u_mps", "v_mps", "r_rad_s"):
            assert np.array_equal(over.column(col)[:n], mine.column(col)[:n]), (m.name, col)
    for m in fleet.members[1:]:
        # each follower is its own vehicle to the ground station, in FOLLOW (6), and never held
        beats = {(sid, mode) for sid, mode, _ in seen[m.name]["beats"]}
        assert (m.system_id, FOLLOW) in beats and {sid for sid, _ in beats} == {m.system_id}
        assert not any(t.startswith("uvpilot: formation") for t in seen[m.name].get("texts", [])), seen[m.name]
        assert all(st == mavlink2.MAV_STATE_ACTIVE for sid, mode, st in seen[m.name]["beats"] if mode == FOLLOW)
