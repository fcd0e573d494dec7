"""LMI synthesis: augmentation by hand, LQR/Riccati agreement, H-infinity bound,
ellipsoid guarantees checked by simulation, structure, infeasibility, vertices."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla

from uvpilot.control.synthesis import (
    PolytopicProblem,
    TrackingProblem,
    actuator_amplitude_bounds,
    actuator_rate_bounds,
    augment_actuator,
    augment_integral,
    bounding_box_vertices,
    bounding_box_weights,
    command_bound,
    error_feedback_gain,
    schedule_gain,
    state_bound,
    synthesize_polytopic,
    synthesize_tracking,
)
from uvpilot.errors import SynthesisError

SQ3 = math.sqrt(3.0)
# Double integrator x'' = u: with Q = I, R = 1 the Riccati solution is
# P = [[sqrt3, 1], [1, sqrt3]] and the LQR gain K = -R^-1 B^T P = [-1, -sqrt3] (by hand:
# the ARE gives p12^2 = 1, p22^2 = 2 p12 + 1 = 3, p11 = p12 p22).
A_DI = np.array([[0.0, 1.0], [0.0, 0.0]])
B_DI = np.array([[0.0], [1.0]])
P_DI = np.array([[SQ3, 1.0], [1.0, SQ3]])


def test_augment_integral_by_hand() -> None:
    A = np.array([[0.0, 1.0], [-2.0, -3.0]])
    B = np.array([[0.0], [1.0]])
    G = np.array([[1.0], [0.0]])
    C = np.array([[1.0, 0.0]])
    Aa, Ba, Ga, Ca = augment_integral(A, B, G, C)
    # x_a = [int(y_ref - x1), x1, x2]: the integral's rate is -x1 (+ y_ref through Ga)
    np.testing.assert_array_equal(Aa, [[0, -1, 0], [0, 0, 1], [0, -2, -3]])
    np.testing.assert_array_equal(Ba, [[0], [0], [1]])
    np.testing.assert_array_equal(Ga, [[0, 1], [1, 0], [0, 0]])  # w_a = [w; y_ref]
    np.testing.assert_array_equal(Ca, [[1, 0, 0], [0, 1, 0]])
    _, _, Ga0, _ = augment_integral(A, B, None, C)
    np.testing.assert_array_equal(Ga0, [[1], [0], [0]])


def test_augment_actuator_by_hand_and_dc_gain() -> None:
    Aa, Ba, Ga, _ = augment_integral([[-1.0]], [[2.0]], [[1.0]], [[1.0]])
    Ab, Bb, Gb = augment_actuator(Aa, Ba, Ga, [[4.0]], [[3.0]])
    np.testing.assert_array_equal(Ab, [[0, -1, 0], [0, -1, 2], [0, 0, -4]])
    np.testing.assert_array_equal(Bb, [[0], [0], [3]])
    np.testing.assert_array_equal(Gb, [[0, 1], [1, 0], [0, 0]])
    # the actuator alone, u' = -4 u + 3 u_c, settles at u = (3/4) u_c
    u_ss = np.linalg.solve(Ab[2:, 2:], -Bb[2:] * 1.0)
    assert u_ss[0, 0] == pytest.approx(0.75)


def test_augment_rejects_bad_shapes_and_nan() -> None:
    with pytest.raises(ValueError, match="B must have 2 rows"):
        augment_integral(np.eye(2), np.ones((3, 1)), None, np.eye(2))
    with pytest.raises(SynthesisError, match="non-finite"):
        augment_integral([[np.nan]], [[1.0]], None, [[1.0]])


def test_lq_bound_matches_riccati_without_disturbance() -> None:
    gain = synthesize_tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), method="lmi"))
    P_are = sla.solve_continuous_are(A_DI, B_DI, np.eye(2), np.eye(1))
    np.testing.assert_allclose(P_are, P_DI, rtol=1e-12)
    np.testing.assert_allclose(gain.P, P_are, rtol=1e-4)
    np.testing.assert_allclose(gain.K, [[-1.0, -SQ3]], rtol=1e-4)
    assert gain.gamma is None and gain.solver == "CVXOPT"  # the first solver of the order, not a fallback
    assert gain.lmi_residual < 0


@pytest.mark.parametrize("x0", [[1.0, 0.0], [0.0, 1.0], [1.0, -1.0], [-2.0, 0.5]])
def test_lq_bound_is_above_riccati_cost_and_close_for_large_gamma(x0: list[float]) -> None:
    x0 = np.array(x0)
    gain = synthesize_tracking(TrackingProblem(A_DI, B_DI, B_DI, np.eye(2), np.eye(1), gamma=1e3))
    riccati = float(x0 @ P_DI @ x0)  # the exact optimal LQ cost from x0
    bound = gain.cost_bound(x0)
    assert bound >= riccati * (1 - 1e-6)
    assert bound == pytest.approx(riccati, rel=1e-3)
    # the certified bound (58) holds for the simulated cost of the designed loop
    Acl = A_DI + B_DI @ gain.K
    L = sla.solve_continuous_lyapunov(Acl.T, -(np.eye(2) + gain.K.T @ gain.K))
    assert float(x0 @ L @ x0) <= bound * (1 + 1e-9)


def test_free_gamma_certifies_the_hinf_norm_and_respects_its_lower_limit() -> None:
    # With w entering like u, a bounded state at DC needs u = -w, so |z| >= |u| = |w| at
    # omega -> 0: no gain has gamma < 1. A free gamma trades trace(Z) against gamma^2.
    gain = synthesize_tracking(TrackingProblem(A_DI, B_DI, B_DI, np.eye(2), np.eye(1), gamma=None))
    assert gain.gamma is not None and gain.gamma >= 1.0
    # the certified gamma bounds the closed loop's H-infinity norm w -> [x; u] on a frequency grid
    Acl = A_DI + B_DI @ gain.K
    Cz = np.vstack([np.eye(2), gain.K])
    peak = max(np.linalg.svd(Cz @ np.linalg.solve(1j * w * np.eye(2) - Acl, B_DI), compute_uv=False)[0]
               for w in np.logspace(-4, 3, 400))
    assert 1.0 - 1e-3 <= peak <= gain.gamma
    # a heavier weight on gamma buys a smaller gamma at a larger LQ bound
    heavy = synthesize_tracking(TrackingProblem(A_DI, B_DI, B_DI, np.eye(2), np.eye(1), gamma=None,
                                                gamma_weight=100.0))
    assert 1.0 <= heavy.gamma < gain.gamma
    assert np.trace(heavy.P) > np.trace(gain.P)


def test_gamma_below_minimum_is_infeasible_with_a_clear_message() -> None:
    with pytest.raises(SynthesisError, match=r"infeasible with gamma = 0\.5 \(the least achievable is 1\)"):
        synthesize_tracking(TrackingProblem(A_DI, B_DI, B_DI, np.eye(2), np.eye(1), gamma=0.5))


# A first-order plant x' = -0.5 x + u + w tracking y_ref with an integral and a
# first-order actuator u' = -u + u_c (a = b = 1): augmented state [int eps, x, u].
def _actuated_plant() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    Aa, Ba, Ga, _ = augment_integral([[-0.5]], [[1.0]], [[1.0]], [[1.0]])
    W1 = np.array([[1.0]])
    W2 = np.array([[1.0]])
    Ab, Bb, Gb = augment_actuator(Aa, Ba, Ga, W1, W2)
    return Ab, Bb, Gb, W1, W2


# a unit plant error, a unit integral error and a 0.2 actuator offset: they span the state space
X0 = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.2]])


def _problem(rate_limit: float, feedback_states: tuple[int, ...] | None = None,
             amplitude: float = 1.0, state_limit: float | None = None) -> TrackingProblem:
    Ab, Bb, Gb, W1, W2 = _actuated_plant()
    n, m = Bb.shape
    bounds = actuator_amplitude_bounds(2, [amplitude], n, m) + actuator_rate_bounds(2, W1, W2, [rate_limit], n)
    if state_limit is not None:
        bounds += (state_bound(1, state_limit, n, m, "plant state"),)
    return TrackingProblem(Ab, Bb, Gb, 0.1 * np.eye(n), 0.1 * np.eye(m), gamma=None, bounds=bounds, r_max=3.0,
                           initial_states=X0, feedback_states=feedback_states)


def _simulate_from_boundary(gain, bounds, directions: int = 24, t_end_s: float = 40.0):  # noqa: ANN001, ANN202
    """Worst |(F + H K) x(t)| over trajectories of x' = Acl x started on the ellipsoid's boundary."""
    Ab, Bb, *_ = _actuated_plant()
    Acl = Ab + Bb @ gain.K
    Phi = sla.expm(Acl * 0.02)
    w, V = np.linalg.eigh(gain.P)
    half_inv = V @ np.diag(w ** -0.5) @ V.T  # P^-1/2 maps the unit sphere to x^T P x = 1
    rng = np.random.default_rng(3)
    dirs = [v / np.linalg.norm(v) for v in rng.normal(size=(directions, 3))]
    # plus, for each bound, the boundary point where its linear form is largest
    for b in bounds:
        c = b.row(gain.K)
        dirs.append(half_inv @ c / np.linalg.norm(half_inv @ c))
    worst = np.zeros(len(bounds))
    for d in dirs:
        x = gain.r_max * half_inv @ d
        assert x @ gain.P @ x == pytest.approx(gain.r_max ** 2)
        for _ in range(int(t_end_s / 0.02)):
            for k, b in enumerate(bounds):
                worst[k] = max(worst[k], abs(b.row(gain.K) @ x))
            x = Phi @ x
    return worst


@pytest.mark.parametrize("feedback_states", [None, (0, 1)], ids=["full-state", "actuator-not-fed-back"])
def test_trajectories_from_the_ellipsoid_keep_every_limit(feedback_states: tuple[int, ...] | None) -> None:
    problem = _problem(0.5, feedback_states, amplitude=1.0, state_limit=1.2)
    gain = synthesize_tracking(problem)
    assert gain.max_real_eigenvalue < 0
    assert all(gain.in_ellipsoid(x0) for x0 in X0)
    worst = _simulate_from_boundary(gain, problem.bounds)
    limits = np.array([b.limit for b in problem.bounds])
    assert np.all(worst <= limits * (1 + 1e-6))
    # the rate bound is active: some boundary start reaches it, so the check can fail
    rate = [i for i, b in enumerate(problem.bounds) if b.kind == "rate"][0]
    assert worst[rate] >= 0.99 * limits[rate]
    np.testing.assert_allclose([mg.worst_case for mg in gain.margins], worst, rtol=1e-3, atol=1e-6)


def test_output_feedback_structure_gives_zero_gain_on_excluded_states() -> None:
    gain = synthesize_tracking(_problem(0.5, feedback_states=(0, 1)))
    assert gain.K[0, 2] == 0.0
    assert np.all(np.abs(gain.K[0, :2]) > 1e-3)
    assert gain.max_real_eigenvalue < 0


@pytest.mark.parametrize(
    "feedback_states, rates",
    [(None, (1.0, 0.5, 0.2, 0.05)), ((0, 1), (1.0, 0.5, 0.25))],
    ids=["full-state", "actuator-not-fed-back"],
)
def test_tightening_the_rate_limit_lowers_the_gain(feedback_states: tuple[int, ...] | None,
                                                   rates: tuple[float, ...]) -> None:
    # The gain on [int eps, x] shrinks: u_r = b K x - a u must stay small on the same ellipsoid.
    # (With full state, the gain on u itself grows towards a/b, which cancels -a u in u_r.)
    norms = [np.linalg.norm(synthesize_tracking(_problem(rate, feedback_states)).K[0, :2]) for rate in rates]
    assert all(a > b for a, b in zip(norms, norms[1:]))
    assert norms[-1] < 0.25 * norms[0]


def test_structured_gain_cannot_meet_a_rate_below_the_actuators_own_decay() -> None:
    # The initial state u = 0.2 (actuator offset, nothing else) lies in the ellipsoid; with K_u = 0
    # its rate is u_r = -a u = -0.2 whatever the other gains are, so a 0.05 limit is impossible.
    with pytest.raises(SynthesisError, match=r"rate actuator 0 rate <= 0\.05"):
        synthesize_tracking(_problem(0.05, (0, 1)))


def test_infeasible_rate_limit_names_the_constraint() -> None:
    Ab, Bb, Gb, W1, W2 = _actuated_plant()
    bounds = actuator_rate_bounds(2, W1, W2, [1e-3], 3)
    problem = TrackingProblem(Ab, Bb, Gb, np.eye(3), np.eye(1), gamma=5.0, bounds=bounds, r_max=5.0,
                              initial_states=X0)
    with pytest.raises(SynthesisError, match=r"rate limit 0\.001 \(actuator 0 rate\) cannot be met for r_max = 5"):
        synthesize_tracking(problem)


def test_command_bound_without_actuator_state() -> None:
    # |u| <= 0.5 for the double integrator from every state with x^T P x <= 1
    bounds = (command_bound(0, 0.5, 2, 1),)
    gain = synthesize_tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), bounds=bounds))
    c = gain.K[0]
    worst = math.sqrt(c @ np.linalg.inv(gain.P) @ c)  # max of |K x| on x^T P x <= 1
    assert worst <= 0.5 * (1 + 1e-6)
    assert gain.margins[0].worst_case == pytest.approx(worst, rel=1e-9)
    assert np.linalg.norm(gain.K) < np.linalg.norm([1.0, SQ3])  # tighter than the unconstrained LQR


def test_a_bound_that_never_binds_leaves_the_design_as_it_was() -> None:
    # One bound is its own LMI; two share one (synthesis._bounds_lmi). The shared form is the same set
    # (Schur complement), so a state bound far above anything the ellipsoid reaches changes nothing.
    one = (command_bound(0, 0.5, 2, 1),)
    two = one + (state_bound(0, 1e3, 2, 1, "far"),)
    a, b = (synthesize_tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), bounds=bd))
            for bd in (one, two))
    assert b.margins[1].worst_case < 1e-2 * 1e3  # never near its limit (0.87)
    assert b.margins[0].worst_case == pytest.approx(0.5, rel=1e-5)  # the command bound binds in both
    assert np.trace(b.Z) == pytest.approx(np.trace(a.Z), rel=1e-6)
    np.testing.assert_allclose(b.K, a.K, rtol=1e-4)


def test_unstabilisable_model_raises() -> None:
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B = np.array([[0.0], [1.0]])  # the unstable mode at +1 gets no input
    with pytest.raises(SynthesisError, match="not stabilisable.*eigenvalue 1"):
        synthesize_tracking(TrackingProblem(A, B, None, np.eye(2), np.eye(1)))


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"A": [[np.nan, 0], [0, 0]]}, SynthesisError, "A has non-finite"),
        ({"R": [[0.0]]}, SynthesisError, "R must be positive definite"),
        ({"Q": -np.eye(2)}, SynthesisError, "Q must be positive semidefinite"),
        ({"B": np.ones((3, 1))}, ValueError, "B must have 2 rows"),
        ({"gamma": -1.0}, SynthesisError, "gamma must be finite"),
        ({"r_max": 0.0}, SynthesisError, "r_max must be"),
    ],
)
def test_bad_problem_input(kwargs: dict, error: type, match: str) -> None:
    args = {"A": A_DI, "B": B_DI, "G": None, "Q": np.eye(2), "R": np.eye(1)}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        TrackingProblem(**args)


def test_error_feedback_gain_decay_rate() -> None:
    # The augmented Nomoto error system of (162): x = [int e, psi, r], m33 = 2, d33 = 1
    Aa, Ba, _, _ = augment_integral([[0.0, 1.0], [0.0, -0.5]], [[0.0], [0.5]], None, [[1.0, 0.0]])
    fb = error_feedback_gain(Aa, Ba, decay_rate_per_s=0.3)
    Acl = Aa + Ba @ fb.F
    assert fb.eigenvalues.real.max() <= -0.3 + 1e-6
    lyap = Acl.T @ fb.P + fb.P @ Acl + 2 * 0.3 * fb.P  # (149) with the decay margin
    assert np.linalg.eigvalsh(lyap).max() <= 1e-6 * np.linalg.norm(fb.P, 2)
    # more decay needs more gain
    faster = error_feedback_gain(Aa, Ba, decay_rate_per_s=1.0)
    assert np.linalg.norm(faster.F) > np.linalg.norm(fb.F)
    with pytest.raises(SynthesisError, match="not stabilisable"):
        error_feedback_gain(Aa, np.zeros_like(Ba))


# Two vertices of the surge/yaw LPV model of 4.4.4 (thesis's A_a1, A_a2, B_a1, B_a2,
# states [int e_u, int e_psi, u, psi, r], inputs [tau_u, theta]).
def _thesis_44_vertices() -> tuple[list[np.ndarray], list[np.ndarray]]:
    def a(au: float, ar: float) -> np.ndarray:
        return np.array([[0, 0, -1, 0, 0], [0, 0, 0, -1, 0], [0, 0, au, 0, 0], [0, 0, 0, 0, 1], [0, 0, 0, 0, ar]],
                        dtype=float)

    def b(bu: float) -> np.ndarray:
        return np.array([[0, 0], [0, 0], [bu, 0], [0, 0], [0, 0.01028]])

    return [a(-0.028, -1.085), a(-0.0088, -2.0217)], [b(0.03876), b(0.012195)]


@pytest.mark.parametrize("lyapunov", ["common", "vertex"])
def test_polytopic_gains_stabilise_both_vertices_and_their_combinations(lyapunov: str) -> None:
    As, Bs = _thesis_44_vertices()
    res = synthesize_polytopic(PolytopicProblem(As, Bs, None, np.eye(5), np.eye(2), lyapunov=lyapunov))
    assert res.K.shape == (2, 2, 5)
    for i in range(2):
        assert np.linalg.eigvals(As[i] + Bs[i] @ res.K[i]).real.max() < 0
    if lyapunov == "common":
        P = np.linalg.inv(res.X[0])
        for mu in np.linspace(0, 1, 11):
            A = mu * As[0] + (1 - mu) * As[1]
            B = mu * Bs[0] + (1 - mu) * Bs[1]
            Acl = A + B @ res.gain([mu, 1 - mu])
            assert np.linalg.eigvals(Acl).real.max() < 0
            # one V = x^T P x decreases at every mu: stability even while mu varies
            assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl).max() < 0


def test_polytopic_with_hinf_and_a_gain_that_differs_per_vertex() -> None:
    A1 = np.array([[0.0, 1.0], [0.0, -1.0]])
    A2 = np.array([[0.0, 1.0], [0.0, -3.0]])
    B1 = np.array([[0.0], [1.0]])
    B2 = np.array([[0.0], [0.3]])
    res = synthesize_polytopic(PolytopicProblem([A1, A2], [B1, B2], [B1, B1], np.eye(2), np.eye(1)))
    assert res.gamma is not None and res.gamma > 0
    assert not np.allclose(res.K[0], res.K[1], rtol=1e-2)  # the weak-input vertex needs its own gain
    for mu in np.linspace(0, 1, 6):
        Acl = mu * A1 + (1 - mu) * A2 + (mu * B1 + (1 - mu) * B2) @ res.gain([mu, 1 - mu])
        assert np.linalg.eigvals(Acl).real.max() < 0


def test_bounding_box_weights_by_hand() -> None:
    # one parameter (mass, 4.4.4): vertex 0 is the lower bound
    np.testing.assert_allclose(bounding_box_weights([23.8], [23.8], [80.0]), [1.0, 0.0])
    np.testing.assert_allclose(bounding_box_weights([51.9], [23.8], [80.0]), [0.5, 0.5])
    np.testing.assert_allclose(bounding_box_weights([100.0], [23.8], [80.0]), [0.0, 1.0])  # clipped
    # two parameters of (226): delta_A in [0.5, 10.5], delta_B in [0.1, 1]; s = (0.25, 1/3)
    lo, hi, theta = [0.5, 0.1], [10.5, 1.0], [3.0, 0.4]
    mu = bounding_box_weights(theta, lo, hi)
    np.testing.assert_allclose(mu, [0.75 * 2 / 3, 0.25 * 2 / 3, 0.75 / 3, 0.25 / 3])
    assert mu.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(mu @ bounding_box_vertices(lo, hi), theta)
    # (226)'s mu_4 = (10.5 - dA)(1 - dB)/9 is our (lower, lower) vertex 0
    assert mu[0] == pytest.approx((10.5 - 3.0) * (1 - 0.4) / 9)


def test_schedule_gain_is_the_weighted_sum() -> None:
    K = np.array([[[1.0, 2.0]], [[3.0, 6.0]]])
    np.testing.assert_allclose(schedule_gain(K, [0.25, 0.75]), [[2.5, 5.0]])
    with pytest.raises(ValueError, match="gains must be"):
        schedule_gain(K, [1.0])


def test_too_small_r_max_for_the_initial_states_says_how_large_it_must_be() -> None:
    # The least certified LQ cost from x0 = (10, 0) is x0^T P_are x0 = 100 sqrt(3), so the
    # ellipsoid x^T P x <= r^2 can hold x0 only for r >= sqrt(100 sqrt 3) = 13.16.
    problem = TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), r_max=1.0, initial_states=[[10.0, 0.0]])
    with pytest.raises(SynthesisError, match=r"needs r_max >= 13\.16 \(given 1\)"):
        synthesize_tracking(problem)
    ok = synthesize_tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), r_max=13.2,
                                             initial_states=[[10.0, 0.0]]))
    assert ok.in_ellipsoid([10.0, 0.0])


@pytest.mark.parametrize("limit", [10.0, 1.0])
def test_polytopic_initial_states_and_cost_weight_match_the_tracking_design(limit: float) -> None:
    # one vertex: (188)-(189) is the tracking LMI (54) itself, so with the same bound, initial
    # states and W0 both must find the same optimum of trace(W0 X^-1) in the original coordinates
    X0 = np.eye(2)
    W0 = np.diag([1.0, 4.0])
    bnd = (command_bound(0, limit, 2, 1),)
    tr = synthesize_tracking(TrackingProblem(A_DI, B_DI, None, np.eye(2), np.eye(1), bounds=bnd, r_max=2.0,
                                             initial_states=X0, cost_weight=W0))
    po = synthesize_polytopic(PolytopicProblem([A_DI], [B_DI], None, np.eye(2), np.eye(1), bounds=bnd, r_max=2.0,
                                               initial_states=X0, cost_weight=W0))
    np.testing.assert_allclose(po.K[0], tr.K, rtol=1e-3)
    P = np.linalg.inv(po.X[0])
    assert np.trace(W0 @ P) == pytest.approx(np.trace(W0 @ tr.P), rel=1e-5)
    assert all(x0 @ P @ x0 <= 4.0 * (1 + 1e-6) for x0 in X0)  # r_max^2 = 4
    if limit == 10.0:  # bound inactive (worst |u| on E is 2.63): the LQR gain [-1, -sqrt3] by hand
        np.testing.assert_allclose(po.K[0], [[-1.0, -SQ3]], rtol=1e-4)
    else:  # active: worst |u| on E equals the limit
        assert po.margins[0].worst_case == pytest.approx(1.0, rel=1e-4)


def test_polytopic_initial_state_outside_every_admissible_ellipsoid_is_infeasible() -> None:
    # any admissible P is >= P_DI (the Riccati solution), so x0 = [0, 100] has
    # x0^T P x0 >= 1e4 sqrt3 > r_max^2 = 4: infeasible only because of the initial state
    base = dict(A_vertices=[A_DI], B_vertices=[B_DI], G_vertices=None, Q=np.eye(2), R=np.eye(1), r_max=2.0)
    assert synthesize_polytopic(PolytopicProblem(**base)).K.shape == (1, 1, 2)
    with pytest.raises(SynthesisError, match="infeasible"):
        synthesize_polytopic(PolytopicProblem(**base, initial_states=np.array([[0.0, 100.0]])))
    # unset options leave the cache payload (and so stored keys) as before they existed
    assert "initial_states" not in PolytopicProblem(**base).cache_payload()
    assert "cost_weight" in PolytopicProblem(**base, cost_weight=np.eye(2)).cache_payload()


def test_polytopic_problem_checks_its_initial_states_and_cost_weight() -> None:
    with pytest.raises(ValueError, match="initial_states must have 2 columns"):
        PolytopicProblem((A_DI,), (B_DI,), None, np.eye(2), np.eye(1), initial_states=np.ones((1, 3)))
    with pytest.raises(SynthesisError, match="cost_weight must be symmetric positive semidefinite"):
        PolytopicProblem((A_DI,), (B_DI,), None, np.eye(2), np.eye(1), cost_weight=[[1.0, 2.0], [0.0, 1.0]])
    p = PolytopicProblem((A_DI,), (B_DI,), None, np.eye(2), np.eye(1), initial_states=[[1.0, 0.0]])
    assert p.initial_states.shape == (1, 2) and not p.initial_states.flags.writeable
