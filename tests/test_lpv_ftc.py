"""Bounding-box scheduling (194), (226), vertex LMIs (188)-(189), the smooth switch (225), the controller."""

import math
import warnings

import numpy as np
import pytest

from uvpilot.control.lpv_ftc import (BoundingBox, GainSwitch, LpvFtcController, LpvFtcParams, VertexDesign,
                                     VertexGains, lqr_gain, synthesize_vertex_gains)
from uvpilot.errors import SynthesisError

warnings.filterwarnings("ignore", message="Solution may be inaccurate")


def test_box_weights_one_parameter_match_4_4_4():
    # 4.4.4: mu = (rho - 23.8)/(80 - 23.8) on the upper vertex
    box = BoundingBox([23.8], [80.0])
    np.testing.assert_allclose(box.weights([40.0]), [(80 - 40) / 56.2, (40 - 23.8) / 56.2])


def test_box_weights_226_product_form():
    # (226): delta^A in [0.5, 10.5], delta^B in [0.1, 1]; denominators multiply to 9
    box = BoundingBox([0.5, 0.1], [10.5, 1.0])
    mu = box.weights([3.0, 0.4])
    assert mu[3] == pytest.approx((3.0 - 0.5) * (0.4 - 0.1) / 9)
    assert mu[0] == pytest.approx((10.5 - 3.0) * (1 - 0.4) / 9)
    assert mu.sum() == pytest.approx(1.0) and np.all(mu >= 0)
    np.testing.assert_allclose(mu @ box.vertices(), [3.0, 0.4])


def test_box_rejects_bad_input():
    with pytest.raises(ValueError):
        BoundingBox([1.0], [1.0])
    with pytest.raises(ValueError):
        BoundingBox([0.0], [1.0]).weights([math.nan])


def test_gain_switch_is_225():
    sw = GainSwitch(2.0)
    sw.step(0.01, np.zeros((1, 2)))
    for _ in range(50):
        K = sw.step(0.01, np.ones((1, 2)))
    np.testing.assert_allclose(K, 1 - math.exp(-2.0 * 0.5), rtol=1e-12)


def _double_integrator_vertices():
    # p'' = b u with b in {1, 2}, integral action on p: x_a = [int(-p), p, v]
    A = np.array([[0, -1, 0], [0, 0, 1], [0, 0, 0]], float)
    Bs = [np.array([[0], [0], [b]], float) for b in (1.0, 2.0)]
    G = np.array([[1], [0], [0]], float)
    return np.array([A, A]), np.array(Bs), np.array([G, G])


def test_vertex_synthesis_stabilises_whole_polytope():
    A, B, G = _double_integrator_vertices()
    g = synthesize_vertex_gains(A, B, G, VertexDesign(np.eye(3), np.eye(1)))
    for s in np.linspace(0, 1, 11):  # every interior model with its scheduled gain
        Acl = (1 - s) * A[0] + s * A[1] + ((1 - s) * B[0] + s * B[1]) @ g.scheduled([1 - s, s])
        assert np.max(np.linalg.eigvals(Acl).real) < 0
    # the LQ bound: V' + x'Qx + u'Ru <= 0 with V = x' X^-1 x at each vertex
    P = np.linalg.inv(g.X)
    for i in range(2):
        Acl = A[i] + B[i] @ g.K[i]
        L = Acl.T @ P + P @ Acl + np.eye(3) + g.K[i].T @ g.K[i]
        assert np.max(np.linalg.eigvalsh(L)) < 1e-6


def test_input_constraint_bounds_the_command():
    A, B, G = _double_integrator_vertices()
    x0 = np.array([0.0, 1.0, 0.0])
    d = VertexDesign(1e-3 * np.eye(3), 1e-3 * np.eye(1), input_limits=np.array([1.0]), initial_states=(x0,))
    g = synthesize_vertex_gains(A, B, G, d)
    for i in range(2):  # max |K x| over the ellipsoid x' X^-1 x <= 1 is sqrt(K X K')
        assert math.sqrt(float((g.K[i] @ g.X @ g.K[i].T)[0, 0])) <= 1.0 + 1e-3
    assert float(x0 @ np.linalg.solve(g.X, x0)) <= 1 + 1e-3


def test_infeasible_limits_raise_clear_error():
    A, B, G = _double_integrator_vertices()
    d = VertexDesign(np.eye(3), np.eye(1), input_limits=np.array([1e-3]), initial_states=(np.array([0, 100.0, 0]),))
    with pytest.raises(SynthesisError, match="infeasible"):
        synthesize_vertex_gains(A, B, G, d)


