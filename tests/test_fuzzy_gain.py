"""Fuzzy gain scheduling (103)-(109), (113): memberships, Table 4.2, centroid, gain bounds."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from uvpilot.control import fuzzy_gain as fg
from uvpilot.control.fuzzy_gain import (
    FuzzyGainParams, FuzzyGainScheduler, default_membership, defuzzify, fuzzy_output,
    fuzzy_output_jacobian, normalise_input, regulated_gain, rule_activation, split_membership,
    triangle_area, triangle_centroid, triangle_membership,
)
from uvpilot.fdd.ekf_membership import project_membership

# a triangle with centre 0.5, lower half-width 0.2, upper half-width 0.4: vertices 0.3, 0.5, 0.9
TRI = (0.5, 0.2, 0.4)


@pytest.mark.parametrize("z, mu", [
    (0.5, 1.0),     # centre
    (0.4, 0.5),     # 1 + (0.4 - 0.5)/0.2
    (0.3, 0.0),     # left vertex
    (0.8, 0.25),    # 1 - (0.8 - 0.5)/0.4
    (0.9, 0.0),     # right vertex
    (0.95, 0.0),    # outside
    (-1.0, 0.0),
])
def test_triangle_membership_at_hand_points(z, mu):
    assert triangle_membership(z, *TRI) == pytest.approx(mu, abs=1e-15)


def test_triangle_centroid_and_area_equal_the_hand_integral():
    """Left ramp: int_0.3^0.5 y (y - 0.3)/0.2 dy = 5 (0.2^3/3 + 0.3 * 0.2^2/2) = 0.043333;
    right ramp: int_0.5^0.9 y (0.9 - y)/0.4 dy = 2.5 (0.9 * 0.4^2/2 - 0.4^3/3) = 0.126667.
    Moment 0.17, area 0.1 + 0.2 = 0.3, centroid 0.17/0.3 = 0.566667 = 0.5 + (0.4 - 0.2)/3."""
    c, lo, hi = TRI
    assert triangle_area(lo, hi) == pytest.approx(0.3, abs=1e-15)
    assert triangle_centroid(c, lo, hi) == pytest.approx(0.17 / 0.3, abs=1e-15)
    area, _ = quad(lambda y: triangle_membership(y, c, lo, hi), 0.0, 1.2, points=[0.3, 0.5, 0.9])
    moment, _ = quad(lambda y: y * triangle_membership(y, c, lo, hi), 0.0, 1.2, points=[0.3, 0.5, 0.9])
    assert area == pytest.approx(0.3, abs=1e-12)
    assert moment == pytest.approx(0.17, abs=1e-12)


def test_defuzzify_is_the_centroid_of_the_summed_scaled_sets():
    # (108) against the centroid of (107) integrated numerically
    w = np.array([0.2, 0.7, 0.0, 0.4])
    modal, lo, hi = np.array([0.0, 0.3, 0.6, 0.9]), np.array([0.3, 0.1, 0.2, 0.25]), np.array([0.2, 0.5, 0.3, 0.1])
    m = lambda y: float(np.sum(w * triangle_membership(y, modal, lo, hi)))  # noqa: E731
    kinks = sorted(set(np.r_[modal - lo, modal, modal + hi]))
    num, _ = quad(lambda y: y * m(y), -0.5, 1.5, points=kinks, limit=200)
    den, _ = quad(m, -0.5, 1.5, points=kinks, limit=200)
    assert defuzzify(w, modal, lo, hi) == pytest.approx(num / den, abs=1e-10)
    assert math.isnan(defuzzify(np.zeros(4), modal, lo, hi))


def test_rule_table_cells_match_thesis_table_4_2():
    # three cells read off Table 4.2 by hand (row |de|, column |e|)
    row, col = fg.INPUT_LABELS.index, fg.INPUT_LABELS.index
    assert fg.RULE_TABLE[row("NL")][col("PL")] == "M"
    assert fg.RULE_TABLE[row("PS")][col("PS")] == "B"
    assert fg.RULE_TABLE[row("Z")][col("NS")] == "S"
    assert [" ".join(r) for r in fg.RULE_TABLE] == [
        "Z Z Z S M", "Z Z S M M", "Z S M M M", "S S M B B", "M M M B B"]


@pytest.mark.parametrize("i_de", range(5))
@pytest.mark.parametrize("i_e", range(5))
def test_inputs_at_set_centres_give_that_cells_consequent(i_e, i_de):
    # at the centres one rule fires with weight 1, so T is its consequent's centroid
    z = np.linspace(-2.0, 2.0, 5)
    expected = fg.OUTPUT_LABELS.index(fg.RULE_TABLE[i_de][i_e]) / 3.0
    assert fuzzy_output(default_membership(), z[i_e], z[i_de]) == pytest.approx(expected, abs=1e-15)


def test_worked_example_inference_and_defuzzification():
    """|e| = 0.7 m, |de| = 0.3 m/s with error_max = d_error_max = 2, default sets.

    z_e = -2 + 4 * 0.7/2 = -0.6:  mu_NS = 1 - 0.4/1 = 0.6, mu_Z = 1 - 0.6/1 = 0.4.
    z_de = -2 + 4 * 0.3/2 = -1.4: mu_NL = 1 - 0.6/1 = 0.4, mu_NS = 1 - 0.4/1 = 0.6.
    Rules (|de|, |e|): (NL, NS) -> Z min(0.4, 0.6) = 0.4; (NL, Z) -> Z min(0.4, 0.4) = 0.4;
    (NS, NS) -> Z min(0.6, 0.6) = 0.6; (NS, Z) -> S min(0.6, 0.4) = 0.4.
    max: w_Z = 0.6, w_S = 0.4, w_M = w_B = 0.
    Default output sets (half-widths 1/3, symmetric): C_Z = 0, C_S = 1/3, S_Z = S_S = 1/3:
    T = (0.6 * 0 + 0.4 * 1/3) / (0.6 + 0.4) = 2/15 = 0.13333; gain = 1 + T (2 - 1) = 1.13333.
    With S reshaped to gamma = 0.3, beta^- = 0.1, beta^+ = 0.5: C_S = 0.3 + 0.4/3 = 0.43333,
    S_S = 0.3, and T = 0.4 * 0.3 * 0.43333 / (0.6/3 + 0.4 * 0.3) = 0.052 / 0.32 = 0.1625.
    """
    th = default_membership()
    z_e, z_de = normalise_input(0.7, 2.0), normalise_input(-0.3, 2.0)
    assert (z_e, z_de) == pytest.approx((-0.6, -1.4), abs=1e-15)
    e_sets, de_sets, out = split_membership(th)
    mu_e = triangle_membership(z_e, e_sets[:, 2], e_sets[:, 0], e_sets[:, 1])
    mu_de = triangle_membership(z_de, de_sets[:, 2], de_sets[:, 0], de_sets[:, 1])
    np.testing.assert_allclose(mu_e, [0, 0.6, 0.4, 0, 0], atol=1e-15)
    np.testing.assert_allclose(mu_de, [0.4, 0.6, 0, 0, 0], atol=1e-15)
    w, _ = rule_activation(mu_e, mu_de)
    np.testing.assert_allclose(w, [0.6, 0.4, 0.0, 0.0], atol=1e-15)
    gain, diag = FuzzyGainScheduler().step([0.7, 0.0, 0.0], [-0.3, 0.0, 0.0])
    assert diag["regulation"][0] == pytest.approx(2.0 / 15.0, abs=1e-14)
    assert gain[0] == pytest.approx(1.0 + 2.0 / 15.0, abs=1e-14)
    # |e| = |de| = 0 is (NL, NL) -> Z: T = 0, the baseline gain
    assert gain[1] == pytest.approx(1.0, abs=1e-15) and not diag["fallback"].any()
    split_membership(th)[2][1] = [0.1, 0.5, 0.3]
    assert fuzzy_output(th, z_e, z_de) == pytest.approx(0.052 / 0.32, abs=1e-14)


@pytest.mark.parametrize("on_centre", [-2.0, -1.0, 0.0, 1.0, 2.0])
def test_output_nondecreasing_where_one_row_or_column_is_active(on_centre):
    # with one input on a centre only one row (column) of Table 4.2 is active; its
    # consequents are nondecreasing, and so is the centroid of two adjacent ones
    th, zs = default_membership(), np.linspace(-2.0, 2.0, 801)
    along_e = np.array([fuzzy_output(th, z, on_centre) for z in zs])
    along_de = np.array([fuzzy_output(th, on_centre, z) for z in zs])
    assert np.diff(along_e).min() >= -1e-12
    assert np.diff(along_de).min() >= -1e-12


def test_max_min_dip_between_centres_is_bounded():
    """Between centres max-min inference over repeated consequents can dip: with
    mu_NL(de) = 1 - q, mu_NS(de) = q and |e| between NS and Z (mu_Z = b >= 1/2),
    w_Z = min(1 - q, b) grows with b while w_S = q stays, so T = (q/3)/(min(1-q, b) + q)
    falls from (q/3)/(1/2 + q) to q/3. The largest fall, at q = (sqrt 2 - 1)/2, is
    (3 - 2 sqrt 2)/6 = 0.028595 of the output range: bounded, and really there."""
    th, zs = default_membership(), np.linspace(-2.0, 2.0, 401)
    bound = (3.0 - 2.0 * math.sqrt(2.0)) / 6.0
    worst = 0.0
    # lines 0.2 apart include q = 0.2, a fall of (0.2/3)(0.3/0.7) = 0.02857
    for other in np.linspace(-2.0, 2.0, 21):
        for y in (np.array([fuzzy_output(th, z, other) for z in zs]),
                  np.array([fuzzy_output(th, other, z) for z in zs])):
            worst = max(worst, float(np.max(np.maximum.accumulate(y) - y)))
    assert 0.025 < worst <= bound + 1e-12
    q = (math.sqrt(2.0) - 1.0) / 2.0
    z_de = -2.0 + q  # mu_NL = 1 - q, mu_NS = q
    t_half = fuzzy_output(th, -0.5, z_de)  # mu_NS(e) = mu_Z(e) = 1/2
    t_full = fuzzy_output(th, -q, z_de)  # mu_Z(e) = 1 - q, mu_NS(e) = q
    assert t_half - t_full == pytest.approx(bound, abs=1e-12)


def test_output_is_even_in_the_sign_of_error_and_saturates():
    s = FuzzyGainScheduler()
    g_pos, _ = s.step([0.9, 1.3, 0.2], [0.4, -1.1, 1.7])
    g_neg, _ = s.step([-0.9, -1.3, -0.2], [-0.4, 1.1, -1.7])
    np.testing.assert_array_equal(g_pos, g_neg)
    g_sat, _ = s.step([2.0, 5.0, 50.0], [2.0, 3.0, -9.0])
    # beyond error_max = d_error_max = 2 the inputs sit on PL: (PL, PL) -> B, T = 1
    np.testing.assert_allclose(g_sat, [2.0, 2.0, 2.0], atol=1e-15)


def test_gain_stays_within_bounds_for_random_inputs_and_memberships():
    p = FuzzyGainParams(gain_min=(1.0, 0.5, 2.0), gain_max=(2.0, 1.5, 2.0), error_max_m=(2.0, 1.0, 0.5))
    s = FuzzyGainScheduler(p)
    rng = np.random.default_rng(42)
    lo, hi = np.array(p.gain_min), np.array(p.gain_max)
    for k in range(400):
        if k % 50 == 0:
            # admissible but reshaped memberships, as the EKF may leave them
            theta = np.array([project_membership(default_membership() + rng.normal(0.0, 0.4, 42))
                              for _ in range(3)])
            s.set_membership(theta)
        scale = 10.0 ** rng.uniform(-2, 2)
        gain, diag = s.step(scale * rng.standard_normal(3), scale * rng.standard_normal(3))
        assert np.all(gain >= lo - 1e-15) and np.all(gain <= hi + 1e-15)
        assert np.all((diag["regulation"] >= 0) & (diag["regulation"] <= 1))
        assert gain[2] == 2.0  # degenerate interval
        assert not diag["fallback"].any()


def test_regulated_gain_113_on_matrices():
    k = np.array([[-3.0, 0.5], [1.2, -0.1]])
    k_max = 2.0 * k
    # T = 0 is the baseline K (K_min = K: the thesis's K + T dK), T = 1 is K_max
    np.testing.assert_array_equal(regulated_gain(0.0, k, k_max), k)
    np.testing.assert_array_equal(regulated_gain(1.0, k, k_max), k_max)
    np.testing.assert_allclose(regulated_gain(0.25, k, k_max), 1.25 * k, atol=1e-15)
    np.testing.assert_allclose(regulated_gain(7.0, k, k_max), k_max)  # T clipped to [0, 1]
    # per-channel T against one row of gains each
    np.testing.assert_allclose(regulated_gain(np.array([[0.5], [0.0]]), k, k_max), [[-4.5, 0.75], [1.2, -0.1]])


def test_fallbacks_give_the_baseline_gain():
    s = FuzzyGainScheduler()
    gain, diag = s.step([math.nan, 0.5, 1.0], [0.0, math.inf, 0.1])
    assert list(diag["fallback"]) == [True, True, False]
    # z = (0, -1.8): (NL, Z) -> Z at 0.8, (NS, Z) -> S at 0.2, T = (0.2/3)/1 = 1/15
    assert list(gain) == [1.0, 1.0, pytest.approx(1.0 + 1.0 / 15.0, abs=1e-14)]
    # sets shrunk so that z = 0.5 lies in no input set: no rule fires
    th = default_membership()
    for part in split_membership(th)[:2]:
        part[:, :2] = 0.2
    s.set_membership(np.tile(th, (3, 1)))
    gain, diag = s.step([1.25, 1.25, 1.0], [1.0, 1.0, 1.0])  # z_e = 0.5, 0.5, 0
    assert list(diag["fallback"]) == [True, True, False]
    assert list(gain) == [1.0, 1.0, pytest.approx(1.0 + 2.0 / 3.0)]  # (Z, Z) -> M
    s.reset()
    np.testing.assert_array_equal(s.membership, np.tile(default_membership(), (3, 1)))


def _away_from_kinks(theta, z_e, z_de, margin=1e-3):
    e_sets, de_sets, out = split_membership(theta)
    for z, sets in ((z_e, e_sets), (z_de, de_sets)):
        for lo, hi, c in sets:
            if min(abs(z - c), abs(z - c + lo), abs(z - c - hi)) < margin:
                return False
    mu_e = triangle_membership(z_e, e_sets[:, 2], e_sets[:, 0], e_sets[:, 1])
    mu_de = triangle_membership(z_de, de_sets[:, 2], de_sets[:, 0], de_sets[:, 1])
    strength = np.minimum(mu_de[:, None], mu_e[None, :]).ravel()
    levels = np.unique(np.r_[mu_e, mu_de][np.r_[mu_e, mu_de] > 0])
    return bool(np.all(np.diff(levels) > margin)) and strength.max() > margin


def test_jacobian_matches_central_differences():
    rng = np.random.default_rng(7)
    h, checked, moved = 1e-6, 0, np.zeros(42, dtype=bool)
    while checked < 30:
        theta = project_membership(default_membership() + rng.normal(0.0, 0.15, 42))
        z_e, z_de = rng.uniform(-2.0, 2.0, 2)
        if not _away_from_kinks(theta, z_e, z_de):
            continue
        y, jac = fuzzy_output_jacobian(theta, z_e, z_de)
        assert y == fuzzy_output(theta, z_e, z_de)
        num = np.empty(42)
        for i in range(42):
            tp, tm = theta.copy(), theta.copy()
            tp[i] += h
            tm[i] -= h
            num[i] = (fuzzy_output(tp, z_e, z_de) - fuzzy_output(tm, z_e, z_de)) / (2 * h)
        np.testing.assert_allclose(jac, num, atol=1e-6, rtol=0)
        moved |= jac != 0.0
        checked += 1
    # the points exercised the derivatives of both inputs and of every output set
    assert moved[:15].sum() >= 6 and moved[15:30].sum() >= 6 and moved[30:].all()


@pytest.mark.parametrize("kwargs", [
    {"gain_min": 2.0, "gain_max": 1.0},
    {"error_max_m": 0.0},
    {"d_error_max_mps": (1.0, 2.0)},
    {"membership0": tuple(range(41))},
    {"membership0": tuple(np.r_[0.0, default_membership()[1:]])},  # a zero half-width
    {"channels": ()},
])
def test_bad_params_are_rejected(kwargs):
    with pytest.raises(ValueError):
        FuzzyGainParams(**kwargs)


def test_set_membership_checks_shape():
    with pytest.raises(ValueError, match="shape"):
        FuzzyGainScheduler().set_membership(default_membership())


def test_live_membership_is_theta_itself_and_set_membership_replaces_it():
    s = FuzzyGainScheduler()
    live = s.live_membership()
    live[0, 0] -= 0.01
    assert s.membership[0, 0] == live[0, 0]
    s.set_membership(s.membership)
    assert s.live_membership() is not live
