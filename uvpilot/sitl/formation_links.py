"""The formation's side of an in-process world: who hears whom, and each follower's outer loop.

Each step every vehicle "sends" its GLOBAL_POSITION_INT and ATTITUDE values
(:func:`uvpilot.formation.neighbour.messages_from_nav`) and every other vehicle decodes them
about the fleet's home, exactly as a daemon does with the messages it receives from its
peers; a vehicle whose radio is lost (a fleet ``losses:`` entry) neither sends nor hears
from then on, so the others find it stale after the formation's timeout. The followers'
:class:`uvpilot.formation.member.FormationMember` laws turn what they heard into speed and
turn-rate references; :class:`FormationRecord` keeps their errors for the run's report.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uvpilot.formation.consensus import FormationReference
from uvpilot.formation.impedance import Obstacle as AvoidObstacle
from uvpilot.formation.member import LOST, FormationMember, MemberOutput
from uvpilot.formation.neighbour import NeighbourState, messages_from_nav, neighbour_from_messages, own_state
from uvpilot.formation.spec import FormationSpec
from uvpilot.models.signals import NavState

__all__ = ["FormationRecord", "FormationLinks"]


#: the diagnostics a record keeps: the leader-follower errors (240') and the consensus disagreement
_RECORDED = ("e_f_m", "e_l_m", "disagreement_m")


@dataclass
class FormationRecord:
    """One follower's formation errors and status over a run (NaN while holding or lost)."""

    t_s: list[float] = field(default_factory=list)
    errors_m: dict[str, list[float]] = field(default_factory=lambda: {k: [] for k in _RECORDED})
    status: list[str] = field(default_factory=list)
    lost_at_s: float | None = None

    def append(self, t_s: float, out: MemberOutput) -> None:
        was_lost = bool(self.status) and self.status[-1] == LOST
        self.t_s.append(t_s)
        for k in _RECORDED:
            self.errors_m[k].append(float(out.diag.get(k, math.nan)))
        self.status.append(out.status)
        if out.status == LOST and not was_lost:
            self.lost_at_s = t_s

    def summary(self, settle_s: float) -> dict[str, Any]:
        """The largest and RMS errors after ``settle_s`` while following, and the final status."""
        t = np.array(self.t_s)
        out: dict[str, Any] = {"status": self.status[-1] if self.status else "following",
                               "lost_at_s": self.lost_at_s, "settle_s": settle_s}
        names = {"e_f_m": "forward_error", "e_l_m": "lateral_error", "disagreement_m": "disagreement"}
        for k, label in names.items():
            x = np.array(self.errors_m[k])
            keep = (t >= settle_s) & np.isfinite(x)
            if keep.any():
                out[f"max_{label}_m"] = float(np.max(np.abs(x[keep])))
                out[f"rms_{label}_m"] = float(np.sqrt(np.mean(x[keep] ** 2)))
        return out


class FormationLinks:
    """The messages of a step, the followers' laws and their records, for the vehicles ``names``."""

    def __init__(self, spec: FormationSpec, names: Sequence[str], system_ids: Sequence[int],
                 members: dict[int, FormationMember], home_lat_deg: float, home_lon_deg: float,
                 losses: dict[str, float]) -> None:
        self.spec = spec
        self.names = tuple(names)
        self.system_ids = tuple(system_ids)
        self.members = members
        self.home = (home_lat_deg, home_lon_deg)
        self.losses = losses
        self.heard: list[dict[str, NeighbourState]] = [{} for _ in names]
        self.records = {self.names[i]: FormationRecord() for i in members}

    def silent(self, i: int, t_s: float) -> bool:
        at = self.losses.get(self.names[i])
        return at is not None and t_s >= at

    def exchange(self, t_s: float, navs: Sequence[NavState]) -> None:
        """Every vehicle that is not silent sends; every one that is not silent hears the others."""
        states = {}
        for j, nav in enumerate(navs):
            if not self.silent(j, t_s):
                msg = messages_from_nav(self.system_ids[j], nav, *self.home)
                states[self.names[j]] = neighbour_from_messages(msg, *self.home)
        for i in range(len(navs)):
            if self.silent(i, t_s):
                continue
            for name, st in states.items():
                if name != self.names[i]:
                    self.heard[i][name] = st

    def step(self, i: int, t_s: float, dt_s: float, nav: NavState, obstacles: Sequence[AvoidObstacle]) -> MemberOutput:
        """Follower ``i``'s references for the next step, recorded."""
        fm = self.members[i]
        ref = None
        if self.spec.kind == "consensus":
            ref = FormationReference(*self.spec.reference_at(t_s))
        out = fm.step(t_s, dt_s, own_state(nav), self.heard[i], obstacles, ref)
        self.records[self.names[i]].append(t_s, out)
        return out
