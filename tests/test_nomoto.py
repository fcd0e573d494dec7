"""Nomoto model (154)-(156) against Table 3.1 numbers and the closed-form first-order response."""

import math

import numpy as np
import pytest

from uvpilot.loading.catalogue import load_vessel
from uvpilot.control.nomoto import NomotoModel

M33, D33 = 0.403, 0.0564  # Table 3.1


def test_from_vessel_gives_k_and_t_of_table_3_1():
    m = NomotoModel.from_vessel(load_vessel("thesis-3.1"))
    assert m.gain_rad_s_per_nm == pytest.approx(1.0 / D33)  # 17.73 rad/s per N m
    assert m.time_constant_s == pytest.approx(M33 / D33)  # 7.145 s
    assert m.m33 == pytest.approx(M33) and m.d33 == pytest.approx(D33)
    np.testing.assert_allclose(m.a, [[0.0, 1.0], [0.0, -D33 / M33]])
    np.testing.assert_allclose(m.b, [[0.0], [1.0 / M33]])


def test_augmented_matrices_of_156():
    aug = NomotoModel.from_inertia_damping(M33, D33).augmented()
    np.testing.assert_allclose(aug.a, [[0, -1, 0], [0, 0, 1], [0, 0, -D33 / M33]])
    np.testing.assert_allclose(aug.b.ravel(), [0, 0, 1 / M33])
    np.testing.assert_allclose(aug.g.ravel(), [1, 0, 0])
    np.testing.assert_allclose(aug.e0, aug.b)  # yaw-moment fault: E = B


@pytest.mark.parametrize("dt_s", [0.02, 1.0, 10.0])
def test_discretisation_matches_closed_form_step_response(dt_s):
    m = NomotoModel.from_inertia_damping(M33, D33)
    phi, gam = m.discretize(dt_s)
    tau, r0, psi0 = 0.1, 0.2, 0.3
    K, T = 1 / D33, M33 / D33
    r_inf = K * tau  # 1.773 rad/s
    r = r_inf + (r0 - r_inf) * math.exp(-dt_s / T)
    psi = psi0 + r_inf * dt_s + (r0 - r_inf) * T * (1 - math.exp(-dt_s / T))
    x = phi @ np.array([psi0, r0]) + gam[:, 0] * tau
    np.testing.assert_allclose(x, [psi, r], rtol=1e-10)


def test_derivatives_are_154():
    m = NomotoModel.from_inertia_damping(M33, D33)
    d = m.derivatives(np.array([1.0, 0.5]), 0.2)
    assert d[0] == pytest.approx(0.5)
    assert d[1] == pytest.approx((0.2 - D33 * 0.5) / M33)


@pytest.mark.parametrize("m33,d33", [(0.0, 1.0), (1.0, -1.0), (math.nan, 1.0), (1.0, math.inf)])
def test_bad_parameters_are_rejected(m33, d33):
    with pytest.raises(ValueError, match="m33 and d33"):
        NomotoModel.from_inertia_damping(m33, d33)


def test_bad_dt_is_rejected():
    with pytest.raises(ValueError, match="dt_s"):
        NomotoModel(1.0, 1.0).discretize(0.0)
