"""EKF retuning of the membership parameters (110)-(112): one update by hand, learning a
known fuzzy system, the ordering/coverage projection and the covariance."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from uvpilot.control.fuzzy_gain import (
    FuzzyGainParams, FuzzyGainScheduler, default_membership, fuzzy_output, fuzzy_output_jacobian,
    normalise_input, split_membership,
)
from uvpilot.fdd.ekf_membership import (
    MembershipEkf, MembershipEkfParams, isotonic, project_membership,
)

ONE = FuzzyGainParams(channels=("vertical",))
SIGMA = 0.01  # target noise, units of T
# indices in (112) of the interior input centres (NS, Z, PS of both inputs) and of the
# output modal points: the parameters a target surface on [-2, 2]^2 pins down
IDENTIFIABLE = [5, 8, 11, 20, 23, 26, 32, 35, 38, 41]


def _true_membership():
    """Interior centres moved by 0.15-0.2, triangles reaching their neighbours; modal
    points of S, M, B moved by 0.05, 0.067, 0.05."""
    th = default_membership()
    e, de, out = split_membership(th)
    e[:, 2] = [-2.0, -0.8, 0.2, 1.15, 2.0]
    de[:, 2] = [-2.0, -1.2, -0.15, 0.85, 2.0]
    for sets in (e, de):
        gaps = np.diff(sets[:, 2])
        sets[1:, 0] = gaps
        sets[:-1, 1] = gaps
    out[:, 2] = [0.0, 0.28, 0.6, 0.95]
    return th


def _rms_against(theta, truth):
    grid = np.linspace(-2.0, 2.0, 41)
    err = [fuzzy_output(theta, a, b) - fuzzy_output(truth, a, b) for a in grid for b in grid]
    return math.sqrt(float(np.mean(np.square(err))))


def _admissible(theta, p):
    for k, part in enumerate(split_membership(theta)):
        lo, hi, c = part[:, 0], part[:, 1], part[:, 2]
        hw = (p.input_half_width_min, p.input_half_width_max) if k < 2 else \
            (p.output_half_width_min, p.output_half_width_max)
        assert np.all(lo >= hw[0]) and np.all(hi >= hw[0]) and np.all(lo <= hw[1]) and np.all(hi <= hw[1])
        assert np.all(np.diff(c) >= 0.0)
        assert np.all(c - lo < c) and np.all(c < c + hi)  # left < centre < right
        if k < 2:
            assert c[0] >= -2.0 and c[-1] <= 2.0
            # coverage: each triangle reaches its neighbours' centres and the ends
            assert c[0] - lo[0] <= -2.0 - hw[0] + 1e-12 and c[-1] + hi[-1] >= 2.0 + hw[0] - 1e-12
            assert np.all(c[:-1] + hi[:-1] >= c[1:] - 1e-12) and np.all(c[1:] - lo[1:] <= c[:-1] + 1e-12)
        else:
            assert c[0] >= 0.0 and c[-1] <= 1.0


def test_one_update_equals_the_kalman_formulas():
    """d = 0.5 at |e| = 0.9, |de| = 0.5 (z = (-0.2, -1.0)), input half-widths 1.2 (slack
    in the constraints, so the projection stays idle).

    mu_e: NS = 1 - 0.8/1.2 = 1/3, Z = 1 - 0.2/1.2 = 5/6; mu_de: NL = Z = 1 - 1/1.2 = 1/6,
    NS = 1. Rules (|de|, |e|): Z from (NS, NS) 1/3 (beats (NL, NS), (NL, Z) at 1/6);
    S from (NS, Z) 5/6; M from (Z, Z) 1/6. Equal areas: T = (5/6 * 1/3 + 1/6 * 2/3) /
    (1/3 + 5/6 + 1/6) = (7/18) / (4/3) = 7/24. Then k = P H^T / (H P H^T + r),
    theta+ = theta + k (d - h); the Joseph form equals P - k H P for this gain; to first
    order the post-fit residual is (d - h) r / (H P H^T + r)."""
    th = default_membership()
    for part in split_membership(th)[:2]:
        part[:, :2] = 1.2
    p = MembershipEkfParams()
    ekf = MembershipEkf(FuzzyGainParams(channels=("vertical",), membership0=tuple(th)), p)
    theta0, P0 = ekf.membership[0], ekf.covariance[0]
    np.testing.assert_array_equal(theta0, th)
    z = (normalise_input(0.9, 2.0), normalise_input(0.5, 2.0))
    assert z == pytest.approx((-0.2, -1.0), abs=1e-15)
    y, H = fuzzy_output_jacobian(theta0, *z)
    assert y == pytest.approx(7.0 / 24.0, abs=1e-15)
    s = H @ P0 @ H + p.measurement_variance
    k = P0 @ H / s
    theta, diag = ekf.step([0.9], [0.5], [0.5])
    assert diag["updated"][0] and not diag["projected"][0]
    assert diag["innovation"][0] == pytest.approx(0.5 - 7.0 / 24.0, abs=1e-15)
    assert diag["innovation_variance"][0] == pytest.approx(s, rel=1e-14)
    np.testing.assert_allclose(theta[0], theta0 + k * (0.5 - y), atol=1e-14)
    P_std = P0 - np.outer(k, H) @ P0 + p.process_variance * np.eye(42)
    np.testing.assert_allclose(ekf.covariance[0], P_std, atol=1e-14)
    linear = (0.5 - y) * p.measurement_variance / s
    post = 0.5 - fuzzy_output(theta[0], *z)
    assert abs(post) < 0.25 * abs(0.5 - y)
    assert post == pytest.approx(linear, abs=0.02 * abs(0.5 - y))


def test_learns_a_known_fuzzy_system():
    """Targets come from a scheduler with known parameters plus N(0, 0.01^2) noise, at
    2000 inputs uniform on [-2, 2]^2; the EKF starts from the default sets.

    Initially the output differs from the truth by 0.0703 RMS on a 41 x 41 grid and the
    identifiable parameters are 0.2 off. Measured with seeds 0-5: final RMS 0.0067-0.0084,
    identifiable parameters within 0.031-0.061, last-500 innovation RMS 1.17-1.33 sigma.
    Asserted with margin: RMS below 0.2 of its start, parameters within 0.1, and the
    innovation RMS between 0.9 sigma (the noise alone, within its 3 % sampling spread
    for 500 samples) and 1.6 sigma."""
    truth = _true_membership()
    ekf = MembershipEkf(ONE)
    start = ekf.membership[0]
    rms0 = _rms_against(start, truth)
    assert rms0 == pytest.approx(0.0703, abs=5e-4)
    assert np.max(np.abs(start - truth)[IDENTIFIABLE]) == pytest.approx(0.2, abs=1e-12)
    rng = np.random.default_rng(0)
    innov = []
    for _ in range(2000):
        e, de = rng.uniform(-2.0, 2.0, 2)
        d = fuzzy_output(truth, normalise_input(e, 2.0), normalise_input(de, 2.0)) + SIGMA * rng.standard_normal()
        theta, diag = ekf.step([e], [de], [d])
        innov.append(diag["innovation"][0])
    assert _rms_against(theta[0], truth) < 0.2 * rms0
    assert np.max(np.abs(theta[0] - truth)[IDENTIFIABLE]) < 0.1
    tail = math.sqrt(float(np.mean(np.square(innov[-500:]))))
    assert 0.9 * SIGMA < tail < 1.6 * SIGMA
    # the learnt parameters drive the scheduler
    sched = FuzzyGainScheduler(ONE)
    sched.set_membership(theta)
    _, d_s = sched.step([0.9], [0.5])
    assert d_s["regulation"][0] == pytest.approx(fuzzy_output(theta[0], -0.2, -1.0), abs=1e-15)


def test_stays_put_when_started_at_the_truth():
    """Targets from the default sets plus N(0, 0.01^2) noise, 1000 steps from the default
    sets: the filter must average the noise rather than chase it. Measured with seeds
    0-5: output RMS 0.0024-0.0034 (a quarter to a third of sigma), identifiable
    parameters within 0.014-0.022. Asserted: RMS < sigma/2, parameters within 0.04."""
    truth = default_membership()
    ekf = MembershipEkf(ONE)
    rng = np.random.default_rng(1)
    for _ in range(1000):
        e, de = rng.uniform(-2.0, 2.0, 2)
        d = fuzzy_output(truth, normalise_input(e, 2.0), normalise_input(de, 2.0)) + SIGMA * rng.standard_normal()
        theta, _ = ekf.step([e], [de], [d])
    assert _rms_against(theta[0], truth) < 0.5 * SIGMA
    assert np.max(np.abs(theta[0] - truth)[IDENTIFIABLE]) < 0.04


def test_constraints_hold_and_covariance_stays_spd_under_hostile_targets():
    # targets far outside [0, 1] push sets to cross and shrink; the projection must act
    p = MembershipEkfParams()
    ekf = MembershipEkf(FuzzyGainParams(), p)
    rng = np.random.default_rng(3)
    projected = 0
    grid = np.linspace(-2.0, 2.0, 9)
    for k in range(300):
        e, de = rng.uniform(-3.0, 3.0, (2, 3))
        theta, diag = ekf.step(e, de, rng.uniform(-2.0, 3.0, 3))
        assert diag["updated"].all()
        projected += int(diag["projected"].sum())
        P = ekf.covariance
        for i in range(3):
            _admissible(theta[i], p)
            np.testing.assert_array_equal(P[i], P[i].T)
            assert np.linalg.eigvalsh(P[i]).min() > 0.0
            if k % 100 == 99:  # coverage: some rule fires at every input
                assert all(math.isfinite(fuzzy_output(theta[i], a, b)) for a in grid for b in grid)
    assert projected > 30


def test_live_state_is_the_membership_and_covariance_themselves():
    ekf = MembershipEkf()
    theta, P = ekf.live_state()
    theta[0, 0] += 0.01
    P[0, 0, 0] = 7.0
    assert ekf.membership[0, 0] == theta[0, 0] and ekf.covariance[0, 0, 0] == 7.0
    ekf.reset()
    assert ekf.live_state()[0] is not theta


def test_non_finite_input_leaves_the_channel_unchanged():
    ekf = MembershipEkf()
    theta0, P0 = ekf.membership, ekf.covariance
    theta, diag = ekf.step([math.nan, 0.3, 0.3], [0.1, 0.2, 0.2], [0.5, math.inf, 0.6])
    assert list(diag["updated"]) == [False, False, True]
    np.testing.assert_array_equal(theta[:2], theta0[:2])
    np.testing.assert_array_equal(ekf.covariance[:2], P0[:2])
    assert not np.array_equal(theta[2], theta0[2])
    ekf.reset()
    np.testing.assert_array_equal(ekf.membership, theta0)
    np.testing.assert_array_equal(ekf.covariance, P0)


@pytest.mark.parametrize("values, fitted", [
    ([3.0, 1.0, 2.0], [2.0, 2.0, 2.0]),
    ([1.0, 3.0, 2.0, 4.0], [1.0, 2.5, 2.5, 4.0]),
    ([0.0, 1.0, 2.0], [0.0, 1.0, 2.0]),
    ([5.0, 4.0, 3.0, 2.0], [3.5, 3.5, 3.5, 3.5]),
])
def test_isotonic_by_hand(values, fitted):
    np.testing.assert_allclose(isotonic(values), fitted, atol=1e-15)


def test_isotonic_is_the_least_squares_ordered_fit():
    rng = np.random.default_rng(11)
    for _ in range(5):
        v = rng.normal(0.0, 1.0, 5)
        cons = [{"type": "ineq", "fun": (lambda x, i=i: x[i + 1] - x[i])} for i in range(4)]
        ref = minimize(lambda x: np.sum((x - v) ** 2), np.sort(v), constraints=cons, method="SLSQP",
                       options={"ftol": 1e-14, "maxiter": 200}).x
        np.testing.assert_allclose(isotonic(v), ref, atol=1e-6)


def test_projection_by_hand():
    th = default_membership()
    e, de, out = split_membership(th)
    e[1, 2], e[2, 2] = 0.4, -0.2       # NS right of Z: pooled to 0.1, 0.1
    e[3, 0] = 0.01                      # PS lower half-width below the gap 1.0 - 0.1
    de[4, 2] = 2.7                      # PL centre outside the universe: 2
    out[2, 1] = 1.7                     # output half-width above 1
    out[0, 2] = -0.1                    # Z modal point below 0
    proj = project_membership(th)
    pe, pde, pout = split_membership(proj)
    np.testing.assert_allclose(pe[:, 2], [-2.0, 0.1, 0.1, 1.0, 2.0], atol=1e-15)
    assert pe[3, 0] == pytest.approx(0.9, abs=1e-15)  # reaches the Z centre at 0.1
    assert pe[1, 1] == pytest.approx(1.0) and pe[2, 0] == pytest.approx(1.0)  # unchanged, already reach
    assert pde[4, 2] == 2.0
    assert pout[2, 1] == 1.0 and pout[0, 2] == 0.0
    _admissible(proj, MembershipEkfParams())
    np.testing.assert_array_equal(project_membership(proj), proj)  # idempotent
    default = default_membership()
    np.testing.assert_array_equal(project_membership(default), default)  # admissible: unchanged


@pytest.mark.parametrize("kwargs", [
    {"measurement_variance": 0.0},
    {"process_variance": -1e-9},
    {"input_half_width_min": 1.0, "input_half_width_max": 0.5},
    {"input_half_width_max": 4.05},
    {"output_half_width_min": 2.0},
    {"input_variance0": math.nan},
])
def test_bad_params_are_rejected(kwargs):
    with pytest.raises(ValueError):
        MembershipEkfParams(**kwargs)
