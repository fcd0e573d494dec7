"""NavState.is_finite: every field is checked, and a huge but finite state is finite."""

from __future__ import annotations

import dataclasses
import math

import pytest

from uvpilot.models.signals import NavState

FIELDS = [f.name for f in dataclasses.fields(NavState)]


def _nav(**values: float) -> NavState:
    base = {name: float(i) for i, name in enumerate(FIELDS)}
    base.update(values)
    return NavState(**base)


def test_a_finite_state_is_finite() -> None:
    assert _nav().is_finite()


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_any_field_not_finite_makes_the_state_not_finite(name: str, bad: float) -> None:
    assert not _nav(**{name: bad}).is_finite()


def test_opposite_infinities_are_not_finite() -> None:
    # inf + -inf is NaN in the sum; still not a finite state
    assert not _nav(north_m=math.inf, east_m=-math.inf).is_finite()


def test_finite_values_whose_sum_overflows_are_finite() -> None:
    # 1.7e308 * 3 overflows a double, but each value is finite
    big = 1.7e308
    assert _nav(north_m=big, east_m=big, down_m=big).is_finite()
