"""Linear Serret-Frenet path-following model (40)-(41) and its extensions (48)-(49).

State of (41), in this order: ``x = [e, psi_e, r, v]`` -- cross-track error (m,
positive to starboard of the path), heading error psi - alpha (rad), yaw rate (rad/s)
and sway velocity (m/s). Input ``u = theta``: rudder angle (rad). Disturbance
``w = [tau_rE, tau_vE]``: yaw moment (N m) and sway force (N) of the environment.
Linearised about a straight path (kappa = 0, Assumption 3) at surge speed ``u0``::

    e'     = u0 psi_e + v                        (Fossen 2011, (10.77) linearised)
    psi_e' = r
    r'     = a21 v + a22 r + b2 theta + tau_rE / m33
    v'     = a11 v + a12 r + tau_vE / m22

with a11 = -d22/m22, a12 = -m11 u0/m22, a21 = (m11 - m22) u0/m33, a22 = -d33/m33 and
b2 the yaw acceleration per radian of rudder, ``moment_per_unit / m33``.

Integral augmentation (48) integrates the cross-track tracking error
``eps = e_ref - e`` (one integrator, l = 1); the actuator extension (49) appends the
rudder position of the first-order actuator (42)-(43), ``theta' = -a theta + b u_o``.
The augmented state is therefore ``[int eps, e, psi_e, r, v, theta]``, the ordering
that makes the thesis's selector S of (91) pick the yaw rate.

Deviations from the thesis:

- (40) drops the sway velocity from e'; we keep it (it is the drift a lateral
  disturbance causes, and without it a sway disturbance could never move the vessel
  off the path).
- The A matrix printed after (41) places a21/a22 and a11/a12 in columns that do not
  match (40); we follow (40).
- b1 = -d22/m22 in (40) is not the gain of a force; a sway force enters as 1/m22.
- (49) writes +W1 in the actuator row; (43) gives u_r = b u_o - a u, hence -W1.

``build_sf_model(..., sway_drift=False)`` gives (40) as printed in that first respect,
``e' = u0 psi_e``: the thesis's own design model, on which the report also flies the five
controllers (:func:`discretise_sf_model` samples it exactly).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot.control.synthesis import augment_actuator, augment_integral
from uvpilot.errors import SynthesisError
from uvpilot.models.vessel import VesselParams

__all__ = [
    "SfModel",
    "AugmentedSfModel",
    "SF_STATE_NAMES",
    "SF_AUGMENTED_STATE_NAMES",
    "build_sf_model",
    "augment_sf_model",
    "SfGainDesign",
    "design_sf_gain",
    "linear_range_disturbance_mps2",
    "ZohSfModel",
    "discretise_sf_model",
]

#: Order of the state of (41).
SF_STATE_NAMES = ("e_m", "psi_e_rad", "r_rad_s", "v_mps")
#: Order of the integral-augmented, actuator-extended state of (49).
SF_AUGMENTED_STATE_NAMES = ("int_eps_m_s",) + SF_STATE_NAMES + ("theta_rad",)


@dataclass(frozen=True)
class SfModel:
    """Matrices of (41): x' = A x + B theta + G w, y = C x.

    Attributes
    ----------
    A, B, G, C:
        4x4, 4x1, 4x2 and 4x4 (every state is measured, Assumption 4).
    surge_mps:
        Surge speed u0 of the linearisation.
    sway_drift:
        Whether e' holds the sway velocity (ours, ``e' = u0 psi_e + v``) or not ((40) as
        printed, ``e' = u0 psi_e``).
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    C: np.ndarray
    surge_mps: float
    sway_drift: bool = True


@dataclass(frozen=True)
class AugmentedSfModel:
    """Integral-augmented, actuator-extended system (49), state ``SF_AUGMENTED_STATE_NAMES``.

    Attributes
    ----------
    A, B, G:
        6x6 system, 6x1 rudder command u_o, 6x2 disturbance [tau_rE, tau_vE].
    E_ref:
        6x1 column of the cross-track reference e_ref (the y_ref part of G_a in (48)).
    feedback_states:
        Indices of the states the normal controller (50) may use: all but the rudder
        position (the thesis does not feed back the actuator).
    yaw_rate_index, rudder_index:
        Where r and theta sit in the augmented state.
    actuator_a_per_s, actuator_b_per_s:
        W1 and W2 of (45).
    base:
        The model (41) it was built from.
    """

    A: np.ndarray
    B: np.ndarray
    G: np.ndarray
    E_ref: np.ndarray
    feedback_states: tuple[int, ...]
    yaw_rate_index: int
    rudder_index: int
    actuator_a_per_s: float
    actuator_b_per_s: float
    base: SfModel


def build_sf_model(vessel: VesselParams, surge_mps: float, *, sway_drift: bool = True) -> SfModel:
    """Model (40)-(41) of ``vessel`` linearised at surge speed ``surge_mps``.

    Parameters
    ----------
    vessel:
        Inertia, damping and a rudder steering actuator (``steering.kind == "rudder"``).
    surge_mps:
        Constant surge speed u0 > 0 (Assumption 3).
    sway_drift:
        True (ours): ``e' = u0 psi_e + v``. False: ``e' = u0 psi_e`` as (40) prints it, the
        thesis's design model; every other entry is the same.

    Raises
    ------
    SynthesisError
        The speed is not a finite positive number, the steering is not a rudder, or
        the model is not controllable from the rudder (it would be singular for design).
    """
    if not (math.isfinite(surge_mps) and surge_mps > 0):
        raise SynthesisError(f"surge_mps must be a finite number > 0, got {surge_mps!r}")
    if vessel.steering.kind != "rudder":
        raise SynthesisError(f"the Serret-Frenet model needs a rudder, vessel {vessel.name!r} "
                             f"steers by {vessel.steering.kind}")
    m11, m22, m33 = vessel.m11, vessel.m22, vessel.m33
    u0 = float(surge_mps)
    a11 = -vessel.d22 / m22
    a12 = -m11 * u0 / m22
    a21 = (m11 - m22) * u0 / m33
    a22 = -vessel.d33 / m33
    b2 = vessel.steering.moment_per_unit / m33
    A = np.array([
        [0.0, u0, 0.0, 1.0 if sway_drift else 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, a22, a21],
        [0.0, 0.0, a12, a11],
    ])
    B = np.array([[0.0], [0.0], [b2], [0.0]])
    G = np.array([[0.0, 0.0], [0.0, 0.0], [1.0 / m33, 0.0], [0.0, 1.0 / m22]])
    ctrb = np.hstack([np.linalg.matrix_power(A, k) @ B for k in range(4)])
    if np.linalg.matrix_rank(ctrb, tol=1e-12 * max(1.0, np.abs(ctrb).max())) < 4:
        raise SynthesisError(f"the Serret-Frenet model of {vessel.name!r} at {u0} m/s is not "
                             "controllable from the rudder")
    return SfModel(A=A, B=B, G=G, C=np.eye(4), surge_mps=u0, sway_drift=bool(sway_drift))


@dataclass(frozen=True)
class ZohSfModel:
    """(41) sampled with its inputs held over a step: ``x+ = Phi x + Gamma_u theta + Gamma_w w``.

    Exact for a rudder angle theta and a disturbance w constant over the step.
    """

    Phi: np.ndarray
    Gamma_u: np.ndarray
    Gamma_w: np.ndarray
    dt_s: float

    def step(self, x: np.ndarray, theta_rad: float, w: np.ndarray) -> np.ndarray:
        """The state ``dt_s`` after ``x`` under the held ``theta_rad`` and ``w = [tau_rE, tau_vE]``."""
        return self.Phi @ x + self.Gamma_u[:, 0] * theta_rad + self.Gamma_w @ w


def discretise_sf_model(model: SfModel, dt_s: float) -> ZohSfModel:
    """Zero-order-hold sampling of (41) at ``dt_s``: the matrix exponential of ``[[A, B G], [0, 0]] dt``."""
    import scipy.linalg

    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    n, m, q = model.A.shape[0], model.B.shape[1], model.G.shape[1]
    M = np.zeros((n + m + q, n + m + q))
    M[:n, :n] = model.A
    M[:n, n:n + m] = model.B
    M[:n, n + m:] = model.G
    E = scipy.linalg.expm(M * dt_s)
    return ZohSfModel(Phi=E[:n, :n], Gamma_u=E[:n, n:n + m], Gamma_w=E[:n, n + m:], dt_s=float(dt_s))


def linear_range_disturbance_mps2(vessel: VesselParams, surge_mps: float, crab_deg: float = 15.0) -> float:
    """Largest steady sway acceleration the linear model (40) describes faithfully.

    A steady sway acceleration a drifts the vessel at v = m22 a / d22 in body axes, and
    holding a straight path needs the crab angle psi_e = -atan(v / u0). The value
    returned makes that crab angle ``crab_deg`` (15 deg: sin and its argument differ
    by 1.2 %). For Table 3.2 at 0.1 m/s it is 0.0135 m/s^2.
    """
    if not (math.isfinite(surge_mps) and surge_mps > 0 and 0 < crab_deg < 90):
        raise ValueError(f"need surge_mps > 0 and 0 < crab_deg < 90, got {surge_mps!r}, {crab_deg!r}")
    return surge_mps * math.tan(math.radians(crab_deg)) * vessel.d22 / vessel.m22


def augment_sf_model(model: SfModel, actuator_a_per_s: float, actuator_b_per_s: float) -> AugmentedSfModel:
    """Integral augmentation (48) on the cross-track error, then the actuator extension (49).

    Parameters
    ----------
    model:
        The model (41).
    actuator_a_per_s, actuator_b_per_s:
        a and b of the rudder lag (42), both > 0.
    """
    a, b = float(actuator_a_per_s), float(actuator_b_per_s)
    if not (math.isfinite(a) and a > 0 and math.isfinite(b) and b > 0):
        raise SynthesisError(f"actuator a and b must be finite and > 0, got a={a!r}, b={b!r}")
    n = model.A.shape[0]
    c_e = np.zeros((1, n))
    c_e[0, 0] = 1.0  # only the cross-track error is integrated
    q = model.G.shape[1]
    # (48) then (49); the last column of G_a is the reference e_ref
    Aa, Ba, Ga, _ = augment_integral(model.A, model.B, model.G, c_e)
    A, B, Gfull = augment_actuator(Aa, Ba, Ga, np.array([[a]]), np.array([[b]]))
    G = np.array(Gfull[:, :q])
    E_ref = np.array(Gfull[:, q:])
    return AugmentedSfModel(
        A=np.array(A), B=np.array(B), G=G, E_ref=E_ref,
        feedback_states=tuple(range(n + 1)),
        yaw_rate_index=3, rudder_index=n + 1,
        actuator_a_per_s=a, actuator_b_per_s=b, base=model,
    )


@dataclass(frozen=True)
class SfGainDesign:
    """The normal gain of (50) and what it guarantees.

    Attributes
    ----------
    K:
        1 x 6 gain, u_o = K x_a over ``SF_AUGMENTED_STATE_NAMES``.
    P:
        Lyapunov matrix of the closed loop (Riccati solution of the LQ problem).
    level:
        c of the invariant ellipsoid {x : x^T P x <= c} the bounds are checked on.
    r_weight:
        The R actually used (R0 scaled by the bisection when constrained).
    worst_case:
        Largest |rudder|, |rudder rate| (rad, rad/s) and |yaw rate| (rad/s) on the ellipsoid.
    eigenvalues:
        Of A + B K (all with negative real part).
    """

    K: np.ndarray
    P: np.ndarray
    level: float
    r_weight: float
    worst_case: tuple[float, float, float]
    eigenvalues: np.ndarray


def _lqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: float) -> tuple[np.ndarray, np.ndarray]:
    import scipy.linalg

    P = scipy.linalg.solve_continuous_are(A, B, Q, np.array([[R]]))
    K = -(B.T @ P) / R
    return K, 0.5 * (P + P.T)


