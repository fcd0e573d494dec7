"""The direct adaptive FTC on the fixed-wing (fw-mrac, fw-mrac-classic) and 5.3's single-UAV rudder case."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from uvpilot.cli import main
from uvpilot.control.fixedwing_lqr import FIXEDWING_LAWS, FwLqrServo, make_fixedwing_law
from uvpilot.control.fixedwing_mrac import FwMracServo, critical_gain
from uvpilot.control.mrac_ftc import DirectAdaptiveFtc, lyapunov_value
from uvpilot.experiments.fixedwing_rudder_scenario import LAWS, fly_rudder_case
from uvpilot.loading.catalogue import load_fixedwing_airframe
from uvpilot.models.discretisation import zoh

DT = 0.02


@pytest.fixture(scope="module")
def airframe():
    return load_fixedwing_airframe("thesis-5.3")


def test_the_adaptive_laws_are_registered_beside_the_lqr(airframe) -> None:
    assert tuple(FIXEDWING_LAWS) == ("fw-lqr", "fw-mrac", "fw-mrac-classic")
    mu, classic = make_fixedwing_law("fw-mrac", airframe, DT), make_fixedwing_law("fw-mrac-classic", airframe, DT)
    assert isinstance(mu, FwMracServo) and mu.params.mu_modification
    assert isinstance(classic, FwMracServo) and not classic.params.mu_modification
    # Remark 15 with the sign turned: fw-lqr's u = -K x_a is this law's u = K_s0 x_a
    assert mu.design.K_s0 == pytest.approx(-FwLqrServo(airframe, DT).K, abs=1e-12)
    # the stated rule: dv = 0.1 u_max, v_max = 22.5 deg for the surfaces and 0.9 of the throttle's range;
    # mu = 1 / g - 1 with g midway between g_c and 1
    v_max = np.array(mu.params.u_max) - np.array(mu.params.delta_v)
    assert v_max == pytest.approx(0.9 * airframe.input_limits, rel=1e-12)
    assert np.degrees(v_max[[0, 2, 3]]) == pytest.approx([22.5] * 3)
    g = 1.0 / (1.0 + mu.params.mu)
    assert g == pytest.approx(0.5 * (1.0 + critical_gain(mu.design)), rel=1e-9)


def test_the_critical_gain_is_where_the_loop_loses_stability(airframe) -> None:
    d = make_fixedwing_law("fw-mrac", airframe, DT).design
    g_c = critical_gain(d)
    D = np.eye(4)
    D[2, 2] = g_c * 1.01   # the aileron is the worst input: a little above g_c stable, a little below not
    assert np.linalg.eigvals(d.A_a + d.B_a @ D @ d.K_s0).real.max() < 0
    D[2, 2] = g_c * 0.99
    assert np.linalg.eigvals(d.A_a + d.B_a @ D @ d.K_s0).real.max() > 0


@pytest.mark.parametrize("law", ["fw-mrac", "fw-mrac-classic"])
def test_with_no_fault_and_no_saturation_the_first_command_is_the_lqr_s(airframe, law: str) -> None:
    """The estimates start at K_s0 and the integrals at zero, so u_ad = -K_lqr [0; x~] within v_max."""
    x = np.array([1.5, 0.01, 0.02, -0.01, 0.005, 0.03, -0.02, 0.05, 0.3, 298.0])
    ref = np.array([2.0, 0.32, 300.0])
    u_lqr, _ = FwLqrServo(airframe, DT).step(DT, x, ref)
    u_mrac, diag = make_fixedwing_law(law, airframe, DT).step(DT, x, ref)
    assert np.all(np.abs(u_lqr) < 0.9 * airframe.input_limits) and diag["saturated"] == 0.0  # within v_max
    assert u_mrac == pytest.approx(u_lqr, abs=1e-12)


def _lyapunov_ratio(design, params, dt: float, t_s: float) -> tuple[float, float, float]:
    """The continuous fixed-wing plant, no fault, K_s started 2 % off K_s0: (V(0) - V(T)) / int e^T Q e."""
    A = design.A_a[3:, 3:]
    B = design.B_a[3:, :]
    Ad, Bd = zoh(A, B, dt)
    law = DirectAdaptiveFtc(design, params)
    law.K_s = law.K_s + 0.02 * design.K_s0
    ideal = {"K_s": design.K_s0, "K_ad1": np.zeros((4, 3)), "K_ad2": np.zeros(4), "K_m": np.eye(4)}
    x = np.zeros(10)
    x[0], x[7], x[9] = 1.0, math.radians(5.0), -2.0
    V0 = None
    integral = 0.0
    for _ in range(int(round(t_s / dt))):
        x_a = law.augmented_state(x)
        x_m = law.reference_state if law.reference_state is not None else x_a
        e = x_a - x_m
        V = lyapunov_value(design, params, e, law.gains(), ideal, np.ones(4))
        V0 = V if V0 is None else V0
        integral += float(e @ design.Q @ e) * dt
        u, diag = law.step(dt, x, np.zeros(3))
        assert diag["saturated"] == 0.0
        x = Ad @ x + Bd @ u
    e = law.augmented_state(x) - law.reference_state
    V_T = lyapunov_value(design, params, e, law.gains(), ideal, np.ones(4))
    return (V0 - V_T) / integral, V0, V_T


def test_the_lyapunov_value_falls_by_the_integral_of_e_q_e_on_the_fixed_wing(airframe) -> None:
    """(259) on the fixed-wing's own model, unsaturated: V(0) - V(T) -> int e^T Q e as the step shrinks
    (the law is sampled, its reference model and plant are not: an O(dt) mismatch, halved with dt)."""
    fw = make_fixedwing_law("fw-mrac", airframe, DT)
    ratio_1, V0, VT = _lyapunov_ratio(fw.design, fw.params, 1e-3, 2.0)
    ratio_2, _, _ = _lyapunov_ratio(fw.design, fw.params, 5e-4, 2.0)
    assert VT < V0
    assert abs(1.0 - ratio_2) < 0.6 * abs(1.0 - ratio_1)
    assert abs(1.0 - ratio_2) < 0.1


_SHORT = """vehicle: fixedwing
airframe: thesis-5.3
speed_mps: 139
altitude_m: 300
control: {law: LAW}
waypoints: [[0, 8000], [-8000, 8000]]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 90}
  duration_s: 200
