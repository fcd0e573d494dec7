"""Leaderless consensus formation for N unicycles (beyond the thesis: its future work).

Each member i has a place h_i in the formation's frame (forward, right; m) and steers its
control point p_i (D ahead of it, as in :mod:`.leader_frame`). All members know the same
reference motion of the formation frame, speed v_0 and heading psi_0(t) (the mission's),
and nothing else but their neighbours' states. With ``R(psi)`` the rotation from the
formation frame to NED and ``xi_i = p_i - R(psi_0) h_i`` the point each member thinks the
formation's origin is at, the law (Ren and Beard, *Distributed Consensus in Multi-vehicle
Cooperative Control*, 2008, section 7.2; Olfati-Saber and Murray 2004)

    p_i' = u_i = v_0 [cos psi_0, sin psi_0] + psi_0' S R(psi_0) h_i - k sum_{j in N_i} (xi_i - xi_j)

gives ``xi' = v_0 t_0 - k (L (x) I_2) xi``: the xi reach agreement (the shape is formed)
at the rate k lambda_2(L) and then move with the reference, for any connected graph.
Losing a member removes it from its neighbours' sums; on a biconnected graph the rest stay
connected and keep the shape (:class:`.graph.CommGraph`). The speed and turn rate come from
the control point's inverse in the earth frame, ``[v, w] = [[cos psi, sin psi],
[-sin psi / D, cos psi / D]] u`` (the matrix of (231') at e = psi), then the vehicle's limits.

Gain rule (written before any run): the slowest consensus mode, over the graph and every
graph with one member lost, decays at omega = v_0 / spacing (as the leader-follower rule):
``k = omega / lambda_2_min``; D as the leader-follower rule,
:func:`.leader_follower.control_point_rule`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from uvpilot.formation.graph import CommGraph
from uvpilot.formation.leader_follower import FormationCommand, control_point_rule
from uvpilot.formation.leader_frame import UnicycleState

__all__ = ["ConsensusParams", "FormationReference", "ConsensusFormation"]


@dataclass(frozen=True)
class ConsensusParams:
    """Gain k (1/s), control point D (m) and the vehicle's limits."""

    gain_per_s: float
    control_point_m: float
    min_speed_mps: float
    max_speed_mps: float
    max_turn_rate_rad_s: float

    def __post_init__(self) -> None:
        for name in ("gain_per_s", "control_point_m", "max_speed_mps", "max_turn_rate_rad_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.min_speed_mps) and 0 <= self.min_speed_mps < self.max_speed_mps):
            raise ValueError(f"min_speed_mps must be >= 0 and below max_speed_mps, got {self.min_speed_mps!r}")

    @classmethod
    def from_graph(cls, graph: CommGraph, *, speed_mps: float, spacing_m: float, d_min_m: float,
                   heading_bandwidth_rad_s: float, min_speed_mps: float, max_speed_mps: float,
                   max_turn_rate_rad_s: float, natural_frequency_rad_s: float | None = None) -> "ConsensusParams":
        """The rule of the module docstring: k = (v_0 / spacing) / lambda_2_min, D by the control-point rule."""
        lam = graph.worst_single_loss_connectivity()
        if lam <= 0:
            raise ValueError("the communication graph is split by the loss of one member; "
                             f"cut vertices: {', '.join(graph.cut_vertices()) or '(the graph is disconnected)'}")
        w = natural_frequency_rad_s or speed_mps / spacing_m
        return cls(w / lam, control_point_rule(speed_mps, d_min_m, heading_bandwidth_rad_s), min_speed_mps,
                   max_speed_mps, max_turn_rate_rad_s)


@dataclass(frozen=True)
class FormationReference:
    """The formation frame's motion known to every member: speed, heading and its rate at this instant."""

    speed_mps: float
    heading_rad: float
    turn_rate_rad_s: float = 0.0


def _rotate(psi: float, fwd: float, right: float) -> tuple[float, float]:
    c, s = math.cos(psi), math.sin(psi)
    return c * fwd - s * right, s * fwd + c * right


def _origin_estimate(state: UnicycleState, place: tuple[float, float], ref: FormationReference,
                     control_point_m: float) -> tuple[float, float]:
    """xi = p - R(psi_0) h: where this member's control point puts the formation's origin."""
    pn = state.north_m + control_point_m * math.cos(state.heading_rad)
    pe = state.east_m + control_point_m * math.sin(state.heading_rad)
    hn, he = _rotate(ref.heading_rad, *place)
    return pn - hn, pe - he


class ConsensusFormation:
    """One member's consensus law; it holds no state beyond its parameters (the law is static)."""

    def __init__(self, params: ConsensusParams) -> None:
        self.params = params

    def reset(self) -> None:
        """Nothing to forget: the law has no memory."""

    def step(self, dt_s: float, own: UnicycleState, own_place: tuple[float, float], ref: FormationReference,
             neighbours: Mapping[str, tuple[UnicycleState, tuple[float, float]]]
             ) -> tuple[FormationCommand, dict[str, float]]:
        """The command for the next ``dt_s`` from this member's and its live neighbours' states and places."""
        if not (math.isfinite(dt_s) and dt_s >= 0):
            raise ValueError(f"dt_s must be finite and >= 0, got {dt_s!r}")
        p = self.params
        D = p.control_point_m
        xi = _origin_estimate(own, own_place, ref, D)
        sn = se = 0.0
        for state, place in neighbours.values():
            xj = _origin_estimate(state, place, ref, D)
            sn += xi[0] - xj[0]
            se += xi[1] - xj[1]
        hn, he = _rotate(ref.heading_rad, *own_place)
        # d/dt R(psi_0) h = psi_0' S R h, S = [[0, -1], [1, 0]]
        un = ref.speed_mps * math.cos(ref.heading_rad) - ref.turn_rate_rad_s * he - p.gain_per_s * sn
        ue = ref.speed_mps * math.sin(ref.heading_rad) + ref.turn_rate_rad_s * hn - p.gain_per_s * se
        c, s = math.cos(own.heading_rad), math.sin(own.heading_rad)
        v = c * un + s * ue
        w = (-s * un + c * ue) / D
        v_cmd = min(max(v, p.min_speed_mps), p.max_speed_mps)
        w_cmd = min(max(w, -p.max_turn_rate_rad_s), p.max_turn_rate_rad_s)
        diag = {"disagreement_m": math.hypot(sn, se), "neighbours": float(len(neighbours)),
                "limited": float(v_cmd != v or w_cmd != w)}
        return FormationCommand(v_cmd, w_cmd), diag