def test_singular_model_raises():
    A, B, G = _double_integrator_vertices()
    with pytest.raises(SynthesisError, match="not controllable"):
        synthesize_vertex_gains(A, np.zeros_like(B), G, VertexDesign(np.eye(3), np.eye(1)))


def test_cache_returns_same_gains(tmp_path):
    A, B, G = _double_integrator_vertices()
    d = VertexDesign(np.eye(3), np.eye(1))
    g1 = synthesize_vertex_gains(A, B, G, d, cache_dir=tmp_path)
    g2 = synthesize_vertex_gains(A, B, G, d, cache_dir=tmp_path)
    assert not g1.cached and g2.cached
    np.testing.assert_array_equal(g1.K, g2.K)


def test_lqr_gain_scalar():
    # x' = u, Q = R = 1: P = 1, K = -1
    np.testing.assert_allclose(lqr_gain([[0.0]], [[1.0]], [[1.0]], [[1.0]]), [[-1.0]])


def _controller():
    K = np.array([[[1.0, 0, -40.0, 0, 0], [0, 1.0, 0, -6.0, -4.0]]])
    return LpvFtcController(LpvFtcParams(input_limits=(2.0, math.radians(30)), d11=0.7225),
                            VertexGains(K=K, X=np.eye(5), gamma=1.0, solver="test"))


def test_controller_clips_and_flags():
    c = _controller()
    cmd, d = c.step(0.01, [0.5, 0.0, 0.0], [0.5, math.radians(45)])
    # raw rudder = -6 * (0 - 0.785) = 4.71 rad, clipped to 30 deg; thrust = d11 * 0.5
    assert d["raw"][1] == pytest.approx(6 * math.radians(45))
    assert cmd[1] == pytest.approx(math.radians(30)) and d["saturated"][1]
    assert cmd[0] == pytest.approx(0.7225 * 0.5)


def test_controller_nan_holds_last_command():
    c = _controller()
    first, _ = c.step(0.01, [0.5, 0.0, 0.0], [0.5, 0.1])
    held, d = c.step(0.01, [math.nan, 0.0, 0.0], [0.5, 0.1])
    assert d["fallback"] and np.array_equal(held, first)
    _, d = c.step(0.01, [0.5, 0.0, 0.0], [0.5, 0.1])
    assert not d["fallback"]


def test_polytopic_default_objective_is_trace_z_in_the_models_own_coordinates():
    """cost_weight=None is Remark 1's min trace(Z), Z >= X^-1, in the model's coordinates (Theorem 9).

    So it is the same problem as cost_weight = I and gives the same gains; the solver's
    internal rescaling must not change it. Before the fix (SYNTHESIS_VERSION 1) the default
    minimised trace(Z) in rescaled coordinates: on these two vertices (the augmented
    (183) with A_u, A_r, B_u of 23.8 kg and 80 kg) its gains differed by 130 %, and its
    trace(X^-1) was 8703 against 8643.
    """
    from uvpilot.control.synthesis import SYNTHESIS_VERSION, PolytopicProblem, synthesize_polytopic

    def a(au: float, ar: float) -> np.ndarray:
        return np.array([[0, 0, -1, 0, 0], [0, 0, 0, -1, 0], [0, 0, au, 0, 0], [0, 0, 0, 0, 1], [0, 0, 0, 0, ar]],
                        dtype=float)

    def b(bu: float) -> np.ndarray:
        return np.array([[0, 0], [0, 0], [bu, 0], [0, 0], [0, 0.01028]])

    As, Bs = [a(-0.028, -1.085), a(-0.0088, -2.0217)], [b(0.03876), b(0.012195)]
    default = synthesize_polytopic(PolytopicProblem(As, Bs, None, np.eye(5), np.eye(2)))
    explicit = synthesize_polytopic(PolytopicProblem(As, Bs, None, np.eye(5), np.eye(2), cost_weight=np.eye(5)))
    np.testing.assert_allclose(default.K, explicit.K, rtol=1e-9, atol=1e-12)
    assert np.trace(np.linalg.inv(default.X[0])) == pytest.approx(np.trace(np.linalg.inv(explicit.X[0])), rel=1e-9)
    assert int(SYNTHESIS_VERSION) >= 2  # the change of default objective bumped the cache version (to 2)
