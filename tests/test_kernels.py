"""Single compiled kernels (uvpilot/kernels) against hand-computed values and their Python references.

Each kernel reproduces its reference's floating-point operations in order, so the comparisons
with the reference are exact (==); the hand values check that both compute the thesis's equation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot.control.allocation import allocate as ref_allocate
from uvpilot.control.angles import wrap_pi as ref_wrap_pi
from uvpilot.control.heading import HeadingController
from uvpilot.control.params import ControlParams
from uvpilot.control.speed import SpeedController
from uvpilot.guidance.lookahead import TimeVaryingLookahead
from uvpilot.guidance.los import Alos, Ilos, Los
from uvpilot.guidance.params import AlosParams, GuidanceParams, IlosParams, LookaheadParams, SwitchingParams
from uvpilot.guidance.path import HermitePath, StraightPath
from uvpilot.guidance.switching import along_track_distance as ref_along_track, should_switch as ref_switch
from uvpilot.kernels import control as kc
from uvpilot.kernels import los as klos
from uvpilot.kernels import path as kpath
from uvpilot.kernels import usv_plant as kp
from uvpilot.kernels.lookahead import lookahead, lookahead_params
from uvpilot.kernels.scalar import py_hypot, py_max, py_min, wrap_pi
from uvpilot.kernels.switching import along_track_distance, should_switch, switching_params
from uvpilot.loading.catalogue import load_vessel
from uvpilot.models.actuator import Actuator
from uvpilot.models.faults import FaultSpec
from uvpilot.models.usv import UsvModel

THESIS_ROUTE = np.array([[0.0, 0.0], [40.0, 24.0], [30.0, 90.0], [80.0, 100.0], [80.0, 170.0]])


@pytest.fixture(scope="module")
def vessel():
    return load_vessel("thesis-3.1")


def _random_pairs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (n, 2)) * 10.0 ** rng.uniform(-6.0, 6.0, (n, 1))


def test_hypot_is_cpythons_to_the_bit() -> None:
    assert py_hypot(3.0, 4.0) == 5.0 and py_hypot(-5.0, 12.0) == 13.0  # Pythagorean triples are exact
    assert py_hypot(0.0, -0.0) == 0.0 and py_hypot(math.inf, math.nan) == math.inf
    assert py_hypot(3e-320, 4e-320) == 5e-320  # subnormals: rescaled before squaring
    for x, y in _random_pairs(20000, 1):
        assert py_hypot(x, y) == math.hypot(x, y)


def test_min_max_choose_as_python_does() -> None:
    # equal values: the first argument, which decides the sign of a zero
    assert math.copysign(1.0, py_max(0.0, -0.0)) == 1.0 and math.copysign(1.0, py_min(-0.0, 0.0)) == -1.0
    assert py_max(-1.0, 2.0) == 2.0 and py_min(-1.0, 2.0) == -1.0


@pytest.mark.parametrize("angle", [0.0, math.pi, -math.pi, 1.5 * math.pi, -7.0, 12.5, 1e-17])
def test_wrap_pi_matches_the_reference(angle: float) -> None:
    assert wrap_pi(angle) == ref_wrap_pi(angle)
    assert -math.pi <= wrap_pi(angle) < math.pi


def _packed(cls, pts):
    ref = cls(pts)
    return ref, kpath.pack_path(ref)


def test_straight_projection_and_cross_track_by_hand() -> None:
    ref, p = _packed(StraightPath, np.array([[0.0, 0.0], [10.0, 0.0]]))
    rho = kpath.project(p.kind, p.pts, p.chords, p.lengths, p.coef, 0, 5.0, 3.0, 0.0)
    assert rho == 0.5  # the foot of the perpendicular from (5, 3) on the north-going leg
    # (15): 3 m east of a north-going path is 3 m to starboard
    assert kpath.cross_track(p.kind, p.pts, p.chords, p.coef, 0, 5.0, 3.0, rho) == 3.0
    assert kpath.gamma(p.kind, p.pts, p.chords, p.coef, 0, rho) == 0.0
    assert kpath.project(p.kind, p.pts, p.chords, p.lengths, p.coef, 0, -4.0, 1.0, 0.3) == 0.0  # clamped


def test_a_two_point_hermite_piece_is_its_chord() -> None:
    # end tangents are the chord, so c2 = c3 = 0: the piece is the segment, rho the fraction along it
    ref, p = _packed(HermitePath, np.array([[0.0, 0.0], [10.0, 0.0]]))
    assert np.all(p.coef[0, 4:] == 0.0)
    rho = kpath.project(p.kind, p.pts, p.chords, p.lengths, p.coef, 0, 5.0, 3.0, 0.0)
    assert rho == pytest.approx(0.5, abs=1e-12)
    assert kpath.cross_track(p.kind, p.pts, p.chords, p.coef, 0, 5.0, 3.0, rho) == pytest.approx(3.0, abs=1e-12)
    assert kpath.curvature(p.kind, p.chords, p.coef, 0, rho) == 0.0


@pytest.mark.parametrize("cls", [StraightPath, HermitePath])
def test_path_kernels_equal_the_reference_on_the_thesis_route(cls) -> None:
    ref, p = _packed(cls, THESIS_ROUTE)
    rng = np.random.default_rng(3)
    for _ in range(400):
        k = int(rng.integers(0, ref.n_pieces))
        pos = rng.uniform(-20.0, 190.0, 2)
        hint = float(rng.uniform(-0.2, 1.2))
        rho = ref.project(k, pos, hint)
        assert kpath.project(p.kind, p.pts, p.chords, p.lengths, p.coef, k, pos[0], pos[1], hint) == rho
        assert kpath.cross_track(p.kind, p.pts, p.chords, p.coef, k, pos[0], pos[1], rho) == ref.cross_track(k, pos, rho)
        assert kpath.gamma(p.kind, p.pts, p.chords, p.coef, k, rho) == ref.gamma(k, rho)
        assert kpath.curvature(p.kind, p.chords, p.coef, k, rho) == ref.curvature(k, rho)
        assert kpath.point(p.kind, p.pts, p.chords, p.coef, k, rho) == tuple(ref.point(k, rho))


def test_hermite_projection_falls_back_to_the_coarse_search_as_the_reference_does() -> None:
    # far from a tight bend Newton from a poor hint does not settle; both take the sampled minimum
    ref, p = _packed(HermitePath, np.array([[0.0, 0.0], [10.0, 0.0], [10.0, -10.0], [0.0, 5.0]]))
    hits = 0
    for pos in ([20.0, -30.0], [3.0, -4.0], [-12.0, 8.0], [9.0, 1.0], [30.0, 30.0]):
        for k in range(3):
            for hint in (0.0, 0.5, 1.0):
                pv = np.array(pos)
                expected = ref.project(k, pv, hint)
                hits += ref._newton(k, pv, hint) is None
                assert kpath.project(p.kind, p.pts, p.chords, p.lengths, p.coef, k, pv[0], pv[1], hint) == expected
    assert hits > 0  # the coarse search was exercised


def _law_run(law_code: int, ref, params: GuidanceParams) -> None:
    lp = klos.law_params(params)
    s = klos.law_state()
    klos.law_reset(lp, s)
    d = np.zeros(klos.N_DIAG)
    rng = np.random.default_rng(5)
    for i in range(300):
        eps, speed, delta, gamma = rng.normal(0, 3), rng.uniform(0, 2), rng.uniform(1, 6), rng.uniform(-4, 4)
        if i == 150:
            ref.shift_path(1.25)
            klos.law_shift_path(law_code, s, 1.25)
        psi, diag = ref.step(i * 0.02, 0.02, eps, speed, delta, gamma)
        assert klos.law_step(law_code, lp, s, 0.02, eps, speed, delta, gamma, d) == psi
        assert d[klos.D_PSI_REL] == diag["psi_rel_rad"]
        if law_code == klos.ALOS:
            assert (d[klos.D_BETA_HAT], d[klos.D_EPS_HAT], d[klos.D_OMEGA], d[klos.D_PROJECTED]) == (
                diag["beta_hat_rad"], diag["eps_hat_m"], diag["omega_m"], diag["projection_active"])
        if law_code == klos.ILOS:
            assert d[klos.D_Y_INT] == diag["y_int_s"]


def test_los_by_hand() -> None:
    # (25): eps = Delta puts the line of sight 45 deg to port of the path
    lp, s, d = klos.law_params(GuidanceParams()), klos.law_state(), np.zeros(klos.N_DIAG)
    assert klos.law_step(klos.LOS, lp, s, 0.02, 2.0, 1.0, 2.0, 0.0, d) == pytest.approx(-math.pi / 4, abs=1e-15)


def test_ilos_first_step_by_hand() -> None:
    # y_int' = Delta eps / (Delta^2 + eps^2) = 2 * 2 / 8 = 0.5 /s, one Euler step of 0.1 s
    params = GuidanceParams(law="ilos", ilos=IlosParams(sigma=0.2))
    lp, s, d = klos.law_params(params), klos.law_state(), np.zeros(klos.N_DIAG)
    klos.law_reset(lp, s)
    psi = klos.law_step(klos.ILOS, lp, s, 0.1, 2.0, 1.0, 2.0, 0.0, d)
    assert d[klos.D_Y_INT] == pytest.approx(0.05, abs=1e-15)
    assert psi == pytest.approx(math.atan(-(2.0 + 0.2 * 0.05) / 2.0), abs=1e-15)


def test_alos_first_step_starts_the_observer_on_the_measurement() -> None:
    params = GuidanceParams(alos=AlosParams(k_o=100.0, kappa=2.1))
    lp, s, d = klos.law_params(params), klos.law_state(), np.zeros(klos.N_DIAG)
    klos.law_reset(lp, s)
    psi = klos.law_step(klos.ALOS, lp, s, 0.02, 1.5, 1.5, 3.0, 0.0, d)
    assert d[klos.D_EPS_HAT] == 1.5 and d[klos.D_BETA_HAT] == 0.0  # no spurious estimation error
    assert psi == pytest.approx(math.atan(-0.5), abs=1e-15)  # (34) with beta_hat = 0 (wrap_pi rounds)


@pytest.mark.parametrize("name", ["los", "ilos", "alos"])
def test_laws_equal_the_reference(name: str) -> None:
    params = GuidanceParams(law=name, alos=AlosParams(k_o=100.0, kappa=2.1))
    ref = {"los": Los(params.los), "ilos": Ilos(params.ilos), "alos": Alos(params.alos)}[name]
    _law_run(klos.LAW_CODES[name], ref, params)


def test_time_varying_lookahead_by_hand_and_against_the_reference() -> None:
    params = LookaheadParams(time_varying=True, min_m=2.0, max_m=6.0, k_e1=4.0, k_e2=1.0)
    lp = lookahead_params(params)
    assert lookahead(lp, 0.0, 0.0) == 6.0  # on the path: Delta_max
    assert lookahead(lp, 100.0, 0.0) == 2.0  # far off: Delta_min
    assert lookahead(lp, 0.5, 0.0) == pytest.approx(4.0 * math.exp(-1.0) + 2.0, abs=1e-15)  # (35)
    ref = TimeVaryingLookahead(params)
    for eps, rate in _random_pairs(500, 7):
        assert lookahead(lp, eps, rate) == ref.step(eps, rate)
    assert lookahead(lookahead_params(LookaheadParams(delta_m=4.0)), 3.0, 1.0) == 4.0


def test_switching_by_hand_and_against_the_reference() -> None:
    along = SwitchingParams(kind="along_track", switch_distance_m=2.0)
    wp = lambda *v: np.array(v, dtype=float)  # noqa: E731
    # (37): R_B - R_k = 10 - 8.5 = 1.5 <= 2 switches; 10 - 7 = 3 does not
    assert should_switch(switching_params(along), 8.5, 1.0, 0.0, 0.0, 10.0, 0.0, math.nan)
    assert not should_switch(switching_params(along), 7.0, 0.0, 0.0, 0.0, 10.0, 0.0, math.nan)
    assert should_switch(switching_params(along), 7.0, 0.0, 0.0, 0.0, 10.0, 0.0, 3.5)  # the waypoint's own radius
    assert along_track_distance(3.0, 4.0, 0.0, 0.0, 10.0, 0.0) == pytest.approx(3.0, abs=1e-15)  # (39)
    circle = SwitchingParams(kind="circle", acceptance_radius_m=3.0)
    rng = np.random.default_rng(11)
    for _ in range(500):
        p, a, b = rng.uniform(-20, 20, 2), rng.uniform(-20, 20, 2), rng.uniform(-20, 20, 2)
        radius = None if rng.random() < 0.5 else float(rng.uniform(0.5, 5))
        r = math.nan if radius is None else radius
        for sw in (along, circle):
            assert should_switch(switching_params(sw), *p, *a, *b, r) == ref_switch(sw, p, a, b, radius)
        assert along_track_distance(*p, *a, *b) == ref_along_track(p, a, b)


def test_heading_speed_and_allocation_equal_the_reference(vessel) -> None:
    control = ControlParams()
    cp = kc.control_params(vessel, control)
    s, d = kc.control_state(), np.zeros(kc.N_DIAG)
    kc.control_reset(s)
    heading = HeadingController(control.heading, vessel.m33, vessel.d33, vessel.max_yaw_moment_nm)
    lo, hi = vessel.propulsion.actuator.bounds
    speed = SpeedController(control.speed, vessel.m11, vessel.d11, lo, hi)
    rng = np.random.default_rng(13)
    for _ in range(500):
        psi, r, psi_d, u, u_d = rng.uniform(-4, 4), rng.normal(0, 0.5), rng.uniform(-4, 4), rng.uniform(0, 3), 1.5
        tau_r, hd = heading.step(0.02, psi, r, psi_d)
        tau_u, sd = speed.step(0.02, u, u_d)
        assert kc.heading_step(cp, s, 0.02, psi, r, psi_d, d) == tau_r
        assert d[kc.CD_HEADING_SATURATED] == hd["heading_saturated"] and d[kc.CD_YAW_RATE_CMD] == hd["yaw_rate_cmd_rad_s"]
        assert kc.speed_step(cp, s, 0.02, u, u_d, d) == tau_u and d[kc.CD_SPEED_ERROR] == sd["speed_error_mps"]
        cmd = ref_allocate(vessel, tau_u, tau_r).wire_rounded()
        assert kc.allocate(cp, tau_u, tau_r) == (cmd.steering, cmd.throttle)


def test_allocation_by_hand(vessel) -> None:
    # thesis-3.1: tau_r = 0.07 m * dF, |dF| <= 6 N; thrust in [-3, 8] N
    cp = kc.control_params(vessel, ControlParams())
    steering, throttle = kc.allocate(cp, 4.0, 0.21)
    assert steering == 0.5 and throttle == 0.5  # 0.21 / 0.07 = 3 N of 6; 4 N of 8
    assert kc.allocate(cp, -1.5, -1.0) == (-1.0, -0.5)  # clamped; astern against the 3 N limit


def test_actuator_with_faults_equals_the_reference(vessel) -> None:
    faults = (FaultSpec("rudder", "loe", 0.1, 0.3, 0.4), FaultSpec("rudder", "bias", 0.2, 0.5, 0.5),
              FaultSpec("rudder", "stuck", 0.6, 0.8), FaultSpec("rudder", "outage", 0.9, 1.0))
    params = vessel.steering.actuator
    ref = Actuator(params, faults, name="rudder")
    p, s, f = kp.actuator_params(params), np.zeros(kp.N_ACTUATOR_STATE), kp.fault_table(faults)
    rng = np.random.default_rng(17)
    for i in range(120):
        command = float(rng.uniform(-9, 9))
        out = ref.step(command, i * 0.01, 0.01)
        assert kp.actuator_step(p, s, f, command, i * 0.01, 0.01) == out
        assert (s[kp.AS_POSITION], bool(s[kp.AS_SATURATED])) == (ref.position, ref.saturated)


def test_actuator_lag_by_hand(vessel) -> None:
    # (42) from rest towards 1 N with a = b = 10 /s under the rate limit: 1 - exp(-a t)
    p = kp.actuator_params(vessel.steering.actuator)
    s, f = np.zeros(kp.N_ACTUATOR_STATE), kp.fault_table(())
    assert kp.actuator_step(p, s, f, 1.0, 0.0, 0.01) == pytest.approx(1.0 - math.exp(-0.1), abs=1e-15)
    # a step to 6 N asks 60 N/s > 30 N/s: the ramp (44) holds it to 0.3 N over 0.01 s
    s2 = np.zeros(kp.N_ACTUATOR_STATE)
    assert kp.actuator_step(p, s2, f, 6.0, 0.0, 0.01) == pytest.approx(0.3, abs=1e-15)
    assert s2[kp.AS_RATE_SATURATED] == 1.0


def test_vessel_derivatives_by_hand_and_rk4_against_the_reference(vessel) -> None:
    vp = kp.vessel_params(vessel)
    out = np.zeros(6)
    # heading north at 1 m/s in still water: surge decays at d11/m11, the boat moves north
    kp.derivatives(vp, np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0]), 0.0, 0.0, 0.0, 0.0, 0.0, out)
    assert out[0] == 1.0 and out[1] == 0.0 and out[3] == pytest.approx(-vessel.d11 / vessel.m11, abs=1e-15)
    # drifting with a 0.3 m/s current at rest relative to the water: no hydrodynamic force
    kp.derivatives(vp, np.array([0.0, 0.0, 0.0, 0.3, 0.0, 0.0]), 0.0, 0.0, 0.0, 0.3, 0.0, out)
    assert out[3] == 0.0 and out[4] == 0.0
    model = UsvModel(vessel)
    rng = np.random.default_rng(19)
    work = np.zeros((5, 6))
    for _ in range(200):
        x = np.concatenate([rng.uniform(-50, 50, 2), rng.uniform(-4, 4, 1), rng.uniform(-1, 2, 3)])
        tau = np.array([rng.uniform(-3, 8), 0.0, rng.uniform(-0.4, 0.4)])
        vc = rng.uniform(-0.5, 0.5, 2)
        expected = model.step(x, tau, vc, 0.01)
        mine = x.copy()
        kp.rk4_step(vp, mine, tau[0], tau[1], tau[2], vc[0], vc[1], 0.01, work)
        assert np.array_equal(mine, expected)
