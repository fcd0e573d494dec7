"""FaultSet: actuator faults (11) applied in list order, with stuck memory."""

from __future__ import annotations

import math

import pytest

from uvpilot.models.faults import FaultSet, FaultSpec


@pytest.mark.parametrize(
    ("spec", "healthy", "faulty"),
    [
        (FaultSpec("rudder", "loe", 1.0, 2.0, 0.25), 0.4, 0.3),    # (1 - 0.25) * 0.4
        (FaultSpec("rudder", "loe", 1.0, 2.0, 1.0), 0.4, 0.0),     # l_f = 1: total failure
        (FaultSpec("rudder", "loe", 1.0, 2.0, 0.0), 0.4, 0.4),     # l_f = 0: healthy
        (FaultSpec("rudder", "bias", 1.0, 2.0, -0.1), 0.4, 0.3),
        (FaultSpec("rudder", "stuck", 1.0, 2.0, 0.2), 0.4, 0.2),
        (FaultSpec("rudder", "outage", 1.0, 2.0), 0.4, 0.0),
    ],
)
def test_single_fault_before_during_and_after(spec, healthy, faulty):
    faults = FaultSet([spec])
    assert faults.apply(0.999, healthy) == healthy
    assert faults.apply(1.0, healthy) == pytest.approx(faulty, abs=1e-15)  # start is inclusive
    assert faults.apply(1.999, healthy) == pytest.approx(faulty, abs=1e-15)
    assert faults.apply(2.0, healthy) == healthy  # end is exclusive


def test_stuck_without_value_freezes_the_first_value_seen_active():
    faults = FaultSet([FaultSpec("thrust", "stuck", 1.0, 3.0)])
    assert faults.apply(0.5, 4.0) == 4.0
    assert faults.apply(1.0, 5.0) == 5.0
    assert faults.apply(2.0, 7.0) == 5.0
    assert faults.apply(2.9, -1.0) == 5.0
    assert faults.apply(3.0, -1.0) == -1.0
    faults.reset()
    assert faults.apply(1.5, 6.0) == 6.0  # memory cleared


def test_stuck_after_bias_freezes_the_biased_value_and_later_faults_still_act():
    faults = FaultSet([
        FaultSpec("rudder", "bias", 0.0, math.inf, 0.1),
        FaultSpec("rudder", "stuck", 1.0),
        FaultSpec("rudder", "loe", 2.0, math.inf, 0.5),
    ])
    assert faults.apply(0.5, 1.0) == pytest.approx(1.1)
    assert faults.apply(1.0, 2.0) == pytest.approx(2.1)   # frozen at 2.0 + 0.1
    assert faults.apply(1.5, 9.0) == pytest.approx(2.1)
    assert faults.apply(2.5, 9.0) == pytest.approx(1.05)  # 0.5 * 2.1


def test_overlapping_faults_compose_in_list_order():
    a = FaultSpec("rudder", "loe", 0.0, 10.0, 0.5)
    b = FaultSpec("rudder", "bias", 0.0, 10.0, 1.0)
    assert FaultSet([a, b]).apply(1.0, 2.0) == 2.0   # 0.5 * 2 + 1
    assert FaultSet([b, a]).apply(1.0, 2.0) == 1.5   # 0.5 * (2 + 1)


def test_filtering_by_actuator_and_active_listing():
    rudder = FaultSpec("rudder", "outage", 1.0, 2.0)
    thrust = FaultSpec("thrust", "loe", 0.0, 5.0, 0.5)
    faults = FaultSet([rudder, thrust], actuator="thrust")
    assert faults.specs == (thrust,)
    assert faults.apply(1.5, 2.0) == 1.0
    both = FaultSet([rudder, thrust])
    assert both.active(1.5) == (rudder, thrust)
    assert both.active(3.0) == (thrust,)
    assert both.active(6.0) == ()


def test_bad_specs_raise():
    with pytest.raises(TypeError, match=r"specs\[0\]"):
        FaultSet([("rudder", "loe", 0.0)])  # type: ignore[list-item]
    with pytest.raises(ValueError, match="finite"):
        FaultSet([FaultSpec("rudder", "stuck", 0.0, value=math.nan)])
    with pytest.raises(ValueError, match="actuator"):
        FaultSet([], actuator="mast")


def test_fault_added_at_run_time_composes_after_and_keeps_stuck_memory():
    from uvpilot.models.actuator import Actuator
    from uvpilot.models.vessel import ActuatorParams

    act = Actuator(ActuatorParams(limit=10.0, rate_limit=1e6, a_per_s=1e3, b_per_s=1e3, unit="N"),
                   [FaultSpec("rudder", "stuck", start_s=1.0)], name="rudder")
    act.reset()
    for k in range(20):  # command 2 N until the stuck fault freezes it at 2 N
        act.step(2.0, k * 0.1, 0.1)
    assert act.output == pytest.approx(2.0, abs=1e-9)
    act.add_fault(FaultSpec("rudder", "bias", start_s=2.0, value=0.5))
    out = act.step(-5.0, 2.0, 0.1)
    assert out == pytest.approx(2.5, abs=1e-9)  # stuck 2 N kept, then + 0.5 bias
    act.clear_faults()
    out = act.step(-5.0, 2.1, 0.1)
    assert out == pytest.approx(act.position)  # repaired: the healthy position again
    with pytest.raises(ValueError):
        act.add_fault(FaultSpec("thrust", "outage", start_s=0.0))
