"""The ``formation:`` section of a fleet file -> a validated :class:`uvpilot.formation.spec.FormationSpec`.

Leader-follower (thesis chapter 5)::

    formation:
      kind: leader_follower
      leader: alpha                  # a vehicle of the fleet; it flies its own mission, or
      leader_motion: {speed_mps: 139, turn_rate_deg_s: 0.5}   # optional: this speed and turn rate instead
      members:                       # each follower's place in its leader's frame, m (right positive)
        - {name: bravo, forward_m: -15, right_m: -12}
        - {name: charlie, forward_m: -15, right_m: 12, leader: bravo}   # a chain: charlie follows bravo
      avoidance: {alpha: 2, d_max_m: 100, d_min_m: 50, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}  # Table 5.2
      neighbour_timeout_s: 2         # a neighbour silent longer is stale
      hold_s: 10                     # then hold the last heading this long ...
      lost_action: loiter            # ... then loiter | return
      natural_frequency_rad_s: 0.1   # optional; default the leader's speed / the formation's spacing

Consensus (leaderless)::

    formation:
      kind: consensus
      reference: {speed_mps: 1.5, heading_deg: 0, turn_rate_deg_s: 0}   # the formation frame's motion
      members:                       # every member's place about the formation's origin
        - {name: alpha, forward_m: 0, right_m: 0}
        - ...
      graph: [[alpha, bravo], [bravo, charlie], [charlie, alpha]]      # who hears whom

Errors (FILE:LINE:field): an unknown member or leader, a follower that is its own leader,
a cycle in a leader chain, places closer than the avoidance's d_min to the leader or to
each other, a vehicle kind that cannot fly a formation (or, with ``leader_motion``, a leader
that cannot fly speed and turn-rate references), a graph that one lost member splits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from uvpilot.formation.graph import CommGraph
from uvpilot.formation.impedance import ImpedanceParams
from uvpilot.formation.spec import FORMATION_KINDS, LOST_ACTIONS, FormationSpec, MemberPlace
from uvpilot.yaml_source import Section

__all__ = ["read_formation"]

_KEYS = ("kind", "leader", "members", "avoidance", "neighbour_timeout_s", "hold_s", "lost_action",
         "natural_frequency_rad_s", "reference", "graph", "leader_motion")
_PLACE_KEYS = ("name", "forward_m", "right_m", "leader")
_AVOIDANCE_KEYS = ("alpha", "d_max_m", "d_min_m", "f_max", "k_i", "k_d", "k_e")


def _read_avoidance(root: Section) -> ImpedanceParams:
    d = ImpedanceParams()
    sec = root.section("avoidance", _AVOIDANCE_KEYS)
    if sec is None:
        return d
    return sec.build(ImpedanceParams, alpha=sec.number("alpha", d.alpha, gt=0),
                     d_max_m=sec.number("d_max_m", d.d_max_m, gt=0), d_min_m=sec.number("d_min_m", d.d_min_m, gt=0),
                     f_max=sec.number("f_max", d.f_max, gt=0), k_i=sec.number("k_i", d.k_i, ge=0),
                     k_d=sec.number("k_d", d.k_d, ge=0), k_e=sec.number("k_e", d.k_e, gt=0))


def _member_name(sec: Section, key: str, members: Mapping[str, object]) -> str:
    name = sec.string(key)
    if name not in members:
        sec.fail_key(key, f"expected a vehicle of the fleet ({', '.join(members)}), got {name!r}")
    return name


def read_formation(root: Section, members: Mapping[str, object]) -> FormationSpec | None:
    """The fleet's ``formation:`` (None when absent); ``members`` maps each vehicle's name to its kind."""
    sec = root.section("formation", _KEYS)
    if sec is None:
        return None
    kind = sec.choice("kind", FORMATION_KINDS)
    avoidance = _read_avoidance(sec)
    d_min = avoidance.d_min_m
    leader = ""
    motion: tuple[float, float] | None = None
    if kind == "leader_follower":
        leader = _member_name(sec, "leader", members)
        for key in ("reference", "graph"):
            if sec.has(key):
                sec.fail_key(key, f"{key} is for kind: consensus; a leader-follower formation follows its leader")
        if sec.has("leader_motion"):
            if not getattr(members[leader], "can_follow", False):
                sec.fail_key("leader_motion", f"the leader {leader!r} is a {getattr(members[leader], 'name', '?')}, "
                                              "which cannot fly speed and turn-rate references")
            mot = sec.section("leader_motion", ("speed_mps", "turn_rate_deg_s"))
            assert mot is not None
            motion = (mot.number("speed_mps", gt=0), math.radians(mot.number("turn_rate_deg_s", 0.0)))
    else:
        for key in ("leader", "leader_motion"):
            if sec.has(key):
                sec.fail_key(key, "a consensus formation has no leader; give reference: {speed_mps, heading_deg}")
    places: list[MemberPlace] = []
    lines: dict[str, Section] = {}
    for it in sec.item("members").items():
        p = it.section(_PLACE_KEYS)
        name = _member_name(p, "name", members)
        if name in lines:
            p.fail_key("name", f"expected each member once; {name!r} is already placed")
        if kind == "leader_follower" and name == leader:
            p.fail_key("name", f"{name!r} is the formation's leader; it flies its own mission and has no place")
        own_leader = None
        if p.has("leader"):
            if kind == "consensus":
                p.fail_key("leader", "a consensus formation has no leaders")
            own_leader = _member_name(p, "leader", members)
            if own_leader == name:
                p.fail_key("leader", f"{name!r} cannot follow itself")
        if not getattr(members[name], "can_follow", False):
            p.fail_key("name", f"{name!r} is a {getattr(members[name], 'name', '?')}, which cannot fly a formation")
        place = MemberPlace(name, p.number("forward_m"), p.number("right_m"), own_leader)
        places.append(place)
        lines[name] = p
    if not places:
        sec.fail_key("members", "expected at least one member")
    spec_kw: dict[str, object] = {}
    if kind == "leader_follower":
        spec_kw["leader_motion"] = motion
        _check_chains(places, leader, lines)
        _check_leader_follower_spacing(places, leader, d_min, lines)
    else:
        ref = sec.section("reference", ("speed_mps", "heading_deg", "turn_rate_deg_s"), required=True)
        assert ref is not None
        spec_kw["reference"] = (ref.number("speed_mps", gt=0), math.radians(ref.number("heading_deg", 0.0)),
                                math.radians(ref.number("turn_rate_deg_s", 0.0)))
        _check_spacing([(p.name, p.forward_m, p.right_m) for p in places], d_min, lines)
        spec_kw["graph"] = _read_graph(sec, [p.name for p in places])
    timeout = sec.number("neighbour_timeout_s", 2.0, gt=0)
    hold = sec.number("hold_s", 10.0, gt=0)
    lost = sec.choice("lost_action", LOST_ACTIONS, "loiter")
    freq = None
    if sec.has("natural_frequency_rad_s"):
        freq = sec.number("natural_frequency_rad_s", gt=0)
    return sec.build(FormationSpec, kind=kind, leader=leader, places=tuple(places), avoidance=avoidance,
                     neighbour_timeout_s=timeout, hold_s=hold, lost_action=lost, natural_frequency_rad_s=freq,
                     **spec_kw)


def _check_chains(places: list[MemberPlace], leader: str, lines: Mapping[str, Section]) -> None:
    """Every follower reaches the formation's leader through its leaders, with no cycle."""
    by_name = {p.name: p for p in places}
    for p in places:
        seen = [p.name]
        cur = p
        while True:
            nxt = cur.leader or leader
            if nxt == leader:
                break
            if nxt in seen:
                lines[p.name].fail_key("leader", f"the leader chain {' -> '.join(seen + [nxt])} is a cycle; "
                                                 f"every chain must end at the formation's leader {leader!r}")
            if nxt not in by_name:
                lines[cur.name].fail_key("leader", f"{nxt!r} has no place in the formation, so it follows no one; "
                                                   f"expected a placed member or {leader!r}")
            seen.append(nxt)
            cur = by_name[nxt]


