"""One member of a formation: its law, its neighbours' freshness, and what it does when they fall silent.

:class:`FormationMember` is pure: each step takes the time, the member's own planar state,
the newest state heard from each other member (:class:`.neighbour.NeighbourState`, with
the time it was sent) and the obstacles, and returns the speed and turn-rate references
for the vehicle's inner loop, or none once the formation is lost.

Staleness (as ArduPilot marks data stale rather than reusing it): a neighbour whose last
state is older than ``neighbour_timeout_s`` is ignored. A follower whose leader (a
consensus member all of whose neighbours) is stale holds its last speed and heading
(turn rate 0) for ``hold_s`` ("holding"); if the leader comes back it follows again,
otherwise the member is "lost" and stays so (latched) until :meth:`reset`: the vehicle then
takes the formation's ``lost_action`` (loiter or return), which its supervisor carries out.
Every fresh neighbour is also an obstacle of radius 0 for the collision avoidance.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

from uvpilot.formation.consensus import ConsensusFormation, ConsensusParams, FormationReference
from uvpilot.formation.graph import CommGraph
from uvpilot.formation.impedance import CollisionAvoidance, Obstacle
from uvpilot.formation.leader_follower import FormationCommand, FormationPiParams
from uvpilot.formation.leader_frame import UnicycleState
from uvpilot.formation.neighbour import NeighbourState
from uvpilot.formation.semi_rigid import SemiRigidFormation
from uvpilot.formation.spec import FormationSpec, MemberPlace

__all__ = ["FOLLOWING", "HOLDING", "LOST", "VehicleLimits", "MemberOutput", "FormationMember"]

FOLLOWING, HOLDING, LOST = "following", "holding", "lost"


@dataclass(frozen=True)
class VehicleLimits:
    """What the member's vehicle can be asked for: its speed band and largest turn rate; and the
    bandwidth of its own heading loop, which the control point's distance must respect."""

    min_speed_mps: float
    max_speed_mps: float
    max_turn_rate_rad_s: float
    heading_bandwidth_rad_s: float


@dataclass(frozen=True)
class MemberOutput:
    """``command`` None once ``status`` is LOST."""

    command: FormationCommand | None
    status: str
    diag: Mapping[str, float]


