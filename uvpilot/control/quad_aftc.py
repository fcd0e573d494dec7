"""Adaptive fault-tolerant tracking of the quadrotor with actuator dynamics (thesis 4.2, (119)-(152)).

Design model. The hover linearisation (6) with motor-thrust inputs, integral-augmented
(122) and actuator-augmented (125) as in :func:`uvpilot.models.quadrotor.actuator_augmented_model`
(item 57: 20 states)::

    s = [xi (4), x (12), dF (4)],  s' = A s + B du + E f + G_ref y_ref
    xi' = y_ref - C x,  x' = A6 x + B_F dF,  dF' = -omega_m dF + K_m omega_m du

with ``du = u_pwm - u_hover`` and ``dF`` the motors' healthy thrust minus the hover
thrust. The thrust states are not measured; both controllers run the motor lag (8) on
the PWM they applied, which reproduces the healthy thrust exactly (the PWM is known).

Normal controller (121), (127), Theorem 6: ``u_pwm = u_hover + K (s - s_ref)`` with
K from :func:`uvpilot.control.synthesis.synthesize_tracking`: the performance LMI (128)
and, on the invariant ellipsoid ``s^T P s <= r_max^2``, the PWM amplitude bound (129)
``|du_i| <= pwm_max - u_hover`` and the motor-rate bound (130)
``|K_m omega_m du_i - omega_m dF_i| <= Phi_r``. ``s_ref`` puts the reference position and
yaw in x (the state is fed back relative to the reference: same K and poles as (121),
no integrator transient on a reference step).

Fault (120). A motor that loses a fraction l_i of its effectiveness delivers
``(1 - l_i) F_i``: the rigid body sees ``-B_F f_F`` with ``f_F,i = l_i F_i`` (N). We
measure the fault in PWM units, ``f = f_F / K_m`` (the PWM that would make the lost
thrust), so ``E = -K_m [0; B_F; 0]``, which is (120)'s ``E = -B`` for the static motor.

Adaptive part. The target model (140)-(141) is the design model driven by the target
input r and the estimate f_hat; the error ``e = s_hat - s`` obeys (142)
``e' = (A + B Gamma) e + E f~`` with ``u = r - Gamma e``. Gamma is a solution of (143):
the Theorem 5 baseline's gain (:mod:`uvpilot.control.quad_baseline`, the loop that flies
this airframe with its sensor noise in 4.1) carried to PWM by the inverse mixer and 1/K_m,
zero on the thrust states, with X_2 = P^-1 and P from the Lyapunov equation
``(A + B Gamma)^T P + P (A + B Gamma) = -Q_e`` (Q_e the baseline's Bryson weights; then
(143) holds with Y_2 = Gamma X_2). The fault law is (144),
``f_hat_i' = Proj_[f_lo, f_hi] {-k_i e^T P E_i}`` (the shared
:class:`uvpilot.fdd.adaptive_fault_estimator.AdaptiveFaultEstimator` with k_D = 0, fed
``-e``). The compensating input is (152)

    u = K (s_hat - D f_hat - s_ref) - B_a^+ E_a f_hat - Gamma e + u_hover,   B_a^+ E_a = -I,

with ``D f_hat = [0; 0; K_m f_hat]``: K acts on the target's *delivered* thrust. Because
``A D + B + E = 0`` (the lost thrust K_m f_hat, made up by the PWM f_hat, leaves the rigid
body unchanged), in the coordinates ``s_hat - D f_hat`` the target model is exactly the
nominal closed loop (151), ``(A + B K)``, whatever f_hat is, less the term ``-D f_hat'``
(while f_hat rises after a 25 % loss it moves the target by up to 0.68 m; cancelling it with a
lead ``f_hat' / omega_m`` in r made the loop noise-sensitive, so it is left in).
Without D, K (whose z gain is soft, item 87) reads the K_m f_hat that B adds to the target's
thrust states as altitude, and the target model wanders by metres for a 0.001 PWM estimate.

Notes
-----
* B_a^+ of (151)-(152) is that of the rigid-body model (122), whose input is the motor
  thrust (static motor F = K_m u). In the actuator-augmented model (125) the fault acts
  after the motor lag and is not in the range of its input matrix (the pseudo-inverse
  would be 0): the compensation ``+f_hat`` reaches the rigid body through the 1/omega_m
  = 67 ms lag, and the target's K sees its delivered thrust (above).
* The plant's PWM is clipped to [pwm_min, pwm_max] and moved at most pwm_rate * dt per
  step. The target model is driven with the amplitude clip's deficit (Karason and
  Annaswamy 1994, as in :mod:`uvpilot.control.adaptive_ftc`), so a PWM held at its bound
  does not appear in e and is not estimated as a fault. The rate clip's deficit is not
  fed: with the 4.2.3 sensor noise the rate clip acts on about 80 % of the steps (noise
  through Gamma), and fed into the target model that jitter random-walks it and the plant
  with it; left out, a rate-limited transient shows in e (and briefly in f_hat) instead.
* The PWM-rate limit of 4.2.3 is enforced by the rate clip; the LMIs bound the rate of
  the motor thrust, Phi_r = K_m * 0.05 / s (130). :attr:`QuadAftcDesign.pwm_rate_worst_case`
  reports the PWM rate ``|K_i (A + B K) s|`` on the ellipsoid as a check.

References
----------
Thesis section 4.2, equations (119)-(152), Theorems 6 and 7.
S. Boyd et al., Linear Matrix Inequalities in System and Control Theory, SIAM 1994, sec. 7.2.3.
S. P. Karason and A. M. Annaswamy, "Adaptive control in the presence of input constraints", IEEE TAC 39(11), 1994.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_baseline import QuadBaselineParams, baseline_problem
from uvpilot.control.quad_pwm import check_step_args, limit_pwm, start_pwm
from uvpilot.control.synthesis import (
    ErrorFeedbackGain,
    TrackingGain,
    TrackingProblem,
    actuator_rate_bounds,
    command_bound,
    synthesize_tracking,
)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.errors import SynthesisError
from uvpilot.fdd.adaptive_fault_estimator import AdaptiveFaultEstimator, AdaptiveFaultEstimatorParams
from uvpilot.models.discretisation import zoh
from uvpilot.models.quadrotor import (
    TRACKED_OUTPUTS,
    QuadrotorParams,
    actuator_augmented_model,
    hover_linearization,
    mixer_matrix,
    output_matrix,
)

__all__ = [
    "N_STATES",
    "QuadAftcParams",
    "aftc_problem",
    "QuadAftcDesign",
    "baseline_error_feedback",
    "design_quad_aftc",
    "fault_matrix",
    "estimation_poles",
    "check_effectiveness",
    "motor_effectiveness",
    "EFFECTIVENESS_MIN_THRUST_FRACTION",
    "QuadNormalController",
    "QuadAdaptiveController",
]

#: Size of the design state [xi (4), x (12), dF (4)] of (125) (item 57).
N_STATES = 20
_L = len(TRACKED_OUTPUTS)
_F0 = _L + 12  # index of the first thrust state


@dataclass(frozen=True)
class QuadAftcParams:
    """Design choices for 4.2 (the thesis gives no Q, R, gamma, r_max, k_i or Gamma's size).

    Parameters
    ----------
    state_scales:
        Bryson scales of Q (Q_ii = 1 / scale_i^2) on [xi_x, xi_y, xi_z, xi_psi (m s, rad s),
        x, y, z (m), phi, theta, psi (rad), x', y', z' (m/s), phi', theta', psi' (rad/s),
        dF_1..dF_4 (N)], the sizes of each signal we accept.
    pwm_scale:
        Bryson scale of R on each motor's PWM deviation.
    ellipsoid_states:
        One state per axis at its expected size (same ordering) that the invariant ellipsoid
        should hold (Boyd 7.2.3): from each, the bounds hold for all time
        (:meth:`QuadAftcDesign.ellipsoid_holds`).
    r_max:
        Radius of the ellipsoid in sqrt(cost) units (Theorem 6's r_max).
    gamma:
        H-infinity bound of (128); None: minimised with the cost bound.
    baseline:
        The Theorem 5 design whose gain is Gamma (and whose Q weighs the Lyapunov equation for P).
    thrust_error_scale_n:
        Bryson scale (N) of the thrust states in that Lyapunov equation's Q_e (the baseline has none).
    adaptation_gain:
        k_i of (144), one per motor, in PWM^2 per unit of e^T P E_i per s: the smallest value on a
        1-3-10 grid whose linear estimation loop (:func:`estimation_poles`) has its slowest pole at
        or below -0.3 / s (1e-4: -0.313 / s; 3e-5: -0.142 / s); the rule was fixed before any fault
        run (docs/thesis-deviations.md item 89).
    fault_lower_pwm, fault_upper_pwm:
        [f_lo, f_hi] of the projection in PWM units: a loss is between none and the whole
        command; a small negative part admits the lumped disturbances of Remark 7.
    handover_time_constant_s:
        Online re-synthesis only (not in the thesis): the time constant, s, with which the
        hand-over offset of :meth:`QuadAdaptiveController.adopt_resynthesis` decays. 0.1 s, ten
        control periods: on 4.2.3's scenario 3 (all motors at 75 %) the offset was 2e-4 PWM, so it
        moves the PWM by at most 2e-5 a step, a twenty-fifth of the rate limit's 5e-4; longer
        hand-overs tracked worse there (position RMS over the 10 s after a switch at the settled step: 0.044 m at
        0.1 s, 0.081 m at 1 s, 0.104 m at 3 s, 0.039 m for a hard switch), because the offset drives
        the target model as well as the plant.
    """

    state_scales: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 0.5, 0.5, 0.5, 0.2, 0.2, 0.5,
                                       1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0)
    pwm_scale: float = 0.01
    ellipsoid_states: tuple[float, ...] = (0.5, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 0.1, 0.1, 0.5,
                                           0.5, 0.5, 0.5, 0.2, 0.2, 0.2, 0.5, 0.5, 0.5, 0.5)
    r_max: float = 5.0
    gamma: float | None = None
    baseline: QuadBaselineParams = QuadBaselineParams()
    thrust_error_scale_n: float = 2.0
    adaptation_gain: tuple[float, float, float, float] = (1e-4, 1e-4, 1e-4, 1e-4)
    fault_lower_pwm: float = -0.01
    fault_upper_pwm: float = 0.05
    handover_time_constant_s: float = 0.1

    def __post_init__(self) -> None:
        for name in ("state_scales", "ellipsoid_states"):
            v = tuple(float(s) for s in getattr(self, name))
            if len(v) != N_STATES or not all(math.isfinite(s) and s > 0 for s in v):
                raise ValueError(f"{name} needs {N_STATES} finite numbers > 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)
        k = tuple(float(s) for s in self.adaptation_gain)
        if len(k) != 4 or not all(math.isfinite(s) and s > 0 for s in k):
            raise ValueError(f"adaptation_gain needs 4 finite numbers > 0, got {self.adaptation_gain!r}")
        object.__setattr__(self, "adaptation_gain", k)
        for name in ("pwm_scale", "r_max"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be finite and > 0, or None, got {self.gamma!r}")
        if not (math.isfinite(self.thrust_error_scale_n) and self.thrust_error_scale_n > 0):
            raise ValueError(f"thrust_error_scale_n must be a finite number > 0, got {self.thrust_error_scale_n!r}")
        if not (math.isfinite(self.handover_time_constant_s) and self.handover_time_constant_s > 0):
            raise ValueError(f"handover_time_constant_s must be a finite number > 0 s, "
                             f"got {self.handover_time_constant_s!r}")
        if not (math.isfinite(self.fault_lower_pwm) and math.isfinite(self.fault_upper_pwm)
                and self.fault_lower_pwm < self.fault_upper_pwm):
            raise ValueError("need finite fault_lower_pwm < fault_upper_pwm")


def fault_matrix(quad: QuadrotorParams, effectiveness: ArrayLike | None = None) -> np.ndarray:
    """E (20, 4) of (120)/(124) in PWM units: ``-K_m [0; B_F; 0]`` (thrust lost after the motor lag).

    With ``effectiveness`` lambda in the design model (:func:`aftc_problem`), a fault is what the motors
    lose *beyond* lambda, in the PWM that would make it through the faulty motor: ``E diag(lambda)``.
    """
    _, BF = hover_linearization(quad, "thrust")
    E = np.zeros((N_STATES, 4))
    E[_L:_F0, :] = -quad.motor_gain_n * BF
    if effectiveness is not None:
        E = E * check_effectiveness(effectiveness)[None, :]
    return E


def check_effectiveness(effectiveness: ArrayLike) -> np.ndarray:
    """``effectiveness`` (one number per motor, 1 healthy) as a (4,) array; ValueError unless each is in (0, 1]."""
    lam = np.asarray(effectiveness, dtype=float)
    if lam.shape != (4,) or not np.isfinite(lam).all() or np.any(lam <= 0) or np.any(lam > 1):
        raise ValueError(f"effectiveness needs 4 numbers in (0, 1] (one per motor), got {effectiveness!r}")
    return lam


def aftc_problem(quad: QuadrotorParams, params: QuadAftcParams = QuadAftcParams(),
                 effectiveness: ArrayLike | None = None) -> TrackingProblem:
    """Theorem 6 on (125): LMI (128) with the PWM amplitude (129) and motor-rate (130) bounds.

    ``effectiveness`` lambda (4,) (None: healthy, the thesis's design) puts a known loss into the
    design model (online re-synthesis): each motor delivers lambda_i of its thrust, so the motor state
    is the *delivered* thrust and the input matrix is ``B diag(lambda)``
    (``dF_i' = -omega_m dF_i + lambda_i K_m omega_m du_i``). The bounds are (129) and (130) for that
    model: du is measured from the faulty trim ``u_hover / lambda_i`` (the PWM whose delivered thrust
    is the hover thrust), so (129)'s headroom is ``min(pwm_max - u_hover / lambda_i, u_hover / lambda_i -
    pwm_min)``; (130) bounds the delivered thrust's rate, ``lambda_i K_m omega_m du_i - omega_m dF_i``.
    """
    Ab, Bb, Gb, _ = actuator_augmented_model(quad)
    n, m = Bb.shape
    lam = np.ones(m) if effectiveness is None else check_effectiveness(effectiveness)
    if effectiveness is None:
        dmax = [min(quad.pwm_max - quad.hover_pwm, quad.hover_pwm - quad.pwm_min)] * m
    else:
        trim = quad.hover_pwm / lam
        dmax = [float(min(quad.pwm_max - t, t - quad.pwm_min)) for t in trim]
        if min(dmax) <= 0:
            worst = int(np.argmin(dmax))
            raise SynthesisError(f"motor {worst} at effectiveness {lam[worst]:.3f} needs PWM {trim[worst]:.4f} to "
                                 f"hover, outside [{quad.pwm_min:g}, {quad.pwm_max:g}]: no design can hold it")
        Bb = Bb * lam[None, :]
    bounds = tuple(command_bound(i, dmax[i], n, m, f"motor {i} PWM amplitude") for i in range(m))
    w1 = quad.motor_bandwidth_rad_s * np.eye(m)
    w2 = quad.motor_gain_n * quad.motor_bandwidth_rad_s * np.eye(m)
    if effectiveness is not None:
        w2 = w2 * lam[None, :]
    bounds += actuator_rate_bounds(_F0, w1, w2, [quad.thrust_rate_limit_n_s] * m, n)
    Q = np.diag(1.0 / np.array(params.state_scales) ** 2)
    R = np.eye(m) / params.pwm_scale ** 2
    # no initial_states LMIs: they make the solve 6 times slower, and the trace(Z) objective already
    # keeps the ellipsoid from shrinking; QuadAftcDesign.ellipsoid_holds checks the states afterwards
    return TrackingProblem(Ab, Bb, Gb, Q, R, gamma=params.gamma, bounds=bounds, r_max=params.r_max)


@dataclass(frozen=True, eq=False)
class QuadAftcDesign:
    """Everything the two 4.2 controllers need: the model, K (Theorem 6), Gamma and P ((143)).

    Attributes
    ----------
    A, B, G_ref, E:
        (125) (20, 20), (20, 4), its reference input columns (20, 4) and the fault matrix (20, 4).
    gain:
        The Theorem 6 result: K (4, 20), P, margins of the bounds on the ellipsoid.
    error_feedback:
        Gamma = F (4, 20) with A + B Gamma Hurwitz, and P = X_2^-1 of (144)/(149).
    effectiveness:
        None for the thesis's healthy design; lambda (4,) for a re-design on the faulty model
        ``B diag(lambda)`` (:func:`design_quad_aftc`), whose motor states are the delivered thrust.
    """

    quad: QuadrotorParams
    params: QuadAftcParams
    A: np.ndarray
    B: np.ndarray
    G_ref: np.ndarray
    E: np.ndarray
    gain: TrackingGain
    error_feedback: ErrorFeedbackGain
    effectiveness: np.ndarray | None = None

    @property
    def trim_pwm(self) -> float | np.ndarray:
        """The PWM whose delivered thrust is the hover thrust: u_hover, or ``u_hover / lambda_i`` per motor."""
        q = self.quad
        return q.hover_pwm if self.effectiveness is None else q.hover_pwm / self.effectiveness

    @property
    def adaptation_gain(self) -> np.ndarray:
        """k_i of (144) for this model: ``k_i / lambda_i^2`` (the healthy k_i without a design loss).

        With ``E' = E diag(lambda)`` the estimate f'_i is the lost thrust over ``K_m lambda_i``; in the
        thrust coordinates ``g_i = lambda_i f'_i`` the loop (142) + (144) is ``e' = (A + B Gamma) e + E g~``,
        ``g_i' = -k_i lambda_i^{-2} lambda_i^2 E_i^T P e``: the healthy design's loop, same poles, when k_i is
        divided by lambda_i^2 (and the projection interval by lambda_i, :attr:`fault_bounds_pwm`).
        """
        k = np.array(self.params.adaptation_gain)
        return k if self.effectiveness is None else k / self.effectiveness ** 2

    @property
    def fault_bounds_pwm(self) -> tuple[float | np.ndarray, float | np.ndarray]:
        """[f_lo, f_hi] of (144)'s projection in this model's PWM units (divided by lambda_i, as above)."""
        p = self.params
        if self.effectiveness is None:
            return p.fault_lower_pwm, p.fault_upper_pwm
        return p.fault_lower_pwm / self.effectiveness, p.fault_upper_pwm / self.effectiveness

    @property
    def K(self) -> np.ndarray:
        return self.gain.K

    @property
    def Gamma(self) -> np.ndarray:
        return self.error_feedback.F

    @property
    def pwm_rate_worst_case(self) -> np.ndarray:
        """Per motor, max |d(du_i)/dt| = r_max sqrt(c X c^T), c = K_i (A + B K), on the ellipsoid (w = 0)."""
        Acl = self.A + self.B @ self.gain.K
        rows = self.gain.K @ Acl
        return np.array([self.gain.r_max * math.sqrt(max(float(c @ self.gain.X @ c), 0.0)) for c in rows])

    def ellipsoid_holds(self) -> np.ndarray:
        """Per row of ``params.ellipsoid_states`` (as axis states), whether s^T P s <= r_max^2."""
        return np.array([self.gain.in_ellipsoid(s) for s in np.diag(self.params.ellipsoid_states)])

    def check(self) -> None:
        """A + B K and A + B Gamma Hurwitz, P > 0 and (149) negative definite; SynthesisError otherwise."""
        for name, g in (("A + B K", self.K), ("A + B Gamma", self.Gamma)):
            ev = np.linalg.eigvals(self.A + self.B @ g)
            if ev.real.max() >= 0:
                raise SynthesisError(f"{name} is not Hurwitz: max Re(eig) = {ev.real.max():.3g}")
        P = self.error_feedback.P
        if np.linalg.eigvalsh(P).min() <= 0:
            raise SynthesisError("P of (144) is not positive definite")
        Acl = self.A + self.B @ self.Gamma
        lyap = P @ Acl + Acl.T @ P
        if np.linalg.eigvalsh(0.5 * (lyap + lyap.T)).max() >= 0:
            raise SynthesisError("P (A + B Gamma) + (A + B Gamma)^T P is not negative definite (149)")


def baseline_error_feedback(quad: QuadrotorParams, A: np.ndarray, B: np.ndarray, baseline_K: ArrayLike,
                            params: QuadAftcParams = QuadAftcParams()) -> ErrorFeedbackGain:
    """Gamma and P of (143)-(144) from the Theorem 5 gain (4, 16) on the wrench.

    ``Gamma = [M^-1 K_b / K_m, 0]`` (inverse mixer (5), static motor F = K_m u; no feedback of
    the thrust states, which the baseline does not have) and P solves
    ``(A + B Gamma)^T P + P (A + B Gamma) = -Q_e``, ``Q_e = diag(Q_b, I / s_F^2)``; X_2 = P^-1,
    Y_2 = Gamma X_2 then satisfy (143). ``decay_rate_per_s`` of the result is -max Re(eig).

    Raises
    ------
    SynthesisError
        If A + B Gamma is not Hurwitz (then no P > 0 exists).
    """
    Kb = np.asarray(baseline_K, dtype=float)
    if Kb.shape != (4, N_STATES - 4):
        raise ValueError(f"baseline_K must be (4, {N_STATES - 4}), got {Kb.shape}")
    gamma = np.zeros((4, N_STATES))
    gamma[:, :_F0] = np.linalg.solve(mixer_matrix(quad), Kb) / quad.motor_gain_n
    acl = A + B @ gamma
    ev = np.linalg.eigvals(acl)
    if ev.real.max() >= 0:
        raise SynthesisError(f"A + B Gamma (baseline gain) is not Hurwitz: max Re(eig) = {ev.real.max():.3g}")
    qb, _ = params.baseline.weights()
    import scipy.linalg  # here: the package's configuration reaches this module, and reading a file needs no scipy

    q_e = scipy.linalg.block_diag(qb, np.eye(4) / params.thrust_error_scale_n ** 2)
    P = scipy.linalg.solve_continuous_lyapunov(acl.T, -q_e)
    return ErrorFeedbackGain(F=gamma, P=0.5 * (P + P.T), eigenvalues=ev, decay_rate_per_s=float(-ev.real.max()),
                             solver="lyapunov")


def design_quad_aftc(quad: QuadrotorParams, params: QuadAftcParams = QuadAftcParams(),
                     cache: SynthesisCache | None = None, effectiveness: ArrayLike | None = None) -> QuadAftcDesign:
    """K by Theorem 6, Gamma and P by :func:`baseline_error_feedback`; with ``cache`` the LMIs come from / go to disk.

    ``effectiveness`` lambda (4,) (online re-synthesis): K by Theorem 6 on the faulty model of
    :func:`aftc_problem`, E of :func:`fault_matrix` with lambda, and ``Gamma' = diag(lambda)^-1 Gamma``, so that
    ``A + B diag(lambda) Gamma' = A + B Gamma``: the error dynamics (142), hence P of (143), are the healthy
    design's (Gamma has no thrust-state columns, so the thrust states' change of meaning does not reach it).
    """
    lam = None if effectiveness is None else check_effectiveness(effectiveness)
    problem = aftc_problem(quad, params, lam)
    base = baseline_problem(quad, params.baseline)
    if cache is None:
        gain = synthesize_tracking(problem)
        base_gain = synthesize_tracking(base)
    else:
        gain = cache.tracking(problem)
        base_gain = cache.tracking(base)
    healthy_B = problem.B if lam is None else problem.B / lam[None, :]
    ef = baseline_error_feedback(quad, problem.A, healthy_B, base_gain.K, params)
    if lam is not None:
        ef = replace(ef, F=ef.F / lam[:, None])
    g_ref = np.zeros((N_STATES, _L))
    g_ref[0:_L, :] = np.eye(_L)
    design = QuadAftcDesign(quad=quad, params=params, A=np.array(problem.A), B=np.array(problem.B), G_ref=g_ref,
                            E=fault_matrix(quad, lam), gain=gain, error_feedback=ef, effectiveness=lam)
    design.check()
    return design


def estimation_poles(design: QuadAftcDesign) -> np.ndarray:
    """Eigenvalues of the linear loop (142) + (144) for a constant fault, projection inactive.

    With f~ = f_hat - f: ``e' = (A + B Gamma) e + E f~``, ``f~' = -k E^T P e``, i.e. the
    24-state matrix [[A + B Gamma, E], [-diag(k) E^T P, 0]].
    """
    Acl = design.A + design.B @ design.Gamma
    k = np.diag(design.adaptation_gain)
    top = np.hstack([Acl, design.E])
    bottom = np.hstack([-k @ design.E.T @ design.error_feedback.P, np.zeros((4, 4))])
    return np.linalg.eigvals(np.vstack([top, bottom]))


def _reference_state(reference: np.ndarray) -> np.ndarray:
    s = np.zeros(N_STATES)
    s[_L + np.array(TRACKED_OUTPUTS)] = reference
    return s


class _QuadAftcBase:
    """State shared by the two controllers: integrals, the motor-lag copy, the last PWM."""

    def __init__(self, design: QuadAftcDesign) -> None:
        self._design = design
        self._quad = design.quad
        self._C = output_matrix(TRACKED_OUTPUTS)
        self._dt_cached: float | None = None
        self.reset()

    @property
    def design(self) -> QuadAftcDesign:
        return self._design

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """Integrals at zero; the motor copy and the rate limit start at steady ``pwm`` (default hover).

        ``state`` is accepted for :class:`uvpilot.control.quad_baseline.QuadBaseline`'s
        interface; it is not needed because the state is fed back relative to the reference.
        """
        q = self._quad
        if state is not None and np.asarray(state, dtype=float).shape != (12,):
            raise ValueError(f"state must be (12,), got {np.shape(state)}")
        self._pwm = start_pwm(q.hover_pwm, pwm)
        self._xi = np.zeros(_L)
        self._dF = q.motor_gain_n * (self._pwm - q.hover_pwm)  # steady motors: F = K_m u
        self._diag: dict[str, object] = {}

    def _advance_motors(self, pwm: np.ndarray, dt_s: float) -> None:
        """(8) exactly over the step with the applied PWM held: the healthy thrust."""
        q = self._quad
        target = q.motor_gain_n * (pwm - q.hover_pwm)
        self._dF = target + (self._dF - target) * math.exp(-q.motor_bandwidth_rad_s * dt_s)

    def _plant_state(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate([self._xi, x, self._dF])

    def diagnostics(self) -> dict[str, object]:
        return dict(self._diag)


class QuadNormalController(_QuadAftcBase):
    """The normal controller (121)/(127) of 4.2: ``u_pwm = u_hover + K (s - s_ref)``, no adaptation.

    Same interface as :class:`uvpilot.control.quad_baseline.QuadBaseline`.
    """

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One control step: PWM (4,) front, rear, left, right and diagnostics.

        Diagnostics: ``pwm_unclipped``, ``error`` (y_ref - C x), ``integral``, ``saturated``,
        ``rate_saturated``, ``f_hat`` (zeros: no estimation).
        """
        x, r = check_step_args(dt_s, state, reference)
        q, K = self._quad, self._design.K
        s = self._plant_state(x)
        err = r - self._C @ x
        pwm_raw = q.hover_pwm + K @ (s - _reference_state(r))  # (121)
        pwm, sat, rate_sat = limit_pwm(self._quad, pwm_raw, self._pwm, dt_s)
        self._pwm = pwm
        self._advance_motors(pwm, dt_s)
        self._xi = self._xi + err * dt_s
        self._diag = {"pwm_unclipped": pwm_raw, "error": err, "integral": self._xi.copy(), "saturated": sat,
                      "rate_saturated": rate_sat, "f_hat": np.zeros(4)}
        return pwm.copy(), dict(self._diag)


#: a motor below this fraction of the hover thrust carries too little for its loss ratio to mean anything
EFFECTIVENESS_MIN_THRUST_FRACTION = 0.25


def motor_effectiveness(quad: QuadrotorParams, f_hat: ArrayLike, thrust_dev_n: ArrayLike,
                        design_effectiveness: ArrayLike | None = None) -> np.ndarray:
    """Each motor's estimated effectiveness (1 healthy, 0 an outage) from f_hat of (144); NaN where unknown.

    A motor with effectiveness 1 - l_i delivers ``(1 - l_i) F_i`` of the healthy thrust F_i its PWM makes;
    the lost part is ``f_F,i = l_i F_i = K_m f_hat_i`` ((120), f in PWM units), so
    ``1 - l_i = 1 - K_m f_hat_i / F_i``, with ``F_i = K_m u_hover + dF_i`` the healthy thrust of the law's
    motor state (``thrust_dev_n``: dF, N). Under a design for ``lambda`` (a re-synthesis) the motor
    delivers ``lambda_i F_i - K_m lambda_i f'_i`` (:func:`fault_matrix`), so the effectiveness is
    ``lambda_i (1 - K_m f'_i / F_i)``. Where ``F_i`` is below
    :data:`EFFECTIVENESS_MIN_THRUST_FRACTION` of the hover thrust (on the ground, at idle) the ratio is
    NaN: no evidence.
    """
    km, f_h = quad.motor_gain_n, quad.motor_gain_n * quad.hover_pwm
    thrust = f_h + np.asarray(thrust_dev_n, dtype=float)
    lam = np.ones(4) if design_effectiveness is None else np.asarray(design_effectiveness, dtype=float)
    ok = thrust >= EFFECTIVENESS_MIN_THRUST_FRACTION * f_h
    safe = np.where(ok, thrust, f_h)
    return np.where(ok, lam * (1.0 - km * np.asarray(f_hat, dtype=float) / safe), math.nan)


def _rigid_body_bpe(design: QuadAftcDesign) -> np.ndarray:
    """B_a^+ E_a of (152) on the rigid-body model (122) with the design's motor effectiveness (-I)."""
    _, BF = hover_linearization(design.quad, "thrust")
    Ba = design.quad.motor_gain_n * BF
    if design.effectiveness is not None:
        Ba = Ba * design.effectiveness[None, :]
    return np.linalg.pinv(Ba) @ (-Ba)


def _estimator_for(design: QuadAftcDesign) -> AdaptiveFaultEstimator:
    """The fault law (144) of ``design`` (k_D = 0)."""
    p = design.params
    if design.effectiveness is None:
        est = AdaptiveFaultEstimatorParams(k_p=p.adaptation_gain, k_d=0.0, lower=p.fault_lower_pwm,
                                           upper=p.fault_upper_pwm)
    else:
        lo, hi = design.fault_bounds_pwm
        est = AdaptiveFaultEstimatorParams(k_p=tuple(design.adaptation_gain.tolist()), k_d=0.0,
                                           lower=tuple(np.asarray(lo).tolist()), upper=tuple(np.asarray(hi).tolist()))
    return AdaptiveFaultEstimator(est, design.error_feedback.P, design.E)


class QuadAdaptiveController(_QuadAftcBase):
    """The adaptive FTTC (139)-(152) of 4.2: target model, error feedback Gamma, fault law (144).

    Same interface as :class:`uvpilot.control.quad_baseline.QuadBaseline`; ``diag["f_hat"]``
    is the fault estimate per motor in PWM units (thrust lost / K_m); :meth:`motor_effectiveness` each
    motor's effectiveness from it, when asked (an online re-design watches it; no step computes it).

    Online re-synthesis (beyond the thesis): :meth:`resynthesis_solve` re-designs for estimated
    effectiveness lambda, :meth:`adopt_resynthesis` flies the result from the next step, bumplessly.
    ``cache_dir`` is where such a re-design is cached (None: the user's cache directory).
    """

    #: the law's name in messages
    law_name = "quad-aftc"

    def __init__(self, design: QuadAftcDesign, cache_dir: str | Path | None = None) -> None:
        self.cache_dir = cache_dir
        self.estimator = _estimator_for(design)
        # (152): B_a^+ E_a of the rigid-body model (122), E_a = -B_a K_m / K_m
        self._bpe = _rigid_body_bpe(design)
        self._phi = np.eye(N_STATES)
        self._gam = np.zeros((N_STATES, 4 + 4 + _L))
        self._last_reference: np.ndarray | None = None
        self._handover_pwm: np.ndarray | None = None  # the decaying offset of adopt_resynthesis
        super().__init__(design)

    @property
    def fault_estimate(self) -> np.ndarray:
        """f_hat per motor, PWM units."""
        return self.estimator.estimate

    @property
    def target_model_state(self) -> np.ndarray | None:
        """s_hat (20,) of (141) in delivered-thrust coordinates, ``s_hat - D f_hat`` (None before the first step)."""
        return None if self._target is None else self._delivered_target(self.estimator.estimate)

    def _delivered_target(self, f_hat: np.ndarray) -> np.ndarray:
        """``s_hat - D f_hat``: the target's thrust states less the estimated loss, what K acts on
        (``D f = [0; 0; K_m lambda f]`` under a design for lambda)."""
        out = self._target.copy()
        lam = self._design.effectiveness
        if lam is None:
            out[_F0:] -= self._quad.motor_gain_n * f_hat
        else:
            out[_F0:] -= self._quad.motor_gain_n * lam * f_hat
        return out

    def _plant_state(self, x: np.ndarray) -> np.ndarray:
        """s of the design model: the motor states are the healthy thrust, or under a design for lambda the
        thrust it delivers, ``lambda (F_h + dF) - F_h`` (F_h the hover thrust)."""
        lam = self._design.effectiveness
        if lam is None:
            return super()._plant_state(x)
        f_h = self._quad.motor_gain_n * self._quad.hover_pwm
        return np.concatenate([self._xi, x, lam * (f_h + self._dF) - f_h])

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """As :meth:`QuadNormalController.reset`; the target model starts at the plant (e = 0), f_hat = 0
        (under a re-design: no loss beyond the design's)."""
        super().reset(state, pwm)
        self._target: np.ndarray | None = None
        self._handover_pwm = None
        self.estimator.reset()

    def _discretize(self, dt_s: float) -> None:
        """Zero-order-hold (Phi, Gamma_d) of (141) for the inputs [du, f_hat, y_ref]."""
        if self._dt_cached == dt_s:
            return
        d = self._design
        inputs = np.hstack([d.B, d.E, d.G_ref])
        self._phi, self._gam = zoh(d.A, inputs, dt_s)
        self._dt_cached = dt_s

    def motor_effectiveness(self) -> np.ndarray:
        """Each motor's effectiveness after the last step (:func:`motor_effectiveness` of f_hat and the motor
        state; NaN where unknown): asked for by an online re-design's trigger, not computed every step."""
        return motor_effectiveness(self._quad, self.estimator.estimate, self._dF, self._design.effectiveness)

    def _lost_thrust_diag(self, f_hat: np.ndarray) -> dict[str, object]:
        """Under a re-design, ``lost_thrust_pwm``: the whole estimated loss in the thesis's units (healthy minus
        delivered thrust, over K_m), ``((1 - lambda) F + K_m lambda f') / K_m``, what f_hat is for the thesis's
        design; nothing for the thesis's design itself."""
        lam = self._design.effectiveness
        if lam is None:
            return {}
        q = self._quad
        thrust = q.motor_gain_n * q.hover_pwm + self._dF
        return {"lost_thrust_pwm": ((1.0 - lam) * thrust + q.motor_gain_n * lam * f_hat) / q.motor_gain_n}

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One control step: PWM (4,) and diagnostics.

        Diagnostics: ``f_hat`` (4,), ``u_n`` (K x_a + u_hover), ``u_ad`` (u - u_n), ``error_norm``
        (|e|), ``projection_active``, ``lost_thrust_pwm`` after a re-design and those of
        :meth:`QuadNormalController.step`.
        """
        x, r = check_step_args(dt_s, state, reference)
        self._discretize(dt_s)
        q, d = self._quad, self._design
        s = self._plant_state(x)
        if self._target is None:
            self._target = s.copy()  # e(0) = 0
        e = self._target - s
        f_hat, ediag = self.estimator.step(dt_s, -e)  # (144): the estimator's error is s - s_hat
        s_ref = _reference_state(r)
        r_target = d.K @ (self._delivered_target(f_hat) - s_ref) - self._bpe @ f_hat  # r(t) of (151)
        if self._handover_pwm is not None:  # a re-design's hand-over (adopt_resynthesis), target and plant alike
            r_target = r_target + self._handover_pwm
            self._handover_pwm = self._handover_pwm * math.exp(-dt_s / d.params.handover_time_constant_s)
        du = r_target - d.Gamma @ e  # (152)
        pwm_raw = d.trim_pwm + du
        pwm, sat, rate_sat = limit_pwm(self._quad, pwm_raw, self._pwm, dt_s)
        # (141) over the step, with the amplitude-saturation deficit so that e keeps (142) at the PWM bounds;
        # the rate clip's part is not fed (see the module notes)
        deficit = np.clip(pwm_raw, q.pwm_min, q.pwm_max) - pwm_raw
        nxt = self._phi @ self._target + self._gam @ np.concatenate([r_target + deficit, f_hat, r])
        # the integrals advance by Euler as the plant's do, so the two discretisations do not differ
        nxt[:_L] = self._target[:_L] + (r - self._C @ self._target[_L:_F0]) * dt_s
        self._target = nxt
        err = r - self._C @ x
        self._pwm = pwm
        self._advance_motors(pwm, dt_s)
        self._xi = self._xi + err * dt_s
        self._last_reference = r
        u_n = d.trim_pwm + d.K @ (s - s_ref)
        self._diag = {"pwm_unclipped": pwm_raw, "error": err, "integral": self._xi.copy(), "saturated": sat,
                      "rate_saturated": rate_sat, "f_hat": f_hat.copy(), "u_n": u_n, "u_ad": pwm_raw - u_n,
                      "error_norm": float(np.linalg.norm(e)), "projection_active": bool(ediag["projection_active"]),
                      **self._lost_thrust_diag(f_hat)}
        return pwm.copy(), dict(self._diag)

    # ---------------------------------------------------------------- online re-synthesis

    def resynthesis_solve(self, effectiveness: ArrayLike) -> Callable[[], QuadAftcDesign]:
        """The re-design for motors of ``effectiveness`` lambda (4,): :func:`design_quad_aftc` on
        ``B diag(lambda)`` with (129), (130) for that model, as a call that solves it into this law's synthesis
        cache and returns it: picklable, so a worker process can run it. ValueError for a bad lambda."""
        lam = tuple(check_effectiveness(effectiveness).tolist())
        return partial(design_quad_aftc, self._quad, self._design.params, SynthesisCache(self.cache_dir),
                       effectiveness=lam)

    def command_at(self, error: ArrayLike, reference: ArrayLike) -> np.ndarray:
        """The unclipped PWM (152) the law's present target model and f_hat give for ``error`` (e = s_hat - s,
        in this design's coordinates) and ``reference`` [x, y, z, psi]: what :meth:`adopt_resynthesis` keeps."""
        if self._target is None:
            raise ValueError("the law has not stepped: it has no target model yet")
        d, f = self._design, self.estimator.estimate
        s_ref = _reference_state(np.asarray(reference, dtype=float))
        u = d.trim_pwm + d.K @ (self._delivered_target(f) - s_ref) - self._bpe @ f - d.Gamma @ np.asarray(error)
        return u if self._handover_pwm is None else u + self._handover_pwm

    @property
    def last_error(self) -> np.ndarray | None:
        """e = s_hat - s of the last step, in this design's coordinates (None before the first step)."""
        e_prev = self.estimator.last_error
        return None if e_prev is None else -e_prev

    def adopt_resynthesis(self, new_design: object) -> None:
        """Fly ``new_design`` (a :class:`QuadAftcDesign` for effectiveness lambda_n) from the next step, bumplessly.

        Nothing changes when it refuses (ValueError: not a re-design of this airframe's 20-state model).

        Re-basing (o: the design flown so far, lambda_o = 1 for the thesis's; n: the new one). The law's
        state is moved into the new model's coordinates without changing what it means:

        * thrust states (125): a model for lambda holds the delivered thrust ``G = lambda F - F_h`` of the
          healthy thrust F; the target's healthy thrust is ``F^ = (G^_o + F_h) / lambda_o``, so
          ``G^_n = lambda_n F^ - F_h``; the error's thrust part scales by ``lambda_n / lambda_o`` (the plant's
          side follows from the motor state in :meth:`_plant_state`);
        * f_hat, the loss beyond the model, is re-based so that the target's *delivered* thrust
          ``s^ - D f^`` that K acts on in (151)-(152) is unchanged:
          ``G^_n - K_m lambda_n f_n = G^_o - K_m lambda_o f_o``, i.e.
          ``f_n = (G^_n - G^_o + K_m lambda_o f_o) / (K_m lambda_n)``; from the thesis's design,
          ``f_n = (f_o - l_n F^ / K_m) / lambda_n``: the residual loss relative to the new model
          (``l_n = 1 - lambda_n``), and the compensation ``-B_a^+ E_a f = f`` of (152) with the trim
          ``u_hover / lambda_n`` is the PWM that makes up the whole loss;
        * (152) with the new K, Gamma and trim then differs from the old command by
          ``du = u_o - u_n`` (:meth:`command_at` at the last step's error and reference): the new gain's
          different answer to the transient the target model is in, ``(K_n - K_o)(s^ - D f^ - s_ref)``, and the
          error feedback's ``(Gamma_n - Gamma_o) e``; in a settled hover (e = 0, the target at the reference,
          f^ constant) it is 0, since then ``u_hover / lambda_n + f_n`` makes the thrust ``u_hover + f_o`` made.
          ``du`` is added to the target input r of (151) (so to the target model and the plant alike, and e
          does not see it) and decays as ``exp(-t / tau)``, tau = ``params.handover_time_constant_s``: the
          command is unchanged at the switch instant; at the next step it differs from the old law's by the
          gain differences acting on one step's change of the error, the reference and f^ (and by
          ``du (1 - exp(-dt / tau))``); no lasting offset remains. (Absorbing du in the integral states xi
          instead, as the 4.4 laws' retarget does, leaves it in them: K's z integral gain is soft (item 87),
          so a 2e-4 PWM du took a 0.8 m s shift of xi_z, which the vehicle then flew off as a 0.35 m sag on
          scenario 3.)

        Before the law's first step the new design simply takes over.
        """
        new = new_design
        if not isinstance(new, QuadAftcDesign):
            raise ValueError(f"expected a QuadAftcDesign (quad-aftc's re-design), got {type(new).__name__}")
        if new.K.shape != (4, N_STATES) or new.Gamma.shape != (4, N_STATES) or new.E.shape != (N_STATES, 4):
            raise ValueError(f"the re-design's K is {new.K.shape}, the law's (4, {N_STATES})")
        if new.effectiveness is None or new.quad != self._quad:
            raise ValueError("the design is not a re-design of this airframe for an estimated motor effectiveness")
        q, old = self._quad, self._design
        km, f_h = q.motor_gain_n, q.motor_gain_n * q.hover_pwm
        lam_o = np.ones(4) if old.effectiveness is None else old.effectiveness
        lam_n = new.effectiveness
        estimator = _estimator_for(new)
        bpe = _rigid_body_bpe(new)
        e_prev = self.estimator.last_error
        if self._target is not None and e_prev is not None and self._last_reference is not None:
            e_o, r = -e_prev, self._last_reference
            u_o = self.command_at(e_o, r)
            f_o = self.estimator.estimate
            target = self._target.copy()
            g_o = target[_F0:]
            g_n = lam_n * ((g_o + f_h) / lam_o) - f_h
            f_n = estimator.project((g_n - g_o + km * lam_o * f_o) / (km * lam_n))
            target[_F0:] = g_n
            e_n = e_o.copy()
            e_n[_F0:] *= lam_n / lam_o
            delivered = target.copy()
            delivered[_F0:] -= km * lam_n * f_n
            u_n = new.trim_pwm + new.K @ (delivered - _reference_state(r)) - bpe @ f_n - new.Gamma @ e_n
            estimator.restart(f_n, -e_n)
            self._target = target
            self._handover_pwm = u_o - u_n
        self.estimator, self._bpe, self._design = estimator, bpe, new
        self._dt_cached = None  # the ZOH of (141) is the new model's
