"""Remaining hover authority from the 4.2 fault estimate (uvpilot/fdd/motor_authority.py).

Numbers: Table 4.1, K_m = 120 N, PWM at most 0.05, so a healthy motor makes 6 N; the weight
is 1.4 x 9.81 = 13.734 N; the faulty hover PWM with 25 % lost in every motor is
0.0286125 / 0.75 = 0.03815, where the lost thrust in PWM units is 0.25 x 0.03815 = 0.00954.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.control.quad_aftc import QuadAdaptiveController, QuadAftcParams, design_quad_aftc
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.fdd.motor_authority import MIN_EVIDENCE_PWM, estimated_effectiveness, hover_authority_lost
from uvpilot.guidance.quad_reference import QuadRoute
from uvpilot.models.quadrotor import BatteryDrain, QuadrotorSim, max_level_thrust_n, to_nav_state
from uvpilot.loading.catalogue import load_airframe
from uvpilot.vehicles.quadrotor.pipeline import QuadGncParams, QuadGncPipeline

P = load_airframe("thesis-4.1")
FAULTY_HOVER = P.hover_pwm / 0.75


def test_max_level_thrust_holds_each_opposite_pair_to_its_weaker_motor():
    assert max_level_thrust_n(P, np.ones(4)) == pytest.approx(24.0)
    assert max_level_thrust_n(P, np.full(4, 0.4)) == pytest.approx(9.6)  # 4.2.3 scenario 1a
    # front, rear, left, right: rear and left at 50 %: 2 x 3 + 2 x 3 (scenario 1b)
    assert max_level_thrust_n(P, [1.0, 0.5, 0.5, 1.0]) == pytest.approx(12.0)
    assert max_level_thrust_n(P, [1.0, 0.7, 1.0, 1.0]) == pytest.approx(2 * 4.2 + 2 * 6.0)
    for bad in ([1.0, 1.0, 1.0], [1.1, 1.0, 1.0, 1.0], [-0.1, 1.0, 1.0, 1.0]):
        with pytest.raises(ValueError):
            max_level_thrust_n(P, bad)


def test_effectiveness_is_one_minus_the_loss_ratio():
    u = np.full(4, FAULTY_HOVER)
    np.testing.assert_allclose(estimated_effectiveness(0.25 * u, u), 0.75)
    # clipped, and no evidence (1) at idle, for NaN, or a negative command
    eff = estimated_effectiveness([0.06, -0.01, 0.01, math.nan], [0.05, 0.03, MIN_EVIDENCE_PWM / 2, 0.03])
    np.testing.assert_allclose(eff, [0.0, 1.0, 1.0, 1.0])
    with pytest.raises(ValueError):
        estimated_effectiveness(np.zeros(3), np.zeros(4))


def test_hover_authority_from_the_estimate():
    u = np.full(4, FAULTY_HOVER)
    assert not hover_authority_lost(P, np.zeros(4), u, 0.1)
    assert not hover_authority_lost(P, 0.25 * u, u, 0.1)  # 18 N > 13.73 N: the case 4.2 flies
    assert hover_authority_lost(P, 0.6 * np.full(4, 0.05), np.full(4, 0.05), 0.1)  # 9.6 N
    assert hover_authority_lost(P, [0.0, 0.025, 0.025, 0.0], np.full(4, 0.05), 0.1)  # rear, left at 50 %: 12 N
    # one motor out (5 % left) is below the 10 % threshold even though 2 x 0.3 + 2 x 6 = 12.6 N ...
    assert hover_authority_lost(P, [0.0, 0.0475, 0.0, 0.0], np.full(4, 0.05), 0.1)
    # ... and at a 1 % threshold it is the thrust test that says so
    assert hover_authority_lost(P, [0.0, 0.0475, 0.0, 0.0], np.full(4, 0.05), 0.01)


@pytest.mark.parametrize("law, has_estimate", [("quad-aftc", True), ("quad-baseline", False)])
def test_the_pipeline_reports_the_per_motor_estimate_of_the_4_2_law(law, has_estimate, quad_synthesis_dir):
    pipe = QuadGncPipeline(QuadGncParams(P, law, cache_dir=quad_synthesis_dir))
    state = np.zeros(12)
    state[2] = 1.0
    pipe.start(QuadRoute.hold(np.array([0.0, 0.0, 1.0])), to_nav_state(state, 0.0))
    out = None
    for k in range(5):
        out = pipe.step(to_nav_state(state, 0.01 * k), 0.01)
    keys = {f"f_hat_{m}" for m in ("front", "rear", "left", "right")}
    assert (keys <= set(out.diag)) == has_estimate
    if has_estimate:
        assert all(abs(out.diag[k]) < 1e-3 for k in keys)  # hovering in trim: no loss


@pytest.mark.slow
def test_the_4_2_estimate_flags_a_battery_drain_below_hover_shortly_after_it_happens(quad_synthesis_dir):
    # effectiveness falls linearly with the voltage, 0.25 per volt (12.5 V -> 1, 11.7 V -> 0.8): 12.5 V at
    # 10 s to 10.5 V at 70 s is 1 -> 0.5. Level hover needs 24 e >= 13.734 N, e >= 0.5722, i.e. V >= 10.789,
    # which the drain crosses at 10 + 60 x 1.711 / 2 = 61.33 s
    design = design_quad_aftc(P, QuadAftcParams(), cache=SynthesisCache(quad_synthesis_dir))
    sim = QuadrotorSim(P, battery=BatteryDrain(start_s=10.0, end_s=70.0, start_v=12.5, end_v=10.5))
    sim.reset()
    ctl = QuadAdaptiveController(design)
    ctl.reset()
    flagged_s = math.inf
    for _ in range(int(70.0 / 0.01)):
        pwm, diag = ctl.step(0.01, sim.measure(), np.array([0.0, 0.0, 1.0, 0.0]))
        sim.step(pwm, 0.01)
        if math.isinf(flagged_s) and hover_authority_lost(P, diag["f_hat"], pwm, 0.1):
            flagged_s = sim.t_s
            break
        if sim.t_s < 55.0:  # while the drain is flyable the estimate says so
            assert not hover_authority_lost(P, diag["f_hat"], pwm, 0.1)
    # measured: flagged at 63.6 s (the estimate lags the drain by about 2.3 s), the vehicle still in the air
    assert 61.33 <= flagged_s < 61.33 + 3.0
    assert not sim.crashed()