"""


@pytest.mark.parametrize("law", ["fw-mrac", "fw-mrac-classic"])
def test_the_adaptive_laws_fly_a_mission_in_uvpilot_sim(tmp_path, capsys, law: str) -> None:
    path = tmp_path / "short.yaml"
    path.write_text(_SHORT.replace("LAW", law))
    assert main(["sim", str(path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    # 8 km east, a 90 deg turn to the right, 8 km south: 16 km at 139 m/s (115 s) less the corner cut
    assert s["completed"] and not s["crashed"] and s["waypoints_reached"] == 2
    assert 90.0 < s["sim_time_s"] < 120.0
    assert s["bank_max_deg"] < 45.0 and s["altitude_error_max_m"] < 1.0


def test_the_rudder_case_departs_with_every_law_before_adaptation_can_act(airframe) -> None:
    """5.3's single UAV, rudder stuck at -10 deg at 10 s: with fw-lqr's gain the rudder is part of the
    lateral loop's stability (without it A_a + B_a D K_s0 has a pole in the right half plane), the fault
    adds L_dr * (-10 deg) = -54 rad/s^2 of roll acceleration, and the aileron (80 deg/s) cannot hold the
    bank: every law departs within a second, at the same step, before the estimates (T_ad = 8.5 s) move."""
    d = make_fixedwing_law("fw-mrac", airframe, DT).design
    D = np.diag([1.0, 1.0, 1.0, 0.0])   # the rudder out of the loop
    assert np.linalg.eigvals(d.A_a + d.B_a @ D @ d.K_s0).real.max() > 0.5
    A, B = airframe.state_matrices()
    assert B[5, 3] * math.radians(-10.0) == pytest.approx(-53.8, abs=0.1)
    results = {law: fly_rudder_case(law) for law in LAWS}
    for r in results.values():
        assert not r.controlled and "bank" in r.failure
        assert 10.0 < r.end_t_s < 11.0
        assert r.peak_deg["rudder"] == pytest.approx(10.0, abs=1e-6)
        assert r.at_limit_s["aileron"] == 0.0       # the rate limit, not the amplitude limit, binds
    assert len({r.end_t_s for r in results.values()}) == 1


def test_the_scenario_file_reports_the_case_per_law() -> None:
    from uvpilot.experiments.fixedwing_rudder_scenario import StuckSurfaceCase, report_rows
    from uvpilot.errors import MissionError
    from uvpilot.loading.scenarios import load_scenario, parse_scenario

    f = load_scenario("5.3-single-uav")
    assert (f.section, f.controllers) == ("5.3", LAWS)
    assert f.params == StuckSurfaceCase(stuck_deg=-10.0, start_s=10.0)
    rows = report_rows([f])
    assert {r["controller"] for r in rows} == set(LAWS)
    controlled = [r for r in rows if r["metric"] == "stays controlled"]
    assert [r["ours"] for r in controlled] == ["no"] * 3 and all("departed" in r["note"] for r in controlled)
    text = open(f.source, encoding="utf-8").read().replace("stuck_deg: -10.0", "stuck_deg: -40.0")
    with pytest.raises(MissionError, match=r"s\.yaml:\d+: params\.stuck_deg: expected a number >= -25"):
        parse_scenario(text, "s.yaml", base_dir=f.source.rsplit("/", 1)[0])
