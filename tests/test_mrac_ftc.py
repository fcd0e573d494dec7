"""Direct adaptive FTC with mu-modification (Theorem 12): the Lyapunov function on sampled trajectories.

A plant with one redundant actuator (any two of its three input columns span the state), so
the matching conditions (252') hold exactly when one actuator sticks and the ideal gains are
known by hand: V of (257) must then fall exactly as fast as -e^T Q e (259), saturated or not,
with the mu-modification; without it (the classic direct adaptive FTC) the control deficiency
of a saturated actuator makes V grow.
"""

from __future__ import annotations

import numpy as np
import pytest

from uvpilot.control.mrac_ftc import DirectAdaptiveFtc, MracDesign, MracParams, lyapunov_value, mu_modified
from uvpilot.models.discretisation import zoh

A = np.array([[-1.0, 1.0], [0.0, -2.0]])
B = np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]])
C = np.array([[1.0, 0.0]])
STUCK_AT = 0.3
LAMBDA = np.array([1.0, 1.0, 0.0])          # actuator 3 stuck from t = 0


def _design() -> MracDesign:
    return MracDesign.build(A, B, C, np.eye(3), np.eye(3))


def _ideal(design: MracDesign) -> dict[str, np.ndarray]:
    """(252') by hand: columns 1, 2 of B are I, so their rows of K_s* are B K_s0 and K_ad2* = -b_3 u_bar."""
    K_s = design.K_s0.copy()
    K_s[:2, :] = B @ design.K_s0
    K_ad2 = np.zeros(3)
    K_ad2[:2] = -B[:, 2] * STUCK_AT
    return {"K_s": K_s, "K_ad1": np.zeros((3, 1)), "K_ad2": K_ad2, "K_m": np.diag(LAMBDA)}


def _fly(params: MracParams, r: float, t_s: float = 20.0, dt: float = 1e-3):
    design = _design()
    law = DirectAdaptiveFtc(design, params)
    Ad, Bd = zoh(A, B, dt)
    x = np.zeros(2)
    ideal = _ideal(design)
    Vs, decrements, sat = [], [], 0
    extra = []   # 2 e^T P B_a Lambda du dt: what the deficiency adds to V' when nothing absorbs it
    for _ in range(int(round(t_s / dt))):
        x_a = law.augmented_state(x)
        x_m = law.reference_state if law.reference_state is not None else x_a
        e = x_a - x_m
        Vs.append(lyapunov_value(design, params, e, law.gains(), ideal, LAMBDA))
        decrements.append(float(e @ design.Q @ e) * dt)
        u, diag = law.step(dt, x, [r])
        sat += int(diag["saturated"])
        du = np.array([diag[f"du_{i}"] for i in range(3)])
        extra.append(2.0 * float(e @ design.P @ design.B_a @ (LAMBDA * du)) * dt)
        applied = LAMBDA * u + (1 - LAMBDA) * STUCK_AT                       # (234)
        x = Ad @ x + Bd @ applied
    return np.array(Vs), np.array(decrements), sat, x, law, np.array(extra)


def test_the_design_is_the_lqr_reference_model_and_its_lyapunov_matrix() -> None:
    d = _design()
    assert np.linalg.eigvals(d.A_m).real.max() < 0
    assert d.A_m.T @ d.P + d.P @ d.A_m == pytest.approx(-np.eye(3), abs=1e-10)   # (255) with Q = I
    assert d.A_a[0, 1:] == pytest.approx(-C[0])                                    # (233): z' = r - C x


def test_mu_modification_is_248() -> None:
    v_max = np.array([1.0, 1.0, 1.0])
    u = mu_modified(np.array([0.5, 3.0, -5.0]), v_max, mu=2.0)
    assert u == pytest.approx([0.5, (3.0 + 2.0) / 3.0, (-5.0 - 2.0) / 3.0])
    # mu -> large: the virtual bound; mu = 0: no modification
    assert mu_modified(np.array([3.0]), np.array([1.0]), 1e9) == pytest.approx([1.0], abs=1e-8)
    assert mu_modified(np.array([3.0]), np.array([1.0]), 0.0) == pytest.approx([3.0])


@pytest.mark.parametrize("u_max", [50.0, 0.6])
def test_v_falls_by_the_integral_of_e_q_e_with_mu_modification(u_max: float) -> None:
    """V(T) - V(0) = -int e^T Q e (259), within the O(dt) of the sampled law, with or without saturation."""
    params = MracParams(u_max=(u_max,) * 3, delta_v=(0.1 * u_max,) * 3, gamma_s=2.0, gamma_1=2.0, gamma_2=2.0,
                        gamma_3=2.0, mu=1.0)
    V, dec, saturated_steps, x, law, _ = _fly(params, r=1.0)
    if u_max < 10:
        assert saturated_steps > 100          # the case is really saturated
    else:
        assert saturated_steps == 0
    dV = np.diff(V)
    # each step: V falls, to O(dt^2) of the Euler update (the law adapts on the error of the step before)
    assert dV.max() <= 1e-6 * V[0]
    # and in total by int e^T Q e, to O(dt |eig(A_m)|) ~ 1e-3 s x 2 /s of the decrease
    assert V[-1] - V[0] == pytest.approx(-dec[:-1].sum(), rel=0.02)
    if u_max > 10:
        assert (C @ x)[0] == pytest.approx(1.0, abs=1e-2)   # the output tracks r despite the stuck actuator


def test_without_mu_modification_the_deficiency_adds_to_v() -> None:
    """Classic direct adaptive FTC: V' = -e^T Q e + 2 e^T P B_a Lambda du; the second term is what the
    mu-modification's reference model absorbs. The actuators also sit on their limits far longer."""
    common = dict(gamma_s=2.0, gamma_1=2.0, gamma_2=2.0, gamma_3=2.0)
    classic = MracParams(u_max=(0.6,) * 3, delta_v=(0.0,) * 3, mu=0.0, mu_modification=False, **common)
    V, dec, saturated_classic, _, _, extra = _fly(classic, r=1.0)
    change = V[-1] - V[0]
    assert change == pytest.approx(-dec[:-1].sum() + extra[:-1].sum(), rel=0.02)
    assert extra.sum() > 0.02 * abs(change)          # the identity (259) alone misses it by more than its tolerance
    assert change != pytest.approx(-dec[:-1].sum(), rel=0.02)
    modified = MracParams(u_max=(0.6,) * 3, delta_v=(0.06,) * 3, mu=1.0, **common)
    _, _, saturated_modified, _, _, _ = _fly(modified, r=1.0)
    assert saturated_classic > 5 * saturated_modified


def test_projection_keeps_each_estimate_within_its_bound() -> None:
    params = MracParams(u_max=(1.2,) * 3, delta_v=(0.1,) * 3, gamma_s=50.0, gamma_1=50.0, gamma_2=50.0,
                        gamma_3=50.0, mu=1.0, gain_bound=0.5)
    _, _, _, _, law, _ = _fly(params, r=1.0, t_s=5.0)
    d = _design()
    g = law.gains()
    assert np.linalg.norm(g["K_s"] - d.K_s0) <= 0.5 + 1e-12
    assert np.linalg.norm(g["K_m"] - np.eye(3)) <= 0.5 + 1e-12


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError, match=r"delta_v\[0\]"):
        MracParams(u_max=(1.0,), delta_v=(1.0,))
    with pytest.raises(ValueError, match="one entry per input"):
        MracParams(u_max=(1.0, 1.0), delta_v=(0.1,))
    with pytest.raises(ValueError, match="mu"):
        MracParams(u_max=(1.0,), delta_v=(0.1,), mu=-1.0)