class FormationMember:
    """The outer loop of member ``name`` of ``spec``.

    ``reference_speed_mps`` is the leader's cruise speed (leader_follower) or the formation's
    reference speed (consensus), used by the gain rule.
    """

    def __init__(self, spec: FormationSpec, name: str, limits: VehicleLimits, reference_speed_mps: float) -> None:
        place = spec.place(name)
        if place is None:
            raise ValueError(f"{name!r} has no place in the formation")
        self.spec = spec
        self.name = name
        self.place = place
        spacing = spec.spacing_m
        freq = spec.natural_frequency_rad_s
        w = freq or reference_speed_mps / spacing
        self.natural_frequency_rad_s = w
        common = dict(d_min_m=spec.avoidance.d_min_m, heading_bandwidth_rad_s=limits.heading_bandwidth_rad_s,
                      min_speed_mps=limits.min_speed_mps, max_speed_mps=limits.max_speed_mps,
                      max_turn_rate_rad_s=limits.max_turn_rate_rad_s, natural_frequency_rad_s=freq)
        if spec.kind == "leader_follower":
            self.watched: tuple[str, ...] = (spec.leader_of(name) or spec.leader,)
            pi = FormationPiParams.from_spacing(place.forward_m, place.right_m, leader_speed_mps=reference_speed_mps,
                                                spacing_m=spacing, **common)  # type: ignore[arg-type]
            self._semi_rigid: SemiRigidFormation | None = SemiRigidFormation(pi, spec.avoidance)
            self._consensus: ConsensusFormation | None = None
        else:
            graph = CommGraph([p.name for p in spec.places], spec.graph)
            self.watched = tuple(sorted(graph.neighbours(name)))
            self._consensus = ConsensusFormation(ConsensusParams.from_graph(
                graph, speed_mps=reference_speed_mps, spacing_m=spacing, **common))  # type: ignore[arg-type]
            self._avoidance = CollisionAvoidance(spec.avoidance)
            self._semi_rigid = None
        self.limits = limits
        self._move: tuple[MemberPlace, MemberPlace, float, float] | None = None  # from, to, ramp s, elapsed s
        self.reset()

    def move_place(self, forward_m: float, right_m: float, ramp_s: float) -> None:
        """A follower's new place in its leader's frame, reached along a straight line over ``ramp_s`` of
        its steps (so its references do not jump; :meth:`step` moves it). The gains stay those of the
        place it started with (the gain rule's spacing is the formation's, fixed at start). Only a
        leader-follower's follower has a place of its own to move: a consensus member's is shared
        with its neighbours' laws (ValueError)."""
        if self._semi_rigid is None:
            raise ValueError("a consensus member's place is every neighbour's too: change it in the fleet file")
        if not (math.isfinite(forward_m) and math.isfinite(right_m) and math.isfinite(ramp_s) and ramp_s >= 0):
            raise ValueError(f"a place needs finite offsets and ramp_s >= 0, got {forward_m!r}, {right_m!r}, {ramp_s!r}")
        target = replace(self.place, forward_m=forward_m, right_m=right_m)
        self._move = (self.place, target, ramp_s, 0.0)
        if ramp_s == 0.0:
            self._advance_move(0.0)

    @property
    def moving_to(self) -> MemberPlace | None:
        """The place a :meth:`move_place` is taking the follower to, while it is under way."""
        return None if self._move is None else self._move[1]

    def _advance_move(self, dt_s: float) -> None:
        """One step of a place move: the offsets a fraction ``elapsed / ramp`` of the way (the target at the end)."""
        assert self._move is not None and self._semi_rigid is not None
        start, target, ramp_s, elapsed = self._move
        elapsed += dt_s
        f = 1.0 if ramp_s == 0.0 or elapsed >= ramp_s else elapsed / ramp_s
        place = target if f == 1.0 else replace(
            start, forward_m=start.forward_m + f * (target.forward_m - start.forward_m),
            right_m=start.right_m + f * (target.right_m - start.right_m))
        self.place = place
        law = self._semi_rigid.pi
        law.params = replace(law.params, forward_offset_m=place.forward_m, lateral_offset_m=place.right_m)
        self._move = None if f == 1.0 else (start, target, ramp_s, elapsed)

    def prepare(self, dt_s: float) -> None:
        """Ready for steps of ``dt_s``: the impedance filters sampled, so a loop's first step costs what the
        others do."""
        if self._semi_rigid is not None:
            self._semi_rigid.prepare(dt_s)
        else:
            self._avoidance.prepare(dt_s)

    def reset(self) -> None:
        """Follow afresh: integrators and filters to rest, not holding, not lost."""
        if self._semi_rigid is not None:
            self._semi_rigid.reset()
        else:
            self._avoidance.reset()
        self.status = FOLLOWING
        self._stale_since_s: float | None = None
        self._last = FormationCommand(self.limits.min_speed_mps, 0.0)

    def step(self, t_s: float, dt_s: float, own: UnicycleState, heard: Mapping[str, NeighbourState],
             obstacles: Sequence[Obstacle], reference: FormationReference | None = None) -> MemberOutput:
        """The references for the next ``dt_s``; ``reference`` is the formation frame's motion (consensus)."""
        if self.status == LOST:
            return MemberOutput(None, LOST, {"status": 2.0})
        timeout = self.spec.neighbour_timeout_s
        fresh = {n: s for n, s in heard.items() if n != self.name and t_s - s.t_s <= timeout}
        watched = {n: fresh[n] for n in self.watched if n in fresh}
        if not watched:
            if self._stale_since_s is None:
                self._stale_since_s = t_s
            if t_s - self._stale_since_s >= self.spec.hold_s:
                self.status = LOST
                return MemberOutput(None, LOST, {"status": 2.0})
            self.status = HOLDING
            return MemberOutput(FormationCommand(self._last.speed_mps, 0.0), HOLDING, {"status": 1.0})
        self._stale_since_s = None
        self.status = FOLLOWING
        if self._move is not None:
            self._advance_move(dt_s)
        others = list(obstacles) + [Obstacle(s.state.north_m, s.state.east_m) for s in fresh.values()]
        if self._semi_rigid is not None:
            leader = watched[self.watched[0]].state
            cmd, diag = self._semi_rigid.step(dt_s, own, leader, others)
        else:
            if reference is None:
                raise ValueError("a consensus member needs the formation's reference motion")
            assert self._consensus is not None
            neighbours = {}
            for n, s in watched.items():
                p = self.spec.place(n)
                assert p is not None
                neighbours[n] = (s.state, (p.forward_m, p.right_m))
            base, diag = self._consensus.step(dt_s, own, (self.place.forward_m, self.place.right_m), reference,
                                              neighbours)
            v_v, w_v, adiag = self._avoidance.step(dt_s, own, others)
            lim = self.limits
            cmd = FormationCommand(min(max(base.speed_mps + v_v, lim.min_speed_mps), lim.max_speed_mps),
                                   min(max(base.turn_rate_rad_s + w_v, -lim.max_turn_rate_rad_s),
                                       lim.max_turn_rate_rad_s))
            diag = {**diag, **adiag}
        self._last = cmd
        return MemberOutput(cmd, FOLLOWING, {**diag, "status": 0.0, "neighbours_heard": float(len(fresh))})
