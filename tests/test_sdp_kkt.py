"""The sparse Newton system for CVXOPT (uvpilot.control.sdp_kkt) is CVXOPT's own, to rounding.

Compared with ``cvxopt.misc.kkt_chol`` (the solver conelp uses by default, which forms W^-T G densely)
on the same data and the same Nesterov-Todd scalings: a random problem with 'l' and 's' cones whose
G also holds entries above the diagonal of its blocks (conelp reads the lower triangle only), and
a design solved both ways.
"""

from __future__ import annotations

import numpy as np
import pytest
from cvxopt import matrix, misc, spmatrix

import uvpilot.control.synthesis as syn
from uvpilot.control import sdp_kkt
from uvpilot.control.adaptive_ftc import AftcDesign
from uvpilot.control.nomoto import NomotoModel
from uvpilot.control.synthesis import TrackingProblem, synthesize_tracking
from uvpilot.loading.catalogue import load_vessel


def _problem(rng: np.random.Generator, n: int, dims: dict, density: float) -> spmatrix:
    rows = dims["l"] + sum(dims["q"]) + sum(k * k for k in dims["s"])
    g = rng.standard_normal((rows, n)) * (rng.random((rows, n)) < density)
    i, j = np.nonzero(g)
    return spmatrix(g[i, j].tolist(), i.tolist(), j.tolist(), (rows, n))


def _scaling(rng: np.random.Generator, dims: dict) -> dict:
    d = rng.uniform(0.5, 2.0, dims["l"])
    w: dict = {"d": matrix(d), "di": matrix(1.0 / d), "beta": [], "v": [], "r": [], "rti": []}
    for k in dims["s"]:
        r = np.eye(k) + 0.4 * rng.standard_normal((k, k)) / np.sqrt(k)
        w["r"].append(matrix(r))
        w["rti"].append(matrix(np.linalg.inv(r).T.copy()))
    return w


