"""Theorem 9 on a plant that falls apart into independent subsystems is solved part by part,
and the parts' design is the design of the whole.

The plant: two double integrators driven through a mixer M (u = M^-1 v), as a quadrotor's
motors drive its thrust and torques: B = blockdiag(b, b) M couples both through every input,
but in v = M u they are independent. With one vertex, Theorem 9's LMIs are Theorem 5's, whose
optimum is the H-infinity Riccati solution: P and K are known without a conic solver.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvpilot.control.synthesis import (
    PolytopicProblem,
    TrackingProblem,
    _independent_parts,
    riccati_tracking,
    synthesize_polytopic,
)

DI = np.array([[0.0, 1.0], [0.0, 0.0]])
A2 = np.block([[DI, np.zeros((2, 2))], [np.zeros((2, 2)), DI]])
MIX = np.array([[1.0, 1.0], [1.0, -1.0]])  # v = MIX u: sum and difference of two motors
B2 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 2.0]]) @ MIX
G2 = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])  # one force on each axis
Q2 = np.diag([1.0, 0.5, 2.0, 1.0])
R2 = MIX.T @ np.diag([1.0, 4.0]) @ MIX  # the cost of v, independent per axis


def test_the_mixer_plant_falls_into_its_two_axes() -> None:
    p = PolytopicProblem((A2,), (B2,), (G2,), Q2, R2, gamma=3.0)
    parts = _independent_parts(p)
    assert parts is not None and len(parts.parts) == 2
    assert sorted(tuple(s.tolist()) for s, _, _ in parts.parts) == [(0, 1), (2, 3)]
    assert sorted(tuple(w.tolist()) for _, _, w in parts.parts) == [(0,), (1,)]


def test_a_coupling_term_keeps_the_plant_whole() -> None:
    A = A2.copy()
    A[1, 2] = 0.3  # the second axis's position pushes the first
    assert _independent_parts(PolytopicProblem((A,), (B2,), (G2,), Q2, R2, gamma=3.0)) is None


@pytest.mark.parametrize("gamma", [3.0, None])
def test_parts_give_the_riccati_optimum_of_the_whole(gamma: float | None) -> None:
    poly = synthesize_polytopic(PolytopicProblem((A2,), (B2,), (G2,), Q2, R2, gamma=gamma))
    ric = riccati_tracking(TrackingProblem(A2, B2, G2, Q2, R2, gamma=gamma))
    assert ric is not None
    # the polytopic objective is trace(Z) with W0 = I, the Riccati route's trace(W0 P) the same
    np.testing.assert_allclose(np.linalg.inv(poly.X[0]), ric.P, rtol=2e-4, atol=1e-6)
    np.testing.assert_allclose(poly.K[0], ric.K, rtol=2e-4, atol=1e-5)
    if gamma is None:
        assert poly.gamma == pytest.approx(ric.gamma, rel=1e-3)
    # K = -R^-1 B^T P couples the motors although the axes are independent
    assert np.all(np.abs(poly.K[0]) > 1e-3)
