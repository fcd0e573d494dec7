"""Leaderless consensus formation: the graph's connectivity, the consensus rate bound, and a member lost.

The rate is Olfati-Saber and Murray's: for a connected undirected graph the disagreement of
the first-order consensus xi' = c - k L xi decays at least like exp(-k lambda_2 t). The
control point of a unicycle follows p' = u exactly, so the sampled closed loop keeps that
bound to O(dt).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.formation.consensus import ConsensusFormation, ConsensusParams, FormationReference
from uvpilot.formation.graph import CommGraph
from uvpilot.formation.leader_frame import UnicycleState

RING5 = CommGraph("abcde", [("a", "b"), ("b", "c"), ("c", "d"), ("d", "e"), ("e", "a")])
# a V of five, 60 m apart: places (forward, right) in the formation's frame
PLACES = {"a": (0.0, 0.0), "b": (-60.0, -60.0), "c": (-120.0, -120.0), "d": (-60.0, 60.0), "e": (-120.0, 120.0)}


def _arc(s: UnicycleState, v: float, w: float, t_s: float) -> UnicycleState:
    psi = s.heading_rad
    if w == 0.0:
        return UnicycleState(s.north_m + v * t_s * math.cos(psi), s.east_m + v * t_s * math.sin(psi), psi, v, w)
    return UnicycleState(s.north_m + v / w * (math.sin(psi + w * t_s) - math.sin(psi)),
                         s.east_m - v / w * (math.cos(psi + w * t_s) - math.cos(psi)), psi + w * t_s, v, w)


def test_a_ring_is_biconnected_and_its_lambda_2_is_the_cycles() -> None:
    assert RING5.cut_vertices() == ()
    assert RING5.algebraic_connectivity() == pytest.approx(2 - 2 * math.cos(2 * math.pi / 5), rel=1e-12)
    # one member lost: a path of four, lambda_2 = 2 - 2 cos(pi / 4)
    assert RING5.without("c").algebraic_connectivity() == pytest.approx(2 - 2 * math.cos(math.pi / 4), rel=1e-12)
    assert RING5.worst_single_loss_connectivity() == pytest.approx(2 - 2 * math.cos(math.pi / 4), rel=1e-12)
    complete = CommGraph("wxyz", [(a, b) for a in "wxyz" for b in "wxyz" if a < b])
    assert complete.algebraic_connectivity() == pytest.approx(4.0, rel=1e-12)


def test_a_chain_has_cut_vertices_and_the_gain_rule_refuses_it() -> None:
    chain = CommGraph("abc", [("a", "b"), ("b", "c")])
    assert chain.cut_vertices() == ("b",)
    with pytest.raises(ValueError, match="cut vertices: b"):
        ConsensusParams.from_graph(chain, speed_mps=10, spacing_m=60, d_min_m=50, heading_bandwidth_rad_s=10, min_speed_mps=0,
                                   max_speed_mps=30, max_turn_rate_rad_s=2)
    with pytest.raises(ValueError, match="not a member"):
        CommGraph("ab", [("a", "z")])
    with pytest.raises(ValueError, match="itself"):
        CommGraph("ab", [("a", "a")])


def _fly(states: dict[str, UnicycleState], graph: CommGraph, law: ConsensusFormation, t0_s: float,
         duration_s: float, dt_s: float, ref_at) -> tuple[dict[str, UnicycleState], list[tuple[float, float]]]:
    """Step every member over ``duration_s``; return the states and (t, disagreement) samples."""
    D = law.params.control_point_m
    samples = []
    for k in range(int(round(duration_s / dt_s))):
        t = t0_s + k * dt_s
        ref = ref_at(t)
        samples.append((t, _disagreement(states, ref, D)))
        cmds = {}
        for name, st in states.items():
            nbrs = {n: (states[n], PLACES[n]) for n in graph.neighbours(name)}
            cmd, diag = law.step(dt_s, st, PLACES[name], ref, nbrs)
            assert diag["limited"] == 0.0, f"{name} hit a limit at {t:.2f} s"
            cmds[name] = cmd
        states = {n: _arc(st, cmds[n].speed_mps, cmds[n].turn_rate_rad_s, dt_s) for n, st in states.items()}
    return states, samples


def _disagreement(states: dict[str, UnicycleState], ref: FormationReference, D: float) -> float:
    """|| xi - mean xi ||: how far the members are from agreeing where the formation is."""
    xis = []
    for n, st in states.items():
        c, s = math.cos(ref.heading_rad), math.sin(ref.heading_rad)
        f, r = PLACES[n]
        xis.append((st.north_m + D * math.cos(st.heading_rad) - (c * f - s * r),
                    st.east_m + D * math.sin(st.heading_rad) - (s * f + c * r)))
    x = np.array(xis)
    return float(np.linalg.norm(x - x.mean(axis=0)))


@pytest.mark.parametrize("lost", list("abcde"))
def test_the_v_forms_at_the_consensus_rate_and_holds_when_any_member_is_lost(lost: str) -> None:
    params = ConsensusParams.from_graph(RING5, speed_mps=10.0, spacing_m=60.0, d_min_m=50.0, heading_bandwidth_rad_s=10.0, min_speed_mps=0.0,
                                        max_speed_mps=30.0, max_turn_rate_rad_s=2.0)
    law = ConsensusFormation(params)
    w0 = math.radians(0.5)

    def ref_at(t: float) -> FormationReference:
        return FormationReference(10.0, w0 * t, w0)

    rng = np.random.default_rng(3)
    start = {}
    for n, (f, r) in PLACES.items():
        dn, de = rng.uniform(-8.0, 8.0, 2)
        # each member starts on the reference heading, off its place by up to 8 m in each axis
        start[n] = UnicycleState(f + dn - params.control_point_m, r + de, 0.0)
    dt = 0.02
    states, samples = _fly(start, RING5, law, 0.0, 120.0, dt, ref_at)
    rate = params.gain_per_s * RING5.algebraic_connectivity()
    d0 = samples[0][1]
    assert d0 > 5.0
    for t, d in samples:
        # the bound exp(-k lambda_2 t), with 1 % for the held command (k lambda_max dt ~ 0.02)
        assert d <= 1.01 * d0 * math.exp(-rate * t) + 1e-9, f"at {t:.1f} s"
    assert samples[-1][1] < 1e-3 * d0

    # one member is lost (the ring becomes a path of four): the rest re-form from a disturbed state and hold
    rest = RING5.without(lost)
    states = {n: st for n, st in states.items() if n != lost}
    pushed = rest.members[0]
    states[pushed] = UnicycleState(states[pushed].north_m + 6.0, states[pushed].east_m - 4.0,
                                   states[pushed].heading_rad)
    states, samples = _fly(states, rest, law, 120.0, 200.0, dt, ref_at)
    rate4 = params.gain_per_s * rest.algebraic_connectivity()
    d0 = samples[0][1]
    for t, d in samples:
        assert d <= 1.01 * d0 * math.exp(-rate4 * (t - 120.0)) + 1e-9, f"at {t:.1f} s"
    assert samples[-1][1] < 1e-3 * d0
    # and it turns with the reference. A member's control point p = R(psi_0) h + origin moves at
    # (v_0 - w_0 r, w_0 f) in the formation's frame, i.e. at speed V along psi_0 + delta; its
    # heading is inside that tangent by asin(D w_0 / V) (the along-track and normal parts of p' = u)
    name = rest.members[-1]
    f, r = PLACES[name]
    delta = math.atan2(w0 * f, 10.0 - w0 * r)
    speed = math.hypot(10.0 - w0 * r, w0 * f)
    lag = math.asin(params.control_point_m * w0 / speed)
    assert states[name].heading_rad == pytest.approx(w0 * 320.0 + delta - lag, abs=1e-4)
