"""The closed-form QP of (80)-(82): each active set by hand with its KKT multipliers, and OSQP's answer."""

import math

import numpy as np
import pytest

from uvpilot.control.exact_qp import solve_slack_qp


def _objective(a, l, mu, nu, c0, c1, F, u):
    s = max(0.0, abs(c0 + c1 * u) - F)
    return a * u * u + l * u + mu * s * s + nu * s


def _one_sided_slopes(a, l, mu, nu, c0, c1, F, u):
    """f'(u-) and f'(u+) of f(u) = a u^2 + l u + mu s(u)^2 + nu s(u), s(u) = max(0, |c0 + c1 u| - F)."""
    def slope(direction):
        y = c0 + c1 * u
        t = abs(y) - F
        if abs(t) <= 1e-12:  # on the breakpoint up to rounding
            t = 0.0
        # d|y|/du in this direction (at y = 0 the side decides the sign)
        sign = math.copysign(1.0, y) if y != 0.0 else math.copysign(1.0, c1 * direction)
        dt = sign * c1
        active = t > 0.0 or (t == 0.0 and dt * direction > 0.0)
        ds = dt if active else 0.0
        return 2.0 * a * u + l + (2.0 * mu * max(t, 0.0) + nu) * ds
    return slope(-1.0), slope(1.0)


def _assert_kkt(args, sol, tol=1e-9):
    """Reduced KKT of the 1-D convex problem on [lo, hi]: 0 in the subdifferential plus the box's normal cone."""
    a, l, mu, nu, c0, c1, F, lo, hi = args
    assert lo <= sol.u <= hi
    assert sol.slack == pytest.approx(max(0.0, abs(c0 + c1 * sol.u) - F), abs=1e-12)
    left, right = _one_sided_slopes(a, l, mu, nu, c0, c1, F, sol.u)
    scale = tol * (1.0 + abs(l) + 2.0 * a * abs(sol.u) + (mu + nu) * abs(c1))
    if sol.u > lo:
        assert left <= scale, (left, right)
    if sol.u < hi:
        assert right >= -scale, (left, right)


