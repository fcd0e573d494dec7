"""The step state the quadrotor's whole-run kernel hands back, in public: the carrot
(:class:`~uvpilot.guidance.quad_reference.CarrotState`), the fault decider
(:class:`~uvpilot.fdd.fault_decision.DeciderState`), the sensor noise's look-ahead (``upcoming`` / ``skip``) and a
fault report's held estimates.

Each restored object must then step exactly as the one its state came from; a field the state left out shows as a
difference, and a control left at its reset shows that there was a state to carry.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.fdd.fault_decision import FaultChannel, FaultDecider
from uvpilot.guidance.quad_reference import QuadReference, QuadReferenceParams, QuadRoute
from uvpilot.models.sensor_noise import SampledGaussianNoise
from uvpilot.vehicles.fault_report import Estimate, FaultReport


def _route() -> QuadRoute:
    # take off, two legs with a 1 s hover at the corner, land
    nan = math.nan
    pts = np.array([[nan, nan, 3.0], [6.0, 0.0, 3.0], [6.0, 4.0, 3.0], [nan, nan, nan]])
    return QuadRoute(pts, ("takeoff", "waypoint", "waypoint", "land"), (1.0,) * 4, (None,) * 4, tuple(range(4)),
                     (0.0, 1.0, 0.0, 0.0))


def _fly(ref: QuadReference, pos: np.ndarray, steps: int) -> list:  # type: ignore[type-arg]
    out = []
    for _ in range(steps):
        q = ref.step(0.1, pos)
        out.append((q.reference_neu.tolist(), q.guidance.target_index, q.guidance.reached, q.guidance.finished))
        pos[:] = pos + 0.8 * (q.reference_neu - pos)  # a vehicle that lags its carrot
    return out


def test_a_carrot_restored_from_anothers_state_flies_on_as_that_one() -> None:
    params = QuadReferenceParams(lookahead_m=2.0, acceptance_radius_m=0.3)
    a, b, control = QuadReference(params), QuadReference(params), QuadReference(params)
    start = np.array([0.0, 0.0, 0.0])
    for r in (a, b, control):
        r.reset(_route(), start, yaw_rad=0.3)
    pos = start.copy()
    _fly(a, pos, 125)  # past the take-off, into the hover at the corner
    st = a.state()
    assert st.target == 1 and st.arrived and 0.0 < st.hover_clock_s < 1.0, st
    b.restore(st)
    pos_b, pos_c = pos.copy(), pos.copy()
    after = _fly(a, pos, 200)
    assert _fly(b, pos_b, 200) == after
    assert _fly(control, pos_c, 200) != after
    assert after[-1][3]  # landed: the whole route flown after the restore
    with pytest.raises(ValueError, match="no route point 7"):
        b.restore(type(st)(**{**st.__dict__, "target": 7}))


def test_a_decider_restored_from_anothers_state_decides_on_as_that_one() -> None:
    chans = [FaultChannel(f"M{i}", 1.0, 1.0) for i in range(3)]
    a, b, control = FaultDecider(chans), FaultDecider(chans), FaultDecider(chans)
    est = lambda k: [1.0 - 0.4 * (k > 20), 1.0 - 0.3 * (k > 60), 1.0 - 0.05 * math.sin(k)]  # noqa: E731
    for k in range(75):  # motor 0 detected (held 1 s), motor 1's condition holding for 0.7 s
        a.step(0.05, est(k))
    st = a.state()
    assert st.detected == (True, False, False) and st.isolated == 0 and st.held_s[1] > 0.5, st
    b.restore(st)
    differed = 0
    for k in range(75, 150):
        da = a.step(0.05, est(k))
        assert b.step(0.05, est(k)) == da and b.state() == a.state(), k
        differed += control.step(0.05, est(k)) != da
    assert da.detected == (True, True, False) and differed >= 10
    with pytest.raises(ValueError, match="2 channels"):
        b.restore(type(st)((True, False), (0.0, 0.0), (0.0, 0.0), None))


def test_the_noise_ahead_is_the_noise_sample_draws_and_skip_moves_past_it() -> None:
    """upcoming(n) is the held draw then the next n draws sample() makes, and leaves the generator where it was;
    skip(k, index, held) is where k calls of sample() at new periods leave it."""
    a, b = SampledGaussianNoise(0.04, 0.1, seed=5, size=3), SampledGaussianNoise(0.04, 0.1, seed=5, size=3)
    for t in (0.0, 0.05, 0.1):
        a.sample(t), b.sample(t)
    rows = a.upcoming(4)
    np.testing.assert_array_equal(rows[0], a.sample(0.15))  # the draw in force, period 1
    drawn = [b.sample(0.2 + 0.1 * k) for k in range(4)]
    np.testing.assert_array_equal(rows[1:], np.array(drawn))
    a.skip(3, b.period_index - 1, rows[3])
    assert (a.period_index, a.sample_period_s) == (4, 0.1)
    np.testing.assert_array_equal(a.sample(0.45), rows[3])  # still period 4: the held draw
    np.testing.assert_array_equal(a.sample(0.5), rows[4])  # period 5: the fourth draw, as b took it
    np.testing.assert_array_equal(a.sample(0.6), b.sample(0.6))  # and on from there as b


def test_a_report_holds_estimates_without_deciding_and_refuses_a_wrong_count() -> None:
    ch = FaultChannel("RUD", 1.0, 1.0)
    report = FaultReport((Estimate("f_hat", "EFF_RUD", ch), Estimate("w_hat", "W_HAT")))
    report.hold_estimates([0.2, 0.5])
    assert report.values() == {"EFF_RUD": 0.2, "W_HAT": 0.5, "DET_RUD": 0.0, "ISO_RUD": 0.0}
    with pytest.raises(ValueError, match="expected 2 estimates"):
        report.hold_estimates([0.2])
