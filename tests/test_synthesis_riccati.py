"""Theorem 5 by its Riccati form, checked against the LMIs it replaces and against hand computation.

The stabilising solution of the H-infinity ARE is the least P of the Riccati inequality (59), so
the LMI (98)-(99), imposed with a small strictness margin, can only approach it from above: the
Riccati cost is never above the LMI's, and the gains agree to the LMI solver's accuracy (Clarabel's
~1e-8 on the objective gives ~1e-6 on K here; the tolerance sits 100 times above that).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uvpilot.control.lpv_ftc import lqr_gain
from uvpilot.control.nomoto import NomotoModel
from uvpilot.control.quad_baseline import baseline_problem
from uvpilot.control.synthesis import TrackingProblem, state_bound, synthesize_tracking
from uvpilot.errors import SynthesisError
from uvpilot.loading.catalogue import load_airframe


def _cost(p: TrackingProblem, g) -> float:  # noqa: ANN001
    W0 = np.eye(p.n_states) if p.cost_weight is None else p.cost_weight
    return float(np.trace(W0 @ g.Z)) + (0.0 if g.gamma is None or p.gamma is not None else p.gamma_weight * g.gamma ** 2)


def _problems() -> dict[str, TrackingProblem]:
    aug = NomotoModel(0.5, 2.0).augmented()
    q = np.diag([1.0, 1.0 / math.radians(30) ** 2, 1.0 / math.radians(20) ** 2])
    return {
        "quadrotor 4.1 baseline (free gamma)": baseline_problem(load_airframe("thesis-4.1")),
        "USV heading 4.3 (free gamma)": TrackingProblem(aug.a, aug.b, aug.g, q, np.array([[1.0 / 50.0 ** 2]])),
        "USV heading 4.3 (gamma 5)": TrackingProblem(aug.a, aug.b, aug.g, q, np.array([[1.0 / 50.0 ** 2]]), gamma=5.0),
    }


@pytest.mark.parametrize("name", list(_problems()))
def test_the_riccati_gain_is_the_lmis_and_its_cost_no_higher(name: str) -> None:
    p = _problems()[name]
    ric = synthesize_tracking(replace(p, method="riccati"))
    lmi = synthesize_tracking(replace(p, method="lmi"))
    assert ric.solver == "RICCATI" and lmi.solver in ("CVXOPT", "CLARABEL", "SCS")
    assert ric.K == pytest.approx(lmi.K, rel=1e-3, abs=1e-3 * np.abs(lmi.K).max())
    assert _cost(p, ric) <= _cost(p, lmi) * (1 + 1e-9)
    assert _cost(p, ric) == pytest.approx(_cost(p, lmi), rel=1e-4)
    # auto takes the Riccati route for these (no bounds, full state feedback)
    assert synthesize_tracking(p).solver == "RICCATI"


def test_a_scalar_h_infinity_design_by_hand() -> None:
    """x' = x + u + w, Q = R = 1, gamma = 2: 2P - P^2 (1 - 1/4) + 1 = 0, so P = (1 + sqrt(1.75)) / 0.75."""
    p = TrackingProblem(np.array([[1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.eye(1), np.eye(1), gamma=2.0)
    g = synthesize_tracking(p)
    P = (1.0 + math.sqrt(1.75)) / 0.75
    assert g.P[0, 0] == pytest.approx(P, rel=1e-12)
    assert g.K[0, 0] == pytest.approx(-P, rel=1e-12)
    assert g.lmi_residual == pytest.approx(0.0, abs=1e-12)


def test_without_a_disturbance_channel_it_is_the_lqr() -> None:
    A = np.array([[0.0, 1.0], [0.0, -0.5]])
    B = np.array([[0.0], [2.0]])
    p = TrackingProblem(A, B, None, np.diag([4.0, 1.0]), np.array([[0.5]]))
    assert synthesize_tracking(p).K == pytest.approx(lqr_gain(A, B, np.diag([4.0, 1.0]), np.array([[0.5]])), rel=1e-12)


def test_bounded_problems_keep_the_lmis() -> None:
    A = np.array([[0.0, 1.0], [0.0, -0.5]])
    B = np.array([[0.0], [2.0]])
    bound = (state_bound(1, 2.0, 2, 1),)
    p = TrackingProblem(A, B, None, np.eye(2), np.eye(1), bounds=bound, initial_states=np.eye(2), r_max=5.0)
    assert not p.has_riccati_form
    assert synthesize_tracking(p).solver in ("CVXOPT", "CLARABEL", "SCS")
    with pytest.raises(SynthesisError, match="method 'riccati' needs a problem without bounds or initial states"):
        synthesize_tracking(replace(p, method="riccati"))


def test_a_gamma_below_the_h_infinity_infimum_is_refused_by_both_routes() -> None:
    """The 4.3 heading problem has its H-infinity infimum near 2.3: gamma 2 has no solution at all."""
    aug = NomotoModel(0.5, 2.0).augmented()
    q = np.diag([1.0, 1.0 / math.radians(30) ** 2, 1.0 / math.radians(20) ** 2])
    p = TrackingProblem(aug.a, aug.b, aug.g, q, np.array([[1.0 / 50.0 ** 2]]), gamma=2.0)
    with pytest.raises(SynthesisError):
        synthesize_tracking(replace(p, method="riccati"))
    with pytest.raises(SynthesisError):
        synthesize_tracking(replace(p, method="lmi"))
