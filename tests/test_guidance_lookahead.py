"""Lookahead distance: constant, and the time-varying law (35)."""

from __future__ import annotations

import math

import pytest

from uvpilot.guidance.lookahead import (
    ConstantLookahead, Lookahead, TimeVaryingLookahead, make_lookahead,
)
from uvpilot.guidance.params import LookaheadParams

# thesis 3.1.4 scenario 2: Delta_max = 6 m, Delta_min = 2 m, K_e1 = 4, K_e2 = 1
THESIS = LookaheadParams(time_varying=True, min_m=2.0, max_m=6.0, k_e1=4.0, k_e2=1.0)


@pytest.mark.parametrize(
    ("eps_m", "eps_dot_mps", "delta_m"),
    [
        # exponent 4 * 0.25 + 1 * 0.04 = 1.04, exp(-1.04) = 0.353454682: 4 * 0.353454682 + 2
        (0.5, 0.2, 3.413818728),
        (-0.5, -0.2, 3.413818728),  # even in both arguments
        # exponent 4 * 0.01 = 0.04, exp(-0.04) = 0.960789439: 4 * 0.960789439 + 2
        (0.1, 0.0, 5.843157756),
        # exponent 1 * 1 = 1, exp(-1) = 0.367879441: 4 * 0.367879441 + 2
        (0.0, 1.0, 3.471517765),
    ],
)
def test_time_varying_lookahead_hand_values(eps_m: float, eps_dot_mps: float, delta_m: float) -> None:
    assert TimeVaryingLookahead(THESIS).step(eps_m, eps_dot_mps) == pytest.approx(delta_m, abs=1e-8)


def test_time_varying_lookahead_limits() -> None:
    law = TimeVaryingLookahead(THESIS)
    assert law.step(0.0, 0.0) == 6.0  # on the path, not moving off it: Delta_max exactly
    # |eps| = 5 m: exponent 100, 4 e^-100 ~ 1.5e-43 above Delta_min
    assert law.step(5.0, 0.0) == pytest.approx(2.0, abs=1e-40)
    assert law.step(0.0, -30.0) == pytest.approx(2.0, abs=1e-40)
    assert law.step(1e200, 0.0) == 2.0  # the exponent overflows to inf: still Delta_min
    values = [law.step(e, 0.0) for e in (0.0, 0.2, 0.4, 0.8, 1.6)]
    assert all(a > b for a, b in zip(values, values[1:]))  # shorter the further off the path
    assert all(2.0 <= v <= 6.0 for v in values)


def test_constant_lookahead_ignores_the_error() -> None:
    law = ConstantLookahead(LookaheadParams(delta_m=4.0))
    assert [law.step(e, d) for e, d in ((0.0, 0.0), (10.0, 3.0), (-2.0, -1.0))] == [4.0, 4.0, 4.0]


@pytest.mark.parametrize(("time_varying", "cls"), [(False, ConstantLookahead), (True, TimeVaryingLookahead)])
def test_make_lookahead_picks_the_law(time_varying: bool, cls: type) -> None:
    law = make_lookahead(LookaheadParams(time_varying=time_varying))
    assert isinstance(law, cls) and isinstance(law, Lookahead)
    law.reset()
    expected = 4.0 if not time_varying else 6.0  # defaults: delta_m = 4, max_m = 6
    assert law.step(0.0, 0.0) == expected


def test_non_finite_input_is_refused() -> None:
    with pytest.raises(ValueError):
        TimeVaryingLookahead(THESIS).step(math.nan, 0.0)
