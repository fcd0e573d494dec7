"""The heading reference a formation's turn rate becomes for a boat's heading loop."""

from __future__ import annotations

import math

import pytest

from uvpilot.guidance.turn_rate_heading import TurnRateHeading


def test_it_integrates_the_turn_rate_from_the_start_heading() -> None:
    ref = TurnRateHeading()
    ref.reset(0.5)
    outs = [ref.step(0.1, 0.5 + 0.01 * k, 0.1) for k in range(10)]
    # the vehicle keeps up (within the leash): psi_d = 0.5 + 0.1 t, held over each step
    assert outs == pytest.approx([0.5 + 0.01 * k for k in range(10)], abs=1e-12)


def test_the_leash_keeps_the_reference_within_reach_of_a_slow_vehicle() -> None:
    ref = TurnRateHeading(leash_rad=math.radians(30))
    ref.reset(0.0)
    for _ in range(100):
        out = ref.step(0.1, 0.0, 1.0)   # asked for 1 rad/s, the vehicle does not turn at all
    assert out == pytest.approx(math.radians(30), abs=1e-12)
    # wrapping across +-pi: a vehicle at 179 deg asked to turn right gets a reference just past -180
    ref.reset(math.radians(179))
    ref.step(1.0, math.radians(179), math.radians(5))
    assert ref.step(1.0, math.radians(179), 0.0) == pytest.approx(math.radians(-176), abs=1e-12)
    with pytest.raises(ValueError, match="leash_rad"):
        TurnRateHeading(leash_rad=0.0)