def design_sf_gain(
    model: AugmentedSfModel,
    Q: np.ndarray,
    r_weight: float,
    design_states: np.ndarray,
    limits: tuple[float, float, float] | None,
    grid_points: int = 33,
) -> SfGainDesign:
    """LQ state feedback for (50), optionally checked against (55)-(57) on its own ellipsoid.

    The controllers without constraints (4 and 5 of Table 3.3) use the unconstrained
    result. The constrained mode is a cheap test of an LQ gain against the limits; the
    constrained controllers use Theorem 2's LMI gain from
    :func:`uvpilot.control.synthesis.synthesize_tracking` instead, because on this
    slow vessel no scaling of R gives an LQ ellipsoid through a useful design state
    that keeps the limits (the LMI optimises P and K together).

    Unconstrained (``limits`` None) this is the LQ optimum, the gamma -> inf limit of
    (54)/(98). Constrained, R = r_weight * s with the smallest s of a logarithmic grid
    over [1e-4, 1e4] (the nominal s = 1 first) such that on the invariant ellipsoid E = {x^T P x <= c}, c the largest
    V over ``design_states``, the rudder, its rate (43) and the yaw rate stay within
    ``limits`` = (rudder rad, rate rad/s, yaw rate rad/s): the ellipsoid bound of
    (55)-(57), max over E of |c_i x| = sqrt(c c_i P^-1 c_i^T) (Boyd et al. 1994, 7.2.3).

    Parameters
    ----------
    model:
        The augmented model (49).
    Q, r_weight:
        LQ weights (53): Q 6 x 6 >= 0 and R > 0 (scalar, one rudder).
    design_states:
        k x 6 array of states that must lie inside E (the thesis's r_max).
    limits:
        Rudder, rudder-rate and yaw-rate limits, or None for the unconstrained gain.

    Raises
    ------
    SynthesisError
        Non-finite weights, a non-positive limit, or no scaling of R meets the limits.
    """
    Qm = np.array(Q, dtype=float)
    if Qm.shape != (6, 6) or not np.isfinite(Qm).all():
        raise SynthesisError(f"Q must be a finite 6 x 6 matrix, got shape {Qm.shape}")
    if not (math.isfinite(r_weight) and r_weight > 0):
        raise SynthesisError(f"r_weight must be finite and > 0, got {r_weight!r}")
    Xd = np.array(design_states, dtype=float, ndmin=2)
    A, B = model.A, model.B
    a, b = model.actuator_a_per_s, model.actuator_b_per_s
    ir, iu = model.yaw_rate_index, model.rudder_index

    def evaluate(R: float) -> SfGainDesign:
        try:
            K, P = _lqr(A, B, Qm, R)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise SynthesisError(f"the LQ Riccati equation has no stabilising solution: {exc}") from None
        level = float(max(x @ P @ x for x in Xd))
        Pinv = np.linalg.inv(P)
        rows = (np.eye(6)[iu], b * K[0] - a * np.eye(6)[iu], np.eye(6)[ir])  # (55), (56), (57)
        worst = tuple(float(math.sqrt(level * max(c @ Pinv @ c, 0.0))) for c in rows)
        eig = np.linalg.eigvals(A + B @ K)
        return SfGainDesign(K=K, P=P, level=level, r_weight=R, worst_case=worst,  # type: ignore[arg-type]
                            eigenvalues=eig)

    base = evaluate(float(r_weight))
    if limits is None:
        return base
    lim = tuple(float(v) for v in limits)
    if len(lim) != 3 or not all(math.isfinite(v) and v > 0 for v in lim):
        raise SynthesisError(f"limits must be three finite numbers > 0, got {limits!r}")

    def ok(d: SfGainDesign) -> bool:
        return all(w <= l for w, l in zip(d.worst_case, lim))

    if ok(base):
        return base
    # the worst case is not monotone in R, so scan R over eight decades either side
    for s in np.logspace(-4.0, 4.0, grid_points):
        cand = evaluate(r_weight * float(s))
        if ok(cand):
            return cand
    names = ("rudder", "rudder rate", "yaw rate")
    bad = ", ".join(f"{n} {w:.3g} > {l:.3g}" for n, w, l in zip(names, base.worst_case, lim) if w > l)
    raise SynthesisError(f"no LQ weight R in [1e-4, 1e4] x {r_weight:.3g} meets the limits on the design "
                         f"ellipsoid (at the nominal R: {bad}); shrink the design states or relax the limits")
