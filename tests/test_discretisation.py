"""Zero-order hold and sampled noise against hand-computed closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.models.discretisation import first_order_zoh, zoh, zoh_noise


@pytest.mark.parametrize("a, b, dt", [(-2.0, 3.0, 0.1), (0.5, -1.0, 0.3), (-40.0, 1.0, 0.01)])
def test_scalar_first_order(a, b, dt):
    # Ad = e^{a dt}, Bd = (e^{a dt} - 1) b / a
    Ad, Bd = zoh([[a]], [[b]], dt)
    assert Ad[0, 0] == pytest.approx(math.exp(a * dt), rel=1e-14)
    assert Bd[0, 0] == pytest.approx(math.expm1(a * dt) * b / a, rel=1e-13)


def test_pure_integrator_a_zero():
    # a = 0: Ad = 1, Bd = b dt (the limit of (e^{a dt} - 1) b / a)
    Ad, Bd = zoh([[0.0]], [[2.5]], 0.2)
    assert Ad[0, 0] == 1.0
    assert Bd[0, 0] == pytest.approx(0.5, rel=1e-15)


@pytest.mark.parametrize("dt", [0.01, 0.5, 2.0])
def test_double_integrator(dt):
    # x'' = u: Ad = [[1, dt], [0, 1]], Bd = [[dt^2/2], [dt]]
    Ad, Bd = zoh([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], dt)
    np.testing.assert_allclose(Ad, [[1.0, dt], [0.0, 1.0]], rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(Bd, [[dt ** 2 / 2], [dt]], rtol=1e-14, atol=1e-15)


def test_identity_input_gives_the_input_integral():
    # B = I: Bd = int_0^dt e^{A s} ds = A^-1 (e^{A dt} - I) for invertible A
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    Ad, G = zoh(A, np.eye(2), 0.4)
    np.testing.assert_allclose(G, np.linalg.solve(A, Ad - np.eye(2)), rtol=1e-12)


def test_one_dimensional_input_is_a_column():
    Ad, Bd = zoh([[0.0, 1.0], [0.0, 0.0]], [0.0, 1.0], 1.0)
    assert Bd.shape == (2, 1)
    np.testing.assert_allclose(Bd[:, 0], [0.5, 1.0], rtol=1e-14)


def test_sampled_noise_of_a_scalar_ou_process():
    # x' = a x + w, E[w w] = q: Qd = q (e^{2 a dt} - 1) / (2 a)
    a, q, dt = -0.7, 2.0, 0.3
    Ad, Qd = zoh_noise([[a]], [[q]], dt)
    assert Ad[0, 0] == pytest.approx(math.exp(a * dt), rel=1e-14)
    assert Qd[0, 0] == pytest.approx(q * math.expm1(2 * a * dt) / (2 * a), rel=1e-12)


def test_sampled_noise_of_a_random_walk_in_velocity():
    # x = [p, v], v' = w: Qd = q [[dt^3/3, dt^2/2], [dt^2/2, dt]]
    q, dt = 1.5, 0.2
    _, Qd = zoh_noise([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, q]], dt)
    np.testing.assert_allclose(Qd, q * np.array([[dt ** 3 / 3, dt ** 2 / 2], [dt ** 2 / 2, dt]]), rtol=1e-12)


def test_first_order_filter_matches_the_matrix_form():
    a, b = first_order_zoh(4.0, 0.05)
    Ad, Bd = zoh([[-4.0]], [[1.0]], 0.05)
    assert a == pytest.approx(Ad[0, 0], rel=1e-14)
    assert b == pytest.approx(Bd[0, 0], rel=1e-13)


@pytest.mark.parametrize("call", [
    lambda: zoh([[1.0]], [[1.0]], 0.0),
    lambda: zoh([[1.0]], [[1.0]], math.nan),
    lambda: zoh([[1.0, 0.0]], [[1.0]], 0.1),
    lambda: zoh(np.eye(2), [[1.0]], 0.1),
    lambda: zoh_noise(np.eye(2), [[1.0]], 0.1),
    lambda: first_order_zoh(0.0, 0.1),
    lambda: first_order_zoh(1.0, -0.1),
])
def test_bad_arguments_are_named(call):
    with pytest.raises(ValueError):
        call()