def _check_leader_follower_spacing(places: list[MemberPlace], leader: str, d_min: float,
                                   lines: Mapping[str, Section]) -> None:
    """Offsets closer than d_min: to one's leader, or between two followers of the same leader."""
    for p in places:
        d = math.hypot(p.forward_m, p.right_m)
        if d < d_min:
            lines[p.name].fail_key("forward_m", f"{p.name}'s place is {d:.3g} m from its leader, closer than the "
                                                f"avoidance's d_min_m = {d_min:g}; the two would push apart for ever")
    groups: dict[str, list[MemberPlace]] = {}
    for p in places:
        groups.setdefault(p.leader or leader, []).append(p)
    for group in groups.values():
        _check_spacing([(p.name, p.forward_m, p.right_m) for p in group], d_min, lines)


def _check_spacing(points: list[tuple[str, float, float]], d_min: float, lines: Mapping[str, Section]) -> None:
    for i, (a, fa, ra) in enumerate(points):
        for b, fb, rb in points[i + 1:]:
            d = math.hypot(fa - fb, ra - rb)
            if d < d_min:
                lines[b].fail_key("forward_m", f"the places of {a} and {b} are {d:.3g} m apart, closer than the "
                                               f"avoidance's d_min_m = {d_min:g}")


def _read_graph(sec: Section, names: list[str]) -> tuple[tuple[str, str], ...]:
    it = sec.item("graph")
    edges: list[tuple[str, str]] = []
    for e in it.items():
        if not (isinstance(e.value, list) and len(e.value) == 2 and all(isinstance(v, str) for v in e.value)):
            e.fail("expected an edge [name, name]")
        a, b = e.value
        for v in (a, b):
            if v not in names:
                e.fail(f"expected members of the formation ({', '.join(names)}), got {v!r}")
        if a == b:
            e.fail(f"an edge joins two different members; got [{a}, {b}]")
        edges.append((a, b))
    graph = CommGraph(names, edges)
    if not graph.is_connected():
        it.fail("the graph is not connected: some members hear nobody who hears the rest")
    cuts = graph.cut_vertices()
    if cuts:
        it.fail(f"losing {', '.join(cuts)} would split the graph; give every member two independent paths to the "
                f"rest (a ring, or more edges) so the formation holds when any one member is lost")
    return tuple(edges)
