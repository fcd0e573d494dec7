"""Adaptive FTC heading law (157), (160)-(166), (177) on the Nomoto model of Table 3.1."""

import math

import numpy as np
import pytest

from uvpilot.control.adaptive_ftc import (
    AdaptiveFtcController, AdaptiveFtcParams, AftcGains, NormalTrackingLaw, error_lyapunov_matrix, estimation_poles,
)
from uvpilot.control.nomoto import NomotoModel
from uvpilot.errors import SynthesisError
from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimatorParams
from uvpilot.experiments.aftc_scenario import AftcDesign, design_gains

MODEL = NomotoModel.from_inertia_damping(0.403, 0.0564)
U_MAX = 0.42
DT = 0.02


@pytest.fixture(scope="module")
def gains():
    return design_gains(MODEL, U_MAX)


def controller(gains, k_p=30.0, k_d=0.3):
    est = AdaptiveFaultEstimatorParams(k_p=k_p, k_d=k_d, lower=-U_MAX, upper=U_MAX)
    return AdaptiveFtcController(AdaptiveFtcParams(max_moment_nm=U_MAX, estimator=est), MODEL, gains)


def simulate(law, psi_d, fault_nm, t_end_s, psi0=0.0):
    """The exact ZOH Nomoto plant with an additive yaw-moment fault; returns arrays t, psi, tau, f_hat."""
    phi, gam = MODEL.discretize(DT)
    x = np.array([psi0, 0.0])
    out = []
    for k in range(int(round(t_end_s / DT))):
        t = k * DT
        tau, d = law.step(DT, float(x[0]), float(x[1]), psi_d)
        out.append((t, x[0], tau, d.get("f_hat_nm", math.nan), d.get("u_ad_nm", math.nan)))
        x = phi @ x + gam[:, 0] * (tau + fault_nm(t))
    return np.array(out).T


def test_design_is_stable_and_estimation_fast(gains):
    aug = MODEL.augmented()
    assert np.linalg.eigvals(aug.a + aug.b @ gains.k_row[None]).real.max() < 0
    ev_f = np.linalg.eigvals(aug.a + aug.b @ gains.f_row[None])
    assert ev_f.real.max() <= -AftcDesign().f_decay_per_s + 1e-4  # (165) with decay rate 1/s
    # slowest pole of (163)+(166) for a constant fault: 10 % in 2.3/0.5 = 4.6 s at worst
    assert estimation_poles(MODEL, gains, 30.0, 0.3).real.max() < -0.5


def test_derivative_term_speeds_up_estimation(gains):
    # Remark 12: the PD law converges faster than the P law with the same k_P
    slow_p = estimation_poles(MODEL, gains, 30.0, 0.0).real.max()
    slow_pd = estimation_poles(MODEL, gains, 30.0, 0.3).real.max()
    assert slow_pd < slow_p - 0.1


def test_normal_law_is_k_times_x_a():
    law = NormalTrackingLaw(U_MAX, np.array([0.5, -1.0, -0.8]))
    tau, d = law.step(DT, 0.0, 0.05, 0.1)  # x_a = [0, -0.1, 0.05]: u = 0.1 - 0.04 = 0.06
    assert tau == pytest.approx(0.06)
    tau, _ = law.step(DT, 0.0, 0.05, 0.1)  # z = 0.1 * 0.02 -> + 0.5 * 0.002
    assert tau == pytest.approx(0.061)


def test_a_yaw_moment_fault_enters_the_command_with_gain_1(gains):
    # (176): E_0 = B_a for a fault on the yaw moment, so B_a^+ E_0 = 1 (what the compiled law is packed with)
    assert controller(gains).fault_input_gain == pytest.approx(1.0, abs=1e-12)


def test_without_fault_the_adaptive_law_equals_the_normal_law(gains):
    # Remark 13: on the model itself e stays 0, so u_ad = 0 and u = u_bc
    t, psi, tau, f_hat, u_ad = simulate(controller(gains), math.radians(3), lambda t: 0.0, 20.0)
    assert np.max(np.abs(tau)) < U_MAX  # a 3 deg step: K_psi 4.2 N m/rad * 0.052 = 0.22 N m, unsaturated
    assert np.max(np.abs(u_ad)) < 1e-9 and np.max(np.abs(f_hat)) < 1e-9
    normal = simulate(NormalTrackingLaw(U_MAX, gains.k_row), math.radians(3), lambda t: 0.0, 20.0)
    np.testing.assert_allclose(tau, normal[2], atol=1e-9)
    assert psi[-1] == pytest.approx(math.radians(3), abs=1e-3)


def test_step_fault_estimated_within_10_percent_in_10_s(gains):
    fault = lambda t: 0.2 if t >= 5.0 else 0.0  # noqa: E731
    t, psi, tau, f_hat, _ = simulate(controller(gains), 0.0, fault, 30.0)
    after = t >= 15.0
    assert np.all(np.abs(f_hat[after] - 0.2) <= 0.02)
    assert np.max(np.abs(psi[after])) < math.radians(0.5)


def test_saturation_is_kept_and_not_taken_for_a_fault(gains):
    t, psi, tau, f_hat, _ = simulate(controller(gains), math.radians(120), lambda t: 0.0, 40.0)
    assert np.max(np.abs(tau)) <= U_MAX
    assert np.mean(np.abs(tau) == U_MAX) > 0.02  # it did saturate
    assert np.max(np.abs(f_hat)) < 1e-6  # the target model took the saturation deficit
    assert psi[-1] == pytest.approx(math.radians(120), abs=math.radians(1))


def test_nan_input_holds_last_command_and_flags(gains):
    c = controller(gains)
    tau1, _ = c.step(DT, 0.0, 0.0, 0.3)
    tau2, d = c.step(DT, math.nan, 0.0, 0.3)
    assert tau2 == tau1 and d["input_valid"] == 0.0
    ref = controller(gains)
    ref.step(DT, 0.0, 0.0, 0.3)
    # the NaN step left every state alone
    assert c.step(DT, 0.01, 0.02, 0.3)[0] == ref.step(DT, 0.01, 0.02, 0.3)[0]


def test_check_rejects_unstable_gains(gains):
    bad = AftcGains.from_arrays([0.0, 1.0, 0.0], gains.f_row, gains.p_matrix)
    with pytest.raises(SynthesisError, match="Hurwitz"):
        controller(bad)


def test_lyapunov_matrix_solves_the_equation(gains):
    aug = MODEL.augmented()
    a_st = aug.a + aug.b @ gains.f_row[None]
    p = error_lyapunov_matrix(a_st)
    np.testing.assert_allclose(a_st.T @ p + p @ a_st, -np.eye(3), atol=1e-9)
    with pytest.raises(SynthesisError):
        error_lyapunov_matrix(aug.a)  # the open loop has poles at 0
