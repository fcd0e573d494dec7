"""A formation as a mission gives it: who follows whom at what place, gains, avoidance and staleness.

Plain, validated data (the fleet loader reads it from YAML with FILE:LINE errors, see
:mod:`uvpilot.loading.fleet`); :mod:`.member` flies it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from uvpilot.formation.impedance import ImpedanceParams

__all__ = ["FORMATION_KINDS", "LOST_ACTIONS", "MemberPlace", "FormationSpec"]

#: leader_follower: (240') behind a leader; consensus: the leaderless law on a graph
FORMATION_KINDS = ("leader_follower", "consensus")
#: what a follower does once its leader has been silent for hold_s after the timeout
LOST_ACTIONS = ("loiter", "return")


@dataclass(frozen=True)
class MemberPlace:
    """A member's place: forward and right of its leader (leader_follower) or of the formation's origin."""

    name: str
    forward_m: float
    right_m: float
    leader: str | None = None          # leader_follower: whom it follows (None: the formation's leader)


@dataclass(frozen=True)
class FormationSpec:
    """``kind``; ``leader`` (leader_follower: the member that flies its own mission; consensus: the member
    unused, ""); each follower's place (consensus: every member's, about the formation's origin, which
    moves with ``reference``); the gains' natural frequency
    (None: v / spacing, :meth:`FormationPiParams.from_spacing`); the impedance; the neighbour timeout,
    how long a follower holds its last heading after it, and then what it does; the graph (consensus)."""

    kind: str
    leader: str
    places: tuple[MemberPlace, ...]
    reference: tuple[float, float, float] | None = None   # consensus: speed_mps, heading_rad, turn_rate_rad_s
    avoidance: ImpedanceParams = field(default_factory=ImpedanceParams)
    neighbour_timeout_s: float = 2.0
    hold_s: float = 10.0
    lost_action: str = "loiter"
    graph: tuple[tuple[str, str], ...] = ()
    natural_frequency_rad_s: float | None = None
    # leader_follower: the leader flies this (speed_mps, turn_rate_rad_s) from its start instead of its
    # mission's route (5.3.1's v_L*, omega_L*); None: it flies its mission
    leader_motion: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in FORMATION_KINDS:
            raise ValueError(f"kind must be one of {', '.join(FORMATION_KINDS)}, got {self.kind!r}")
        if self.lost_action not in LOST_ACTIONS:
            raise ValueError(f"lost_action must be one of {', '.join(LOST_ACTIONS)}, got {self.lost_action!r}")
        for name in ("neighbour_timeout_s", "hold_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.leader_motion is not None:
            if self.kind != "leader_follower":
                raise ValueError("leader_motion is for a leader-follower formation")
            v, w = self.leader_motion
            if not (math.isfinite(v) and v > 0 and math.isfinite(w)):
                raise ValueError(f"leader_motion needs a speed > 0 and a finite turn rate, got {self.leader_motion!r}")

    def reference_at(self, t_s: float) -> tuple[float, float, float]:
        """Consensus: the formation frame's (speed, heading, turn rate) at ``t_s`` (its heading turns at the rate)."""
        if self.reference is None:
            raise ValueError("a leader-follower formation has no reference motion")
        v, psi0, w = self.reference
        return v, psi0 + w * t_s, w

    def place(self, name: str) -> MemberPlace | None:
        return next((p for p in self.places if p.name == name), None)

    def leader_of(self, name: str) -> str | None:
        """Whom ``name`` follows (leader_follower), or None for the formation's leader."""
        p = self.place(name)
        if p is None:
            return None
        return p.leader or self.leader

    @property
    def spacing_m(self) -> float:
        """The largest place offset: the formation's size, used by the gain rule."""
        return max(math.hypot(p.forward_m, p.right_m) for p in self.places)
