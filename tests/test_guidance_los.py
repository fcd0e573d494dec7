"""LOS laws: (25) proportional LOS, integral LOS, adaptive-observer LOS (28), (30), (34).

The closed-loop tests fly the laws on the cross-track error model itself, with the
heading equal to the command (held over each 20 ms step), so that the plant is
exactly the model the thesis derives the laws from:

- model (27): eps' = U sin(psi_d - gamma) + U cos(psi_d - gamma) beta, which is (22);
  with psi_d - gamma = atan(-(eps + alpha) / Delta), (26) turns it into (27) for any alpha;
- model (21): eps' = U sin(psi_d - gamma + beta), the exact kinematics before Assumption 2.

With the heading held the rate is constant over a step, so eps advances exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from uvpilot.guidance.los import LAWS, Alos, GuidanceLaw, Ilos, Los, make_law
from uvpilot.guidance.params import LAW_NAMES, AlosParams, GuidanceParams, IlosParams

U_MPS = 1.5  # thesis 3.1.4 speed
DELTA_M = 4.0  # thesis 3.1.4 constant lookahead
DT_S = 0.02  # 50 Hz
THESIS_ALOS = AlosParams(k_o=100.0, kappa=2.1)


def model_27(rel_rad: float, beta_rad: float) -> float:
    return U_MPS * math.sin(rel_rad) + U_MPS * math.cos(rel_rad) * beta_rad


def model_21(rel_rad: float, beta_rad: float) -> float:
    return U_MPS * math.sin(rel_rad + beta_rad)


def fly(
    law: GuidanceLaw,
    beta_rad: float,
    model: Callable[[float, float], float],
    t_end_s: float = 300.0,
    eps0_m: float = 3.0,
    gamma_rad: float = 0.3,
) -> tuple[float, dict[str, float], np.ndarray]:
    """Close the loop on ``model``; returns final eps, last diag and the beta_hat history."""
    eps = eps0_m
    n = int(round(t_end_s / DT_S))
    beta_hist = np.empty(n)
    diag: dict[str, float] = {}
    for i in range(n):
        psi_d, diag = law.step(i * DT_S, DT_S, eps, U_MPS, DELTA_M, gamma_rad)
        rel = (psi_d - gamma_rad + math.pi) % (2 * math.pi) - math.pi
        eps += DT_S * model(rel, beta_rad)
        beta_hist[i] = diag.get("beta_hat_rad", 0.0)
    return eps, diag, beta_hist


# --- Los ----------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("eps_m", "delta_m", "gamma_deg", "psi_d_deg"),
    [
        (2.0, 4.0, 30.0, 30.0 - math.degrees(math.atan(0.5))),  # 30 - 26.565 = 3.435 deg
        (-4.0, 4.0, 0.0, 45.0),  # port of the path: steer to starboard
        (0.0, 4.0, -60.0, -60.0),  # on the path: the path angle
        (-4.0, 4.0, 170.0, -145.0),  # 215 deg wrapped into [-180, 180)
    ],
)
def test_los_hand_values(eps_m: float, delta_m: float, gamma_deg: float, psi_d_deg: float) -> None:
    psi_d, diag = Los().step(0.0, DT_S, eps_m, U_MPS, delta_m, math.radians(gamma_deg))
    assert math.degrees(psi_d) == pytest.approx(psi_d_deg, abs=1e-12)
    assert diag["psi_rel_rad"] == pytest.approx(math.atan(-eps_m / delta_m), abs=1e-15)


def test_los_steady_offset_on_model_27_is_delta_beta() -> None:
    # (27) with alpha = 0: eps' = U (Delta beta - eps) / Omega = 0 at eps = Delta beta = 0.4 m;
    # it converges at rate ~U / Delta = 0.375 1/s, so after 300 s the transient is gone
    beta = 0.1
    eps, _, _ = fly(Los(), beta, model_27)
    assert eps == pytest.approx(DELTA_M * beta, abs=1e-9)


def test_los_steady_offset_on_the_exact_kinematics_is_delta_tan_beta() -> None:
    # (21): sin(atan(-eps / Delta) + beta) = 0 at eps = Delta tan(beta) = 0.40134 m, which
    # differs from the small-angle Delta beta = 0.4 m by 1.3 mm
    beta = 0.1
    eps, _, _ = fly(Los(), beta, model_21)
    assert eps == pytest.approx(DELTA_M * math.tan(beta), abs=1e-9)
    assert abs(eps - DELTA_M * beta) > 1e-3


# --- Alos -----------------------------------------------------------------------------

def test_alos_one_exact_step_by_hand() -> None:
    # first step starts the observer on the measurement: eps_hat = 0.5, beta_hat = 0
    law = Alos(THESIS_ALOS)
    law.step(0.0, DT_S, 0.5, U_MPS, DELTA_M, 0.0)
    assert law.eps_hat_m == 0.5 and law.beta_hat_rad == 0.0
    psi_d, diag = law.step(DT_S, DT_S, 1.0, U_MPS, DELTA_M, 0.0)
    # alpha = Delta beta_hat = 0; Omega = sqrt(16 + 1) = 4.123105626
    # lam = U / Omega + K_o = 0.363803438 + 100 = 100.363803438
    # eps_inf = K_o eps / lam = 0.996375153 (the beta_hat and alpha terms of (28) cancel)
    # exp(-lam dt) = exp(-2.007276069) = 0.134354148
    # eps_hat = 0.996375153 + (0.5 - 0.996375153) 0.134354148 = 0.929685092
    # int (eps - eps_hat) dt = 0.003624847 * 0.02 + 0.496375153 * 0.865645852 / 100.363803438
    #                        = 0.004353772
    # beta_hat = kappa U Delta / Omega * 0.004353772 = 3.055930 * 0.004353772 = 0.013304906
    assert diag["eps_hat_m"] == pytest.approx(0.929685092, abs=1e-9)
    assert diag["beta_hat_rad"] == pytest.approx(0.013304906, abs=1e-9)
    assert diag["eps_tilde_m"] == pytest.approx(1.0 - 0.929685092, abs=1e-9)
    # (34): psi_d = atan(-1 / 4 - 0.013304906) = -0.257461200 rad
    assert psi_d == pytest.approx(math.atan(-0.25 - 0.013304906), abs=1e-9)


def test_alos_step_matches_a_fine_integration_of_28_and_30() -> None:
    # RK4 with 20000 sub-steps on the held-coefficient ODEs: an independent check of the
    # closed form, from a state with beta_hat != 0 so the alpha terms are exercised
    law = Alos(THESIS_ALOS)
    law.step(0.0, DT_S, -0.8, U_MPS, DELTA_M, 0.0)
    for i in range(30):
        law.step((i + 1) * DT_S, DT_S, -0.8 + 0.05 * i, U_MPS, DELTA_M, 0.0)
    eps_hat0, beta0 = law.eps_hat_m, law.beta_hat_rad
    assert eps_hat0 is not None and abs(beta0) > 1e-3
    eps = 0.9
    alpha = DELTA_M * beta0
    omega = math.hypot(DELTA_M, eps + alpha)
    k_o, kappa = THESIS_ALOS.k_o, THESIS_ALOS.kappa

    def rhs(state: np.ndarray) -> np.ndarray:
        e_hat, b_hat = state
        de = -U_MPS * (e_hat + alpha) / omega + U_MPS * DELTA_M * beta0 / omega + k_o * (eps - e_hat)
        db = kappa * U_MPS * DELTA_M * (eps - e_hat) / omega
        return np.array([de, db])

    x = np.array([eps_hat0, beta0])
    n = 20000
    h = DT_S / n
    for _ in range(n):
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    _, diag = law.step(1.0, DT_S, eps, U_MPS, DELTA_M, 0.0)
    assert diag["eps_hat_m"] == pytest.approx(x[0], abs=1e-11)
    assert diag["beta_hat_rad"] == pytest.approx(x[1], abs=1e-11)


def test_explicit_euler_would_diverge_where_the_exact_step_converges() -> None:
    # K_o = 100 at dt = 0.02: Euler's factor on the observer error is 1 - lam dt < -1
    omega = math.hypot(DELTA_M, 1.0)
    lam = U_MPS / omega + THESIS_ALOS.k_o
    assert abs(1.0 - lam * DT_S) > 1.0
    e_inf = THESIS_ALOS.k_o * 1.0 / lam
    euler = 0.5
    for _ in range(1000):
        euler += DT_S * (-lam * euler + lam * e_inf)
    assert abs(euler - e_inf) > 100.0 * abs(0.5 - e_inf)  # grew by 1.0073^1000 ~ 1400
    law = Alos(THESIS_ALOS)
    law.step(0.0, DT_S, 0.5, U_MPS, DELTA_M, 0.0)
    for i in range(1000):
        law.step((i + 1) * DT_S, DT_S, 1.0, U_MPS, DELTA_M, 0.0)
    assert law.eps_hat_m is not None and abs(law.eps_hat_m) < 1.0 + 1e-12


def test_alos_observer_stays_bounded_under_a_rough_input() -> None:
    # with alpha = Delta beta_hat, (28) is eps_hat' = -lam eps_hat + K_o eps; the exact step is
    # a convex combination of eps_hat and K_o eps / lam, so |eps_hat| <= max |eps| always
    law = Alos(THESIS_ALOS)
    rng = np.random.default_rng(3)
    samples = rng.uniform(-2.0, 2.0, size=5000)
    worst = 0.0
    for i, e in enumerate(samples):
        _, diag = law.step(i * DT_S, DT_S, float(e), U_MPS, DELTA_M, 0.0)
        worst = max(worst, abs(diag["eps_hat_m"]))
        assert THESIS_ALOS.beta_min_rad <= diag["beta_hat_rad"] <= THESIS_ALOS.beta_max_rad
    assert worst <= 2.0


@pytest.mark.parametrize("beta_rad", [0.1, -0.15, 0.05])
def test_alos_estimates_beta_and_removes_the_offset_on_model_27(beta_rad: float) -> None:
    # linearised (eps_tilde, beta_tilde) dynamics: s^2 + (U / Delta + K_o) s + kappa U^2, slow
    # root -kappa U^2 / (U / Delta + K_o) = -0.047 1/s (21 s); 300 s leave e^-14 ~ 1e-6 of it
    law = Alos(THESIS_ALOS)
    eps, diag, beta_hist = fly(law, beta_rad, model_27)
    assert diag["beta_hat_rad"] == pytest.approx(beta_rad, abs=1e-5)
    assert abs(eps) < 1e-5
    assert abs(diag["eps_tilde_m"]) < 1e-6
    # while Los, on the same model, keeps eps_ss = Delta beta
    eps_los, _, _ = fly(Los(), beta_rad, model_27)
    assert eps_los == pytest.approx(DELTA_M * beta_rad, abs=1e-9)
    assert np.all(np.isfinite(beta_hist))


def test_alos_on_the_exact_kinematics_estimates_tan_beta() -> None:
    # on (21) the equilibrium of (34) with eps = 0 needs atan(beta_hat) = beta
    beta = 0.15
    eps, diag, _ = fly(Alos(THESIS_ALOS), beta, model_21)
    assert diag["beta_hat_rad"] == pytest.approx(math.tan(beta), abs=1e-5)
    assert abs(eps) < 1e-5


@pytest.mark.parametrize("beta_rad", [0.5, -0.5])
def test_alos_projection_keeps_beta_hat_in_bounds(beta_rad: float) -> None:
    law = Alos(THESIS_ALOS)
    bound = math.copysign(math.radians(20.0), beta_rad)
    eps, diag, beta_hist = fly(law, beta_rad, model_27)
    assert np.all(beta_hist <= THESIS_ALOS.beta_max_rad)
    assert np.all(beta_hist >= THESIS_ALOS.beta_min_rad)
    assert diag["beta_hat_rad"] == bound  # held on the bound, not beyond
    assert diag["projection_active"] == 1.0
    # with beta_hat stuck at the bound (27) settles at eps = Delta (beta - beta_hat)
    assert eps == pytest.approx(DELTA_M * (beta_rad - bound), abs=1e-6)


def test_alos_reset_and_shift_path() -> None:
    law = Alos(THESIS_ALOS)
    fly(law, 0.1, model_27, t_end_s=20.0)
    eps_hat, beta_hat = law.eps_hat_m, law.beta_hat_rad
    assert eps_hat is not None and beta_hat != 0.0
    law.shift_path(1.5)
    assert law.eps_hat_m == pytest.approx(eps_hat + 1.5, abs=1e-15)
    assert law.beta_hat_rad == beta_hat
    law.reset()
    assert law.eps_hat_m is None and law.beta_hat_rad == 0.0


def test_alos_initial_beta_is_projected_into_bounds() -> None:
    law = Alos(AlosParams(beta_min_rad=0.05, beta_max_rad=0.3))
    assert law.beta_hat_rad == 0.05


# --- Ilos -----------------------------------------------------------------------------

def test_ilos_one_step_by_hand() -> None:
    # y_int' = Delta eps / (Delta^2 + eps^2) = 4 / 17 = 0.235294118; y_int = 0.02 * that
    law = Ilos(IlosParams(sigma=0.2))
    psi_d, diag = law.step(0.0, DT_S, 1.0, U_MPS, DELTA_M, 0.0)
    y = 0.02 * 4.0 / 17.0
    assert diag["y_int_s"] == pytest.approx(y, abs=1e-15)
    assert psi_d == pytest.approx(math.atan(-(1.0 + 0.2 * y) / 4.0), abs=1e-15)


@pytest.mark.parametrize(
    ("model", "offset"),
    [(model_27, lambda b: DELTA_M * b), (model_21, lambda b: DELTA_M * math.tan(b))],
)
def test_ilos_removes_the_steady_offset(model: Callable, offset: Callable) -> None:
    # linearised (Omega ~ Delta): s^2 + (U / Delta) s + U sigma / Delta^2, slow root -0.06 1/s (17 s)
    beta = 0.1
    law = Ilos(IlosParams(sigma=0.2))
    eps, diag, _ = fly(law, beta, model)
    assert abs(eps) < 1e-5
    # the integral carries the offset Los would keep
    assert diag["integral_offset_m"] == pytest.approx(offset(beta), abs=1e-5)
    law.reset()
    assert law.y_int_s == 0.0


# --- registry and inputs ---------------------------------------------------------------

@pytest.mark.parametrize(("name", "cls"), [("los", Los), ("ilos", Ilos), ("alos", Alos)])
def test_make_law_by_name(name: str, cls: type) -> None:
    law = make_law(GuidanceParams(law=name))
    assert isinstance(law, cls) and isinstance(law, GuidanceLaw)


def test_make_law_passes_the_law_parameters() -> None:
    assert make_law(GuidanceParams(law="ilos", ilos=IlosParams(sigma=0.7))).params.sigma == 0.7
    alos = make_law(GuidanceParams(law="alos", alos=AlosParams(k_o=10.0, kappa=1.0)))
    assert (alos.params.k_o, alos.params.kappa) == (10.0, 1.0)
    assert tuple(LAWS) == LAW_NAMES


@pytest.mark.parametrize(
    "args",
    [
        (-0.01, 0.0, U_MPS, DELTA_M, 0.0),  # negative dt
        (DT_S, 0.0, U_MPS, 0.0, 0.0),  # zero lookahead
        (DT_S, 0.0, -1.0, DELTA_M, 0.0),  # negative speed
        (DT_S, math.nan, U_MPS, DELTA_M, 0.0),
    ],
)
@pytest.mark.parametrize("cls", [Los, Ilos, Alos])
def test_bad_inputs_are_refused(cls: type, args: tuple) -> None:
    with pytest.raises(ValueError):
        cls().step(0.0, *args)
