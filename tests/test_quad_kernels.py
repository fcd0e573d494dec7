"""The quadrotor's kernels, each against hand-computed values and against its reference on the same inputs.

Airframe thesis-4.1 (Table 4.1: m = 1.4 kg, K_m = 120 N per unit PWM, L = 0.25 m, C = 1 m; hover PWM
m g / (4 K_m) = 13.734 / 480 = 0.0286125; PWM rate 0.05 / s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.quad_pwm import limit_pwm
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.guidance.quad_reference import QuadReference, QuadReferenceParams, QuadRoute
from uvpilot.kernels import quad_control as kc
from uvpilot.kernels import quad_loop as kl
from uvpilot.kernels import quad_plant as kq
from uvpilot.kernels import quad_reference as kr
from uvpilot.loading.catalogue import load_airframe
from uvpilot.models.ground_contact import GroundContact
from uvpilot.models.quadrotor import BatteryDrain, derivatives, hover_state, to_nav_state

Q = load_airframe("thesis-4.1")
QP, MIXER = kq.airframe_params(Q)


def _deriv(x: np.ndarray, wrench: np.ndarray, m: float = Q.mass_kg, f=(0.0, 0.0, 0.0)) -> np.ndarray:
    out = np.zeros(12)
    kq.derivatives(QP, x, wrench, m, *f, out)
    return out


def test_model_4_at_hover_and_tilted() -> None:
    mg = Q.mass_kg * Q.gravity_mps2
    assert np.allclose(_deriv(hover_state(1.0, 2.0, 3.0), np.array([mg, 0.0, 0.0, 0.0])), 0.0, atol=1e-15)
    # 1.4 N more lift: z'' = 1.4 / 1.4 = 1 m/s^2
    assert _deriv(hover_state(), np.array([mg + 1.4, 0.0, 0.0, 0.0]))[8] == pytest.approx(1.0, abs=1e-14)
    # theta = 0.1 rad, psi = 0: x'' = sin(theta) u_z / m = 9.81 sin 0.1; a 0.03 N m pitch torque: theta'' = 1 rad/s^2
    x = hover_state()
    x[4] = 0.1
    d = _deriv(x, np.array([mg, 0.03, 0.0, 0.0]))
    assert d[6] == pytest.approx(9.81 * math.sin(0.1), rel=1e-14) and d[10] == pytest.approx(1.0, rel=1e-14)
    # a 2 N force west on top: y'' = 2 / 1.4
    assert _deriv(hover_state(), np.array([mg, 0.0, 0.0, 0.0]), f=(0.0, 2.0, 0.0))[7] == pytest.approx(2.0 / 1.4)


def test_model_4_equals_the_reference_bit_for_bit() -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        x, w = rng.normal(size=12), np.abs(rng.normal(size=4)) * (5.0, 0.1, 0.1, 0.1)
        f, m = rng.normal(size=3), 1.4 + rng.uniform(0, 0.5)
        assert np.array_equal(_deriv(x, w, m, tuple(f)), derivatives(Q, x, w, m, f))


def test_battery_effectiveness_and_payload_mass() -> None:
    """4.4.5: 12.5 V is 100 %, 11.7 V is 80 %, linear between: 12.1 V (half-way through the drain) is 90 %."""
    b = kq.battery_params(BatteryDrain(start_s=0.0, end_s=10.0, start_v=12.5, end_v=11.7))
    assert kq.effectiveness(b, 5.0) == pytest.approx(0.9, abs=1e-12)
    assert kq.effectiveness(b, 10.0) == pytest.approx(0.8, abs=1e-12) and kq.effectiveness(b, 0.0) == 1.0
    assert kq.effectiveness(kq.battery_params(None), 3.0) == 1.0
    payload = np.array([[0.0, 0.2], [5.0, -0.1]])  # 0.2 kg loaded at 0 s, 0.1 kg dropped at 5 s
    assert kq.mass_kg(QP, payload, 1.0) == pytest.approx(1.6) and kq.mass_kg(QP, payload, 5.0) == pytest.approx(1.5)


def _ground(x: np.ndarray, wrench: np.ndarray, contact: bool, f=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    ps = kq.plant_state()
    ps[0:12] = x
    ps[kq.P_CONTACT] = 1.0 if contact else 0.0
    kq.ground_step(QP, ps, wrench, Q.mass_kg, *f, 0.01, np.zeros((kq.N_WORK, 12)))
    return ps[0:12].copy(), ps


def _reference_ground(x: np.ndarray, wrench: np.ndarray, f=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, GroundContact]:
    g = GroundContact(Q.ground, Q.gravity_mps2)
    g.reset(x)
    x1 = g.step(lambda s: derivatives(Q, s, wrench, Q.mass_kg, np.array(f)), x, Q.mass_kg, 0.01)
    return x1, g


def test_ground_holds_a_vehicle_whose_thrust_is_below_its_weight() -> None:
    """Half the weight in thrust on the ground: the ground carries N = m g / 2 = 6.867 N; a 2 N push is below
    mu_s N = 4.8 N, so it sticks (landed)."""
    mg = Q.mass_kg * Q.gravity_mps2
    w = np.array([0.5 * mg, 0.0, 0.0, 0.0])
    x, ps = _ground(hover_state(), w, True, (2.0, 0.0, 0.0))
    assert np.array_equal(x, np.zeros(12)) and ps[kq.P_NORMAL] == pytest.approx(0.5 * mg) and ps[kq.P_LANDED] == 1.0
    # 5 N is above mu_s N: it slides, v = (5 - mu_k N) dt / m
    x, ps = _ground(hover_state(), w, True, (5.0, 0.0, 0.0))
    assert x[6] == pytest.approx((5.0 - 0.5 * 0.5 * mg) * 0.01 / Q.mass_kg) and ps[kq.P_LANDED] == 0.0
    ref, g = _reference_ground(hover_state(), w, (5.0, 0.0, 0.0))
    assert np.array_equal(x, ref) and g.normal_force_n == ps[kq.P_NORMAL]


@pytest.mark.parametrize("speed_mps, crashed", [(0.3, False), (1.0, True)])
def test_a_touchdown_faster_than_the_gears_limit_is_a_crash(speed_mps: float, crashed: bool) -> None:
    """Falling at speed_mps from 1 mm with no thrust: the step ends below the ground; over 0.5 m/s is a crash."""
    x0 = hover_state(0.0, 0.0, 0.001)
    x0[8] = -speed_mps
    x, ps = _ground(x0, np.zeros(4), False)
    ref, g = _reference_ground(x0, np.zeros(4))
    assert np.array_equal(x, ref) and x[2] == 0.0 and x[8] == 0.0
    assert bool(ps[kq.P_CRASHED]) is crashed is g.crashed and ps[kq.P_IMPACT] == g.impact_speed_mps
    # g dt faster at the end of the step, less the drag K_3 |z'| / m dt (at most 0.01 * 1.1 / 1.4 * 0.01 = 8e-5)
    assert speed_mps + 9.81 * 0.01 - 8e-5 < ps[kq.P_IMPACT] < speed_mps + 9.81 * 0.01
    assert bool(ps[kq.P_LANDED]) and bool(ps[kq.P_CONTACT])


def test_pwm_limits() -> None:
    """Rate 0.05 / s over 0.01 s: at most 0.0005 a step; the amplitude to [0, 0.05] first."""
    lp = kc.limit_params(Q)
    prev = np.array([0.03, 0.03, 0.03, 0.03])
    raw = np.array([0.06, 0.0302, 0.02, 0.03])
    out = np.zeros(kc.N_OUT)
    ref = limit_pwm(Q, raw, prev.copy(), 0.01)
    kc.limit_pwm(lp, raw, prev, 0.01, out)
    assert np.allclose(out[0:4], [0.0305, 0.0302, 0.0295, 0.03], atol=1e-15)
    assert list(out[4:8]) == [1.0, 0.0, 0.0, 0.0] and list(out[8:12]) == [1.0, 0.0, 1.0, 0.0]
    assert np.array_equal(out[0:4], ref[0]) and np.array_equal(out[4:8] != 0, ref[1])
    assert np.array_equal(out[8:12] != 0, ref[2]) and np.array_equal(prev, out[0:4])


def test_the_baseline_law_asks_for_the_hover_pwm_in_hover(quad_synthesis_dir) -> None:
    """At hover at the origin with zero integrals and the reference there, (95) is the trim: m g / (4 K_m) each."""
    gain = SynthesisCache(quad_synthesis_dir).tracking(baseline_problem(Q))
    ref = QuadBaseline(Q, gain)
    law = QuadBaseline(Q, gain)
    out, diag = np.zeros(kc.N_OUT), np.zeros(16)
    x, r = hover_state(), np.zeros(4)
    kc.baseline_step(kc.limit_params(Q), law._K, law._C, law._trim, law._integral, law._pwm, x, r, 0.01, out, diag)
    assert np.allclose(out[0:4], 13.734 / 480.0, rtol=1e-14)
    # off the reference: the same numbers as the reference law, step after step
    rng = np.random.default_rng(3)
    for _ in range(50):
        x = hover_state(*rng.normal(size=3) * 0.3)
        r = np.array([0.2, -0.1, 0.5, 0.1])
        pwm, d = ref.step(0.01, x, r)
        kc.baseline_step(kc.limit_params(Q), law._K, law._C, law._trim, law._integral, law._pwm, x, r, 0.01, out, diag)
        assert np.array_equal(pwm, out[0:4]) and np.array_equal(d["integral"], law._integral)
        assert np.array_equal(d["wrench"], diag[0:4]) and np.array_equal(d["rate_saturated"], out[8:12] != 0)


def _carrot(route: QuadRoute, start: np.ndarray, params: QuadReferenceParams):
    ref = QuadReference(params)
    ref.reset(route, start, 0.3)
    arrays = kr.route_arrays(route, ref.points_neu, params)
    cs = kr.carrot_state(0, 0.0, False, 0.0, False, start, start, 0.3)
    return ref, arrays, cs, kr.reference_params(params, None)


def test_the_carrot_leads_by_the_leg_speed_and_waits_for_a_vehicle_off_the_line() -> None:
    """A 10 m leg north at 1 m/s, 0.1 s steps, lookahead 2 m: the carrot moves 0.1 m a step while the vehicle is
    near the line; with the vehicle 3 m east of the line (beyond the lookahead) it does not move."""
    params = QuadReferenceParams(lookahead_m=2.0)
    route = QuadRoute(np.array([[10.0, 0.0, 5.0]]), ("waypoint",), (1.0,), (None,), (0,))
    start = np.array([0.0, 0.0, 5.0])
    ref, arrays, cs, rp = _carrot(route, start, params)
    go = np.zeros(kr.N_GUIDANCE)
    for k, pos in enumerate(([0.0, 0.0, 5.0], [0.05, 0.0, 5.0], [0.1, 3.0, 5.0])):
        x = np.array(pos)
        kr.carrot_step(*arrays, rp, cs, 0.1, x, go)
        qg = ref.step(0.1, x)
        assert np.array_equal(qg.reference_neu, cs[kr.C_CARROT:kr.C_CARROT + 3])
        g = qg.guidance
        assert (g.xtrack_m, g.wp_dist_m, g.lookahead_m, qg.vertical_error_m) == (
            go[kr.G_XTRACK], go[kr.G_WP_DIST], go[kr.G_LEAD], go[kr.G_VERTICAL_ERROR])
    assert cs[kr.C_S] == pytest.approx(0.2, abs=1e-15)  # two steps of 0.1 m, then it waited
    assert go[kr.G_XTRACK] == pytest.approx(3.0)  # 3 m right (east) of a leg flown north


def test_a_landing_counts_its_time_on_the_ground() -> None:
    """A landing point: reached after landed_s = 1 s within 0.03 m of the ground (10 steps of 0.1 s)."""
    params = QuadReferenceParams()
    route = QuadRoute(np.array([[math.nan] * 3]), ("land",), (1.0,), (None,), (0,))
    start = np.array([0.0, 0.0, 0.02])
    ref, arrays, cs, rp = _carrot(route, start, params)
    go = np.zeros(kr.N_GUIDANCE)
    x = np.array([0.0, 0.0, 0.0])
    finished_at = None
    for k in range(30):
        kr.carrot_step(*arrays, rp, cs, 0.1, x, go)
        qg = ref.step(0.1, x)
        assert qg.guidance.finished == bool(go[kr.G_FINISHED])
        if go[kr.G_FINISHED] and finished_at is None:
            finished_at = k
            assert go[kr.G_REACHED] == 0.0 and qg.guidance.reached == (0,)
    # the carrot reaches the target 0.12 m down at 0.5 m/s in its 3rd step (0.05, 0.1, 0.12 m), which counts as the
    # first 0.1 s on the ground; the 10th (1 s) is step 2 + 9
    assert finished_at == 2 + 9


def test_nav_values_are_the_wire_rounded_nav_state() -> None:
    rng = np.random.default_rng(11)
    out = np.zeros(kl.N_NAV)
    for _ in range(100):
        x = rng.normal(size=12) * 10
        t_s = float(rng.integers(0, 100000)) * 0.01
        kl.nav_values(x, t_s, out)
        nav = to_nav_state(x, t_s).wire_rounded()
        assert tuple(out) == (nav.t_s, nav.north_m, nav.east_m, nav.down_m, nav.vn_mps, nav.ve_mps, nav.vd_mps,
                              nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s, nav.pitch_rate_rad_s,
                              nav.yaw_rate_rad_s)


def test_fault_decisions_detect_after_the_hold_and_isolate_the_largest() -> None:
    """Four channels of full scale 0.05 PWM: 0.02 (40 %, above the 25 % detection) on front and 0.03 on left for
    1 s (100 steps of 0.01 s) detects both, and isolates left (the larger); the reference decides the same."""
    from uvpilot.fdd.fault_decision import FaultChannel, FaultDecider
    from uvpilot.kernels import quad_fault_decision as kd

    decider = FaultDecider([FaultChannel(n, 0.0, 0.05) for n in ("FRONT", "REAR", "LEFT", "RIGHT")])
    reference = FaultDecider(decider.channels)
    dp, ds = kd.decider_arrays(decider)
    est = np.array([0.02, 0.0, 0.03, math.nan])
    for k in range(100):
        kd.decide(dp, ds, 0.01, est)
        ref = reference.step(0.01, est.tolist())
        assert ref.detected == tuple(bool(v) for v in ds[0:4]), k
        assert (-1 if ref.isolated is None else ref.isolated) == ds[12], k
        assert ref.detected == ((True, False, True, False) if k == 99 else (False,) * 4), k
    kd.decider_update(decider, ds)
    assert decider.decisions.detected == (True, False, True, False) and decider.decisions.isolated == 2
    assert decider.decisions == reference.decisions


def test_the_adaptive_law_at_rest_and_against_the_reference(quad_synthesis_dir) -> None:
    """At hover on the reference with e = 0 the adaptive law (152) is the hover PWM and f_hat stays 0; off it,
    the compiled step gives the reference's numbers step after step (the state of a 25 % loss on the rear motor
    seen as a sagging, pitching vehicle)."""
    from uvpilot.control.quad_aftc import QuadAdaptiveController, design_quad_aftc
    from uvpilot.vehicles.quadrotor.compiled_control import CompiledQuadAdaptive

    design = design_quad_aftc(Q, cache=SynthesisCache(quad_synthesis_dir))
    ref, law = QuadAdaptiveController(design), CompiledQuadAdaptive(design)
    pwm, d = law.step(0.01, hover_state(), np.zeros(4))
    assert np.allclose(pwm, Q.hover_pwm, rtol=1e-12) and np.array_equal(d["f_hat"], np.zeros(4))
    law.reset()
    x = hover_state(0.0, 0.0, 1.0)
    for k in range(200):
        x[2] -= 1e-4 * k
        x[4] = 0.002 * math.sin(0.1 * k)
        r = np.array([0.0, 0.0, 1.0, 0.0])
        a, da = ref.step(0.01, x, r)
        b, db = law.step(0.01, x, r)
        assert np.array_equal(a, b), k
        assert all(np.array_equal(da[key], db[key]) for key in da), k
    assert np.array_equal(ref.target_model_state, law.target_model_state)
    assert np.array_equal(ref.fault_estimate, law.fault_estimate) and np.any(law.fault_estimate != 0.0)


def test_the_lpv_law_at_rest_asks_for_its_trim(quad_synthesis_dir) -> None:
    """4.4.5 with the 0.2 kg payload and 80 % battery: at hover at the origin, observer and filter at rest there
    and zero integrals, (185) is the scheduled trim m g / (4 eta K_m) = 1.6 x 9.81 / (4 x 0.8 x 120) = 0.040875;
    off it, the compiled step gives the reference's numbers step after step."""
    from uvpilot.control.quad_lpv import QuadLpvController, lpv_problem
    from uvpilot.vehicles.quadrotor.compiled_control import CompiledQuadLpv

    gain = SynthesisCache(quad_synthesis_dir).polytopic(lpv_problem(Q))
    ref, law = QuadLpvController(Q, gain), CompiledQuadLpv(Q, gain)
    for c in (ref, law):
        c.schedule(1.6, 0.8)
        c.reset(pwm=1.6 * 9.81 / (4 * 0.8 * 120.0))
    pwm, _ = law.step(0.01, hover_state(), np.zeros(4))
    assert np.allclose(pwm, 0.040875, rtol=1e-12)
    law.reset(pwm=0.040875)
    ref.reset(pwm=0.040875)
    rng = np.random.default_rng(5)
    for k in range(100):
        y = hover_state(*rng.normal(size=3) * 0.01)
        r = np.array([0.0, 0.0, 1.0, 0.0])
        a, da = ref.step(0.01, y, r)
        b, db = law.step(0.01, y, r)
        assert np.array_equal(a, b) and all(np.array_equal(da[key], db[key]) for key in da), k
    assert np.array_equal(ref.observer.estimate, law.observer.estimate)