def test_interior_point_is_the_stationary_point():
    # a u^2 + l u with a = 1, l = -4: u = 2; |u| = 2 < F = 10, so no slack
    args = (1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 10.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert (sol.u, sol.slack, sol.status) == (2.0, 0.0, "free, yaw rate inside")
    _assert_kkt(args, sol)


def test_upper_and_lower_box_bounds():
    # u = 2 wanted, hi = 1: the bound's multiplier is -(2 a u + l) = 2 >= 0
    args = (1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 10.0, -5.0, 1.0)
    sol = solve_slack_qp(*args)
    assert (sol.u, sol.slack, sol.status) == (1.0, 0.0, "at upper bound, yaw rate inside")
    assert -(2.0 * sol.u - 4.0) == 2.0
    _assert_kkt(args, sol)
    # u = -2 wanted, lo = -1: multiplier 2 a u + l = 2 >= 0
    args = (1.0, 4.0, 2.0, 0.5, 0.0, 1.0, 10.0, -1.0, 5.0)
    sol = solve_slack_qp(*args)
    assert (sol.u, sol.slack, sol.status) == (-1.0, 0.0, "at lower bound, yaw rate inside")
    _assert_kkt(args, sol)


def test_slack_active_above():
    # c0 + c1 u = u against F = 1, mu = 2, nu = 0.5: f' = 2u - 4 + 4(u - 1) + 0.5 = 0 at u = 1.25, s = 0.25
    args = (1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert sol.u == pytest.approx(1.25, abs=1e-15)
    assert sol.slack == pytest.approx(0.25, abs=1e-15)
    assert sol.status == "free, yaw rate slack"
    # multiplier of c0 + c1 u - F <= s: lambda = 2 mu s + nu = 1.5, and 2 a u + l + lambda c1 = 0
    lam = 2.0 * 2.0 * sol.slack + 0.5
    assert lam == pytest.approx(1.5)
    assert 2.0 * sol.u - 4.0 + lam * 1.0 == pytest.approx(0.0, abs=1e-14)
    _assert_kkt(args, sol)


def test_slack_active_below():
    # c1 = 2, F = 1: breakpoints -0.5, 0.5; l = 4 pulls u left; w = mu k^2 = 8:
    # u = (2 w p1 - l + nu k) / (2 (a + w)) = (-8 - 4 + 1) / 18 = -11/18, s = 22/18 - 1 = 2/9
    args = (1.0, 4.0, 2.0, 0.5, 0.0, 2.0, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert sol.u == pytest.approx(-11.0 / 18.0, abs=1e-15)
    assert sol.slack == pytest.approx(2.0 / 9.0, abs=1e-15)
    assert sol.status == "free, yaw rate slack"
    # multiplier of -(c0 + c1 u) - F <= s: lambda = 2 mu s + nu = 25/18; 2 a u + l - lambda c1 = 0
    lam = 2.0 * 2.0 * sol.slack + 0.5
    assert lam == pytest.approx(25.0 / 18.0)
    assert 2.0 * sol.u + 4.0 - lam * 2.0 == pytest.approx(0.0, abs=1e-14)
    _assert_kkt(args, sol)
    # the same with c1 < 0 (the yaw rate falls with the input): mirror image, u = +11/18
    args = (1.0, -4.0, 2.0, 0.5, 0.0, -2.0, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert sol.u == pytest.approx(11.0 / 18.0, abs=1e-15)
    assert sol.slack == pytest.approx(2.0 / 9.0, abs=1e-15)
    _assert_kkt(args, sol)


def test_hard_bound_active_at_the_breakpoint():
    # nu = 3 > the pull at u = 1 (2 a u + l = -2): the slack stays 0 and u sits on |c0 + c1 u| = F,
    # with multiplier lambda = 2 in [0, nu]
    args = (1.0, -4.0, 2.0, 3.0, 0.0, 1.0, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert (sol.u, sol.slack, sol.status) == (1.0, 0.0, "free, yaw rate on bound")
    assert 0.0 <= -(2.0 * sol.u - 4.0) <= 3.0
    _assert_kkt(args, sol)
    # offset c0: the breakpoint moves to (F - c0) / c1 = (1 - 0.4) / 0.5 = 1.2; with k = 0.5 the slack pulls
    # back by nu k = 2 > 1.6 = -(2 a u + l) there (nu = 3 would give 1.5 < 1.6 and a slack)
    args = (1.0, -4.0, 2.0, 4.0, 0.4, 0.5, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert sol.u == pytest.approx(1.2, abs=1e-15) and sol.slack == 0.0 and sol.yaw_code == 1
    _assert_kkt(args, sol)


def test_slack_and_box_together():
    # the slack-active point 1.25 of test_slack_active_above cut by hi = 1.1: s = 0.1
    args = (1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 1.0, -5.0, 1.1)
    sol = solve_slack_qp(*args)
    assert sol.u == 1.1 and sol.slack == pytest.approx(0.1, abs=1e-15)
    assert sol.status == "at upper bound, yaw rate slack"
    _assert_kkt(args, sol)


def test_input_without_effect_on_the_bound():
    # c1 = 0: the slack is |c0| - F = 4 whatever u is, and u is the plain stationary point
    args = (2.0, -4.0, 2.0, 0.5, 5.0, 0.0, 1.0, -5.0, 5.0)
    sol = solve_slack_qp(*args)
    assert (sol.u, sol.slack, sol.status) == (1.0, 4.0, "free, yaw rate slack")
    _assert_kkt(args, sol)
    sol = solve_slack_qp(2.0, -4.0, 2.0, 0.5, 0.5, 0.0, 1.0, -5.0, 5.0)
    assert (sol.u, sol.slack, sol.status) == (1.0, 0.0, "free, yaw rate inside")


def test_degenerate_box():
    sol = solve_slack_qp(1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 1.0, 0.3, 0.3)
    assert (sol.u, sol.slack, sol.status) == (0.3, 0.0, "fixed, yaw rate inside")
    sol = solve_slack_qp(1.0, -4.0, 2.0, 0.5, 0.0, 1.0, 1.0, 1.5, 1.5)
    assert sol.u == 1.5 and sol.slack == 0.5 and sol.status == "fixed, yaw rate slack"


@pytest.mark.parametrize("bad", [
    dict(a=0.0), dict(F=0.0), dict(mu=-1.0), dict(lo=1.0, hi=0.0), dict(c0=math.nan), dict(l=math.inf)])
def test_bad_coefficients(bad):
    args = dict(a=1.0, l=0.0, mu=1.0, nu=1.0, c0=0.0, c1=1.0, F=1.0, lo=-1.0, hi=1.0)
    args.update(bad)
    with pytest.raises(ValueError, match="slack QP"):
        solve_slack_qp(**args)


def _osqp_solve(a, l, mu, nu, c0, c1, F, lo, hi):
    import osqp
    import scipy.sparse as sparse

    solver = osqp.OSQP()
    A = sparse.csc_matrix(np.array([[1.0, 0.0], [0.0, 1.0], [c1, -1.0], [-c1, -1.0]]))
    P = sparse.csc_matrix(np.diag([2.0 * a, 2.0 * mu]))
    solver.setup(P=P, q=np.array([l, nu]), A=A, l=np.array([lo, 0.0, -np.inf, -np.inf]),
                 u=np.array([hi, np.inf, F - c0, F + c0]), verbose=False, polishing=True, eps_abs=1e-8,
                 eps_rel=1e-8, max_iter=20000, adaptive_rho_interval=25)
    # (a fixed rho interval: OSQP's default, timed one, stalls at max_iter on a few large-slack instances)
    res = solver.solve(raise_error=False)
    if "solved" not in str(res.info.status):
        return None
    return float(res.x[0]), float(res.x[1])


def test_equals_osqp_on_random_instances():
    # instances scaled like the 3.2 compensator: a ~ b^2 of the rudder, slack weights up to 1e4, yaw rates ~ 0.3
    rng = np.random.default_rng(20261224)
    worst = 0.0
    compared = 0
    for _ in range(400):
        a = 10.0 ** rng.uniform(-2.0, 1.0)
        l = rng.uniform(-2.0, 2.0) * a
        mu = 10.0 ** rng.uniform(0.0, 4.0)
        nu = mu if rng.random() < 0.5 else 10.0 ** rng.uniform(-2.0, 4.0)
        c0 = rng.uniform(-0.6, 0.6)
        c1 = 0.0 if rng.random() < 0.05 else rng.uniform(-1.0, 1.0)
        F = rng.uniform(0.05, 0.4)
        lo = rng.uniform(-1.5, 0.5)
        hi = lo if rng.random() < 0.05 else lo + rng.uniform(0.0, 2.0)
        args = (a, l, mu, nu, c0, c1, F, lo, hi)
        sol = solve_slack_qp(*args)
        _assert_kkt(args, sol)
        if lo == hi:  # OSQP stalls on the equality row; the answer is u = lo and its slack
            assert sol.u == lo and sol.slack == max(0.0, abs(c0 + c1 * lo) - F)
            continue
        ref = _osqp_solve(*args)
        if ref is None:  # OSQP stopped at max_iter (ADMM stalls on a few badly scaled large-slack cases)
            continue
        compared += 1
        u_ref, s_ref = ref
        assert sol.u == pytest.approx(u_ref, abs=1e-6), args
        assert sol.slack == pytest.approx(s_ref, abs=1e-6), args
        # never worse than OSQP's point, which may sit a hair outside the box
        u_clip = min(max(u_ref, lo), hi)
        assert _objective(a, l, mu, nu, c0, c1, F, sol.u) <= _objective(a, l, mu, nu, c0, c1, F, u_clip) + 1e-12
        worst = max(worst, abs(sol.u - u_ref))
    assert worst < 1e-6
    assert compared >= 360  # of the ~380 with lo < hi