def _lower(z: np.ndarray, dims: dict) -> np.ndarray:
    """The entries conelp reads: the 'l' part and each block's lower triangle."""
    keep = [np.ones(dims["l"], bool)]
    for k in dims["s"]:
        idx = np.arange(k * k)
        keep.append(idx % k >= idx // k)
    return z[np.concatenate(keep)]


@pytest.fixture
def always_sparse(monkeypatch: pytest.MonkeyPatch) -> None:
    """The sparse Newton system for problems of any size (these are below its size threshold)."""
    monkeypatch.setattr(sdp_kkt, "DENSE_BELOW", 0.0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_newton_system_solves_as_cvxopts_own(seed: int, always_sparse: None) -> None:
    rng = np.random.default_rng(seed)
    dims = {"l": 3, "q": [], "s": [5, 3]}
    _solves_as_cvxopts_own(rng, _problem(rng, 12, dims, 0.3), dims)


@pytest.mark.parametrize("seed", [5, 6])
def test_blocks_that_hold_some_of_the_variables_solve_as_cvxopts_own(seed: int, always_sparse: None) -> None:
    """As an LMI design's blocks do (Theorem 6 of 4.2: 291, 420 and 326 of 537): the first block holds
    variables 0-7, the second 5-11 and the 'l' rows all, so each block's products run over its own."""
    rng = np.random.default_rng(seed)
    dims = {"l": 3, "q": [], "s": [5, 3]}
    n = 12
    g = np.array(matrix(_problem(rng, n, dims, 0.6)))
    g[3:28, 8:] = 0.0
    g[28:, :5] = 0.0
    i, j = np.nonzero(g)
    G = spmatrix(g[i, j].tolist(), i.tolist(), j.tolist(), g.shape)
    blocks = sdp_kkt._blocks(sdp_kkt._csr(G), dims)
    assert [b.vars.tolist() for b in blocks] == [list(range(8)), list(range(5, 12))]
    _solves_as_cvxopts_own(rng, G, dims)


def _solves_as_cvxopts_own(rng: np.random.Generator, G: spmatrix, dims: dict) -> None:
    n = G.size[1]
    A = spmatrix([], [], [], (0, n))
    W = _scaling(rng, dims)
    reference = misc.kkt_chol(G, dims, A)(W)
    ours = sdp_kkt.sparse_lmi_kktsolver(None, G, None, dims, A, None)(W)
    x = matrix(rng.standard_normal(n))
    z = matrix(rng.standard_normal(G.size[0]))
    y = matrix(0.0, (0, 1))
    x0, z0, x1, z1 = matrix(x), matrix(z), matrix(x), matrix(z)
    reference(x0, y, z0)
    ours(x1, y, z1)
    x0a, x1a = np.array(x0).ravel(), np.array(x1).ravel()
    z0a, z1a = _lower(np.array(z0).ravel(), dims), _lower(np.array(z1).ravel(), dims)
    # the same linear system, so equal to rounding (the solution's entries are of order 1 to 100)
    assert np.abs(x1a - x0a).max() <= 1e-9 * np.abs(x0a).max()
    assert np.abs(z1a - z0a).max() <= 1e-9 * np.abs(z0a).max()


def test_with_equality_constraints_it_is_cvxopts_own(always_sparse: None) -> None:
    rng = np.random.default_rng(4)
    dims = {"l": 2, "q": [], "s": [3]}
    n = 6
    G = _problem(rng, n, dims, 0.5)
    A = spmatrix([1.0, 1.0], [0, 0], [0, 1], (1, n))
    W = _scaling(rng, dims)
    reference = misc.kkt_chol(G, dims, A)(W)
    ours = sdp_kkt.sparse_lmi_kktsolver(None, G, None, dims, A, None)(W)
    x, y, z = matrix(rng.standard_normal(n)), matrix(rng.standard_normal(1)), matrix(rng.standard_normal(G.size[0]))
    args0 = (matrix(x), matrix(y), matrix(z))
    args1 = (matrix(x), matrix(y), matrix(z))
    reference(*args0)
    ours(*args1)
    for a, b in zip(args0, args1):
        assert np.array_equal(np.array(a), np.array(b))


def test_a_design_solved_with_it_is_the_design_solved_without(monkeypatch: pytest.MonkeyPatch,
                                                              always_sparse: None) -> None:
    # the 4.3 heading design on the thesis-3.1 vessel's Nomoto model, by its LMIs (cvxpy and CVXOPT)
    d = AftcDesign()
    vessel = load_vessel("thesis-3.1")
    aug = NomotoModel.from_vessel(vessel).augmented()
    q = np.diag([1.0 / d.z_max_rad_s ** 2, 1.0 / d.psi_max_rad ** 2, 1.0 / d.r_max_rad_s ** 2])
    p = TrackingProblem(aug.a, aug.b, aug.g, q, np.array([[1.0 / vessel.max_yaw_moment_nm ** 2]]), gamma=None,
                        solver="CVXOPT", method="lmi")
    made = []
    real = sdp_kkt.sparse_lmi_kktsolver

    def counted(*args):  # type: ignore[no-untyped-def]
        made.append(args[3])
        return real(*args)

    monkeypatch.setattr(sdp_kkt, "sparse_lmi_kktsolver", counted)
    ours = synthesize_tracking(p)
    assert made and made[0]["s"], made  # solved on ours, with its LMI blocks
    monkeypatch.setattr(syn, "_has_equalities", lambda cp, problem: True)  # cvxpy's default Newton system
    reference = synthesize_tracking(p)
    assert len(made) == 1
    # the same iterates to rounding (measured: 1e-11 apart), so far closer than CVXOPT's reltol of 1e-6
    assert np.abs(ours.K - reference.K).max() <= 1e-7 * np.abs(reference.K).max()  # entries that are 0 differ by 1e-15
    assert ours.gamma == pytest.approx(reference.gamma, rel=1e-7)


def test_theorem_6_of_4_2_converges_on_cvxopt_with_it_to_cvxopts_own_design(monkeypatch: pytest.MonkeyPatch,
                                                                             tmp_path) -> None:
    # the bounded Theorem 6 design (51, 40 and 28-row LMIs, 537 variables, above the size threshold): with
    # the right-hand sides scaled twice (W^-1 W^-T bz) instead of by the scaled columns, CVXOPT stalled near
    # the optimum (100 iterations, then Clarabel)
    assert 537 ** 2 * 4995 > sdp_kkt.DENSE_BELOW
    from uvpilot.control.quad_aftc import design_quad_aftc
    from uvpilot.control.synthesis_cache import SynthesisCache
    from uvpilot.loading.catalogue import load_airframe

    quad = load_airframe("thesis-4.1")
    built = []
    schur = sdp_kkt.schur_complement
    monkeypatch.setattr(sdp_kkt, "schur_complement", lambda *a: built.append(1) or schur(*a))
    ours = design_quad_aftc(quad, cache=SynthesisCache(tmp_path / "ours")).gain
    assert len(built) > 10  # one Newton matrix an iteration, on the sparse solver
    monkeypatch.setattr(syn, "_has_equalities", lambda cp, problem: True)
    reference = design_quad_aftc(quad, cache=SynthesisCache(tmp_path / "reference")).gain
    assert ours.solver == reference.solver == "CVXOPT"
    assert np.abs(ours.K - reference.K).max() <= 1e-7 * np.abs(reference.K).max()  # entries that are 0 differ by 1e-15
