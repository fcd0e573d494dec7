"""The shared PWM limits and step checks of the quadrotor inner laws (uvpilot.control.quad_pwm)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.control.quad_pwm import check_step_args, limit_pwm, start_pwm
from uvpilot.loading.catalogue import load_airframe


@pytest.fixture(scope="module")
def quad():  # type: ignore[no-untyped-def]
    return load_airframe("thesis-4.1")  # PWM in [0, 0.05], at most 0.05 per second


def test_amplitude_then_rate_limit_with_flags(quad) -> None:
    prev = np.full(4, 0.02)
    raw = np.array([0.06, -0.01, 0.0205, 0.019])
    # dt 0.1 s: a step of at most 0.05 * 0.1 = 0.005 around 0.02, i.e. [0.015, 0.025]
    pwm, sat, rate_sat = limit_pwm(quad, raw, prev, 0.1)
    # 0.06 -> 0.05 (amplitude) -> 0.025 (rate); -0.01 -> 0.0 -> 0.015; the others pass untouched
    np.testing.assert_allclose(pwm, [0.025, 0.015, 0.0205, 0.019], rtol=0, atol=1e-15)
    assert sat.tolist() == [True, True, False, False]
    assert rate_sat.tolist() == [True, True, False, False]


def test_rate_limit_alone_is_reported_as_rate(quad) -> None:
    prev = np.zeros(4)
    pwm, sat, rate_sat = limit_pwm(quad, np.full(4, 0.04), prev, 0.2)  # within [0, 0.05]; step <= 0.01
    np.testing.assert_allclose(pwm, np.full(4, 0.01), rtol=0, atol=1e-15)
    assert not sat.any() and rate_sat.all()


def test_start_pwm_broadcasts_and_copies() -> None:
    np.testing.assert_array_equal(start_pwm(0.0245, None), np.full(4, 0.0245))
    np.testing.assert_array_equal(start_pwm(0.0245, 0.01), np.full(4, 0.01))
    given = np.array([0.01, 0.02, 0.03, 0.04])
    out = start_pwm(0.0245, given)
    out[0] = 1.0
    assert given[0] == 0.01  # the caller's array is not the controller's state


@pytest.mark.parametrize("state, reference, dt_s, match", [
    (np.zeros(11), np.zeros(4), 0.01, "state must be"),
    (np.zeros(12), np.zeros(3), 0.01, "reference"),
    (np.zeros(12), np.zeros(4), 0.0, "dt_s"),
    (np.zeros(12), np.zeros(4), math.nan, "dt_s"),
    (np.zeros(12), np.zeros(4), -0.01, "dt_s"),
])
def test_bad_step_arguments_are_refused(state, reference, dt_s, match) -> None:
    with pytest.raises(ValueError, match=match):
        check_step_args(dt_s, state, reference)


def test_good_step_arguments_come_back_as_float_arrays() -> None:
    x, r = check_step_args(0.01, list(range(12)), [1, 2, 3, 4])
    assert x.dtype == float and r.dtype == float and x.shape == (12,) and r.tolist() == [1.0, 2.0, 3.0, 4.0]
