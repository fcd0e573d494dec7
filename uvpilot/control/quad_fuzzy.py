"""Learning-based fault-tolerant tracking control of the quadrotor, thesis 4.1.2.3.

The Theorem 5 tracker of :mod:`uvpilot.control.quad_baseline` with its gain regulated
online (113), channel by channel:

    u = u_hover + K_bar x_a,   K_bar = diag(kappa_z, kappa_x, kappa_y, 1) K,
    kappa_c = K_min + T_c (K_max - K_min)  with K_min = 1, K_max = kappa_max,c  (113)

The rows of K are the four decoupled channels of (6) (lift: vertical; pitch torque:
longitudinal x-theta; roll torque: lateral y-phi; yaw torque); the yaw row keeps the
baseline gain. K_min is the Theorem 5 gain itself ("the initial state feedback control
gains are the same for the two controllers", 4.1.3), so T = 0 is the baseline. Scaling a
whole row keeps hover bumpless: at any hover equilibrium ``K_row x_a = 0``, hence also
``kappa K_row x_a = 0``.

``T_c`` comes from the fuzzy system of :mod:`uvpilot.control.fuzzy_gain` fed with the
channel's tracking error ``e = y_ref - y`` and its derivative, which we take as
``-C x'`` (the measured velocity; the reference is treated as piecewise constant, since
a difference of a step reference would be an impulse). The EKF of
:mod:`uvpilot.fdd.ekf_membership` retunes the 42 membership parameters of each channel
online (110)-(112).

Training target (not defined in the thesis). The thesis calls ``d_i`` "the target output
of the fuzzy system" and says the regulation exists to counteract the faults: T should
grow with the part of the tracking error that the fault-free closed loop would not
have. We therefore run the fault-free loop alongside as a reference model: the baseline
law with the same PWM amplitude and rate limits on the hover model (6) with the motor
lag (7)-(8), sampled at the control step, fed the same reference. With the excesses
``a = sat_[0,1]((|e| - |e_m|)^+ / e_max)``, ``b = sat_[0,1]((|e'| - |e_m'|)^+ / e'_max)``
of the measured error and its rate over the model's, the target is ``d = (a + b) / 2``:
0 while the vehicle does as well as the fault-free design, 1 when both excesses reach
their scale; halfway when one of them does, which is Table 4.2's corners (Z at
(NL, NL), M at (PL, NL) and (NL, PL), B at (PL, PL)) on the plane through them. When the
boost itself makes the error smaller than the model's the excess is 0 and the EKF
teaches the fuzzy system to give the boost back.

K_max rule. The continuous loop of (6) with the motor lag keeps its poles in the left
half-plane for any factor (root loci of relative degree two), so the bound comes from
the sampled loop: ``kappa_crit,c`` is the smallest factor of channel c at which the loop
sampled at the control period (zero-order hold, motor lag, forward-Euler integral, as
:class:`QuadBaseline` and :class:`~uvpilot.models.quadrotor.QuadrotorSim` run it) loses
stability, and ``kappa_max,c = kappa_crit,c / gain_margin`` with a 6 dB margin (2) by
default, channel by channel: (113) bounds each gain entry by its own ``K^max``, and the
channels of (6) are decoupled. A loss of effectiveness only lowers the loop gain, so the
margin holds in the faulty loop too. For the Table 4.1 airframe at 0.01 s, kappa_crit is
54 for the vertical and 8.8 for the horizontal channels, so kappa_max = (27, 4.38, 4.38).
The linear analysis does not see the PWM rate limit.

Bumpless scheduling. Scaling a row of K by kappa scales everything the row holds, the
integrated fault compensation too, so a change of kappa would move the compensation
already integrated (and a fall of kappa back to 1 would take it away). Before u is formed,
whenever kappa changes from ``k0`` to ``k1`` the integral state is reset so that the row's
output ``v = K_e int(eps) + K_s x`` at the measured state becomes ``v k0 / k1``
(:func:`bumpless_integral`): u is continuous across the change, and from then on u moves
by ``kappa (v_k - v_{k-1})``, the velocity form of (95) (Astrom and Hagglund's bumpless
parameter change). With kappa constant the law is (95) with the scaled gain.

EKF rate. One EKF step over 42 parameters costs more than the fuzzy inference, so it
runs every ``ekf_period_steps`` control steps (5: 20 Hz at 0.01 s), on the errors and
target of that step; the fuzzy inference and the gain regulation run every step.

References
----------
Thesis section 4.1.2.3, (95), (112)-(113); 4.1.3.
K. J. Astrom and T. Hagglund, PID Controllers: Theory, Design, and Tuning, 2nd ed., ISA 1995
(bumpless parameter changes: the integral state absorbs a gain change so that u does not jump).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.fuzzy_gain import CHANNELS, FuzzyGainParams, FuzzyGainScheduler, default_membership
from uvpilot.control.quad_baseline import QuadBaseline
from uvpilot.control.quad_pwm import check_step_args, start_pwm
from uvpilot.control.synthesis import TrackingGain
from uvpilot.fdd.ekf_membership import MembershipEkf, MembershipEkfParams
from uvpilot.models.discretisation import zoh
from uvpilot.models.quadrotor import (
    TRACKED_OUTPUTS,
    QuadrotorParams,
    actuator_augmented_model,
    mixer_matrix,
    output_matrix,
)

__all__ = [
    "CHANNEL_ROWS", "CHANNEL_OUTPUTS", "CHANNEL_VELOCITIES",
    "plant_zoh", "sampled_loop", "critical_gain_factor", "gain_factor_limits", "bumpless_integral",
    "QuadFuzzyParams", "QuadFuzzy",
]

#: Row of K (wrench component) regulated by each channel: u_z, u_theta, u_phi.
CHANNEL_ROWS: tuple[int, ...] = (0, 1, 2)
#: Index in [x, y, z, psi] of each channel's tracked output: z, x, y.
CHANNEL_OUTPUTS: tuple[int, ...] = (2, 0, 1)
#: State index of each channel's velocity: vz, vx, vy.
CHANNEL_VELOCITIES: tuple[int, ...] = (8, 6, 7)
_N_X, _N_INT, _N_MOT = 12, len(TRACKED_OUTPUTS), 4


def plant_zoh(quad: QuadrotorParams, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation of (6) with the motor lag (8), input PWM deviation.

    State ``[x (12), F - F_hover (4)]``; returns ``Phi`` (16, 16) and ``Gamma`` (16, 4).
    """
    Ab, Bb, _, _ = actuator_augmented_model(quad)
    A = Ab[_N_INT:, _N_INT:]
    B = Bb[_N_INT:]
    return zoh(A, B, dt_s)


def sampled_loop(quad: QuadrotorParams, K: ArrayLike, dt_s: float,
                 gain_factor: ArrayLike = (1.0, 1.0, 1.0)) -> tuple[np.ndarray, np.ndarray]:
    """The linearised closed loop as the controller and the simulator run it, one step.

    ``z = [int eps (4), x (12), F - F_hover (4)]``, ``z+ = A_d z + B_d y_ref``: the law
    (95) with the rows of the three channels scaled by ``gain_factor``, the inverse
    mixer and F = K_m u_pwm, the plant held over the step, the integral advanced by
    ``eps dt`` after u is formed (forward Euler).
    """
    Kbar = np.diag(np.concatenate([np.asarray(gain_factor, dtype=float).reshape(3), [1.0]])) @ np.asarray(K)
    Kpwm = np.linalg.inv(mixer_matrix(quad)) @ Kbar / quad.motor_gain_n
    Phi, Gam = plant_zoh(quad, dt_s)
    C = output_matrix(TRACKED_OUTPUTS)
    n = _N_INT + _N_X + _N_MOT
    A = np.zeros((n, n))
    A[:_N_INT, :_N_INT] = np.eye(_N_INT)
    A[:_N_INT, _N_INT:_N_INT + _N_X] = -dt_s * C
    A[_N_INT:, :_N_INT] = Gam @ Kpwm[:, :_N_INT]
    A[_N_INT:, _N_INT:_N_INT + _N_X] = Phi[:, :_N_X] + Gam @ Kpwm[:, _N_INT:]
    A[_N_INT:, _N_INT + _N_X:] = Phi[:, _N_X:]
    B = np.zeros((n, _N_INT))
    B[:_N_INT] = dt_s * np.eye(_N_INT)
    return A, B


def _spectral_radius(A: np.ndarray) -> float:
    return float(np.abs(np.linalg.eigvals(A)).max())


def critical_gain_factor(quad: QuadrotorParams, K: ArrayLike, dt_s: float, channel: int,
                         upper: float = 1e3, rel_tol: float = 1e-4) -> float:
    """Smallest factor on channel ``channel`` (0 vertical, 1 longitudinal, 2 lateral) at
    which :func:`sampled_loop` has an eigenvalue on or outside the unit circle.

    Scans factors doubling from 1, then bisects the first unstable interval. Returns inf
    if the loop is still stable at ``upper``. Raises ValueError if it is unstable at 1.
    """
    def radius(k: float) -> float:
        f = np.ones(3)
        f[channel] = k
        return _spectral_radius(sampled_loop(quad, K, dt_s, f)[0])

    if radius(1.0) >= 1.0:
        raise ValueError("the sampled baseline loop is not stable")
    lo, hi = 1.0, 2.0
    while radius(hi) < 1.0:
        lo, hi = hi, 2.0 * hi
        if lo >= upper:
            return math.inf
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if radius(mid) < 1.0 else (lo, mid)
    return hi


def gain_factor_limits(quad: QuadrotorParams, K: ArrayLike, dt_s: float, gain_margin: float = 2.0
                       ) -> tuple[float, float, float]:
    """K_max / K_min of the three channels by the rule of the module text:
    ``kappa_crit,c / gain_margin`` (at least 1) for each channel c on its own."""
    if not (math.isfinite(gain_margin) and gain_margin > 1.0):
        raise ValueError(f"gain_margin must be a finite number > 1, got {gain_margin!r}")
    crit = [critical_gain_factor(quad, K, dt_s, c) for c in range(3)]
    if not all(math.isfinite(k) for k in crit):
        raise ValueError(f"no finite critical gain factor found for every channel: {crit}")
    k0, k1, k2 = (max(1.0, k / gain_margin) for k in crit)
    return (k0, k1, k2)


def bumpless_integral(K: ArrayLike, integral: ArrayLike, state: ArrayLike, ratio: ArrayLike) -> np.ndarray:
    """The integral state that scales each row's output by ``ratio`` at ``state`` (bumpless transfer).

    With ``K = [K_e K_s]`` (4, 16), row i's output is ``v_i = (K_e int + K_s x)_i``; the result
    ``int'`` gives ``v'_i = ratio_i v_i`` at the same x, ``int' = K_e^-1 (diag(ratio) v - K_s x)``.
    For a gain factor going from ``k0`` to ``k1`` on row i, ``ratio_i = k0 / k1`` keeps
    ``k v_i``, the row's wrench, unchanged.
    """
    K = np.asarray(K, dtype=float)
    K_e, K_s = K[:, :_N_INT], K[:, _N_INT:]
    Ksx = K_s @ np.asarray(state, dtype=float)
    v = K_e @ np.asarray(integral, dtype=float) + Ksx
    return np.linalg.solve(K_e, np.asarray(ratio, dtype=float) * v - Ksx)


@dataclass(frozen=True)
class QuadFuzzyParams:
    """Settings of :class:`QuadFuzzy`.

    Attributes
    ----------
    error_max_m, d_error_max_mps:
        Scale factors of the fuzzy inputs (the error and its rate that map to the top of
        the universe), "chosen from the specification of the system performance"
        (4.1.3): the position and velocity sizes accepted by the baseline design
        (:class:`~uvpilot.control.quad_baseline.QuadBaselineParams`, 0.5 m and 1 m/s).
        They also scale the EKF target.
    control_period_s:
        The step the K_max rule and the reference model are computed for.
    gain_margin:
        Gain margin kept at K_max on the sampled loop (2 = 6 dB).
    gain_max_factor:
        K_max / K_min per channel (vertical, longitudinal, lateral); None: the rule.
    ekf_period_steps:
        The EKF updates every this many control steps.
    ekf:
        Noise model and constraints of the EKF.
    membership0:
        Initial membership parameters (112) of every channel.
    """

    error_max_m: float = 0.5
    d_error_max_mps: float = 1.0
    control_period_s: float = 0.01
    gain_margin: float = 2.0
    gain_max_factor: tuple[float, float, float] | None = None
    ekf_period_steps: int = 5
    ekf: MembershipEkfParams = field(default_factory=MembershipEkfParams)
    membership0: tuple[float, ...] = field(default_factory=lambda: tuple(default_membership()))

    def __post_init__(self) -> None:
        for name in ("error_max_m", "d_error_max_mps", "control_period_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.gain_margin) and self.gain_margin > 1.0):
            raise ValueError(f"gain_margin must be a finite number > 1, got {self.gain_margin!r}")
        if self.gain_max_factor is not None:
            f = tuple(float(v) for v in self.gain_max_factor)
            if len(f) != 3 or not all(math.isfinite(v) and v >= 1.0 for v in f):
                raise ValueError("gain_max_factor must be three finite numbers >= 1")
            object.__setattr__(self, "gain_max_factor", f)
        if not (isinstance(self.ekf_period_steps, int) and self.ekf_period_steps >= 1):
            raise ValueError(f"ekf_period_steps must be an integer >= 1, got {self.ekf_period_steps!r}")


class QuadFuzzy(QuadBaseline):
    """The learning-based FTTC of 4.1: PWM per motor from the state and the x, y, z, psi reference.

    Same interface as :class:`QuadBaseline`; the diagnostics add ``gain_factor`` (kappa
    per channel, vertical/longitudinal/lateral), ``regulation`` (T), ``ekf_updated``
    (per channel, False on the steps between EKF updates), ``ekf_target`` (d, NaN
    between updates), ``model_error`` (the reference model's e) and ``fallback``.

    Parameters
    ----------
    quad:
        The airframe.
    gain:
        The Theorem 5 result (:func:`~uvpilot.control.quad_baseline.design_baseline`): K_min.
    params:
        Scale factors, K_max rule, EKF settings.
    """

    def __init__(self, quad: QuadrotorParams, gain: TrackingGain, params: QuadFuzzyParams | None = None) -> None:
        self.params = params or QuadFuzzyParams()
        p = self.params
        K = np.asarray(gain.K, dtype=float)
        kmax = p.gain_max_factor or gain_factor_limits(quad, K, p.control_period_s, p.gain_margin)
        self._gain_max = np.asarray(kmax, dtype=float)
        self._fuzzy_params = FuzzyGainParams(channels=CHANNELS, error_max_m=p.error_max_m,
                                             d_error_max_mps=p.d_error_max_mps, gain_min=1.0,
                                             gain_max=tuple(self._gain_max), membership0=p.membership0)
        self._scheduler = FuzzyGainScheduler(self._fuzzy_params)
        self._ekf = MembershipEkf(self._fuzzy_params, p.ekf)
        self._twin = QuadBaseline(quad, gain)
        self._zoh_dt = math.nan
        super().__init__(quad, gain)
        self._K_nominal = self._K.copy()

    @property
    def gain_max_factor(self) -> np.ndarray:
        """K_max / K_min per channel (vertical, longitudinal, lateral)."""
        return self._gain_max.copy()

    @property
    def fuzzy_params(self) -> FuzzyGainParams:
        """The fuzzy systems' scaling, gain bounds and initial membership."""
        return self._fuzzy_params

    @property
    def membership(self) -> np.ndarray:
        """The current membership parameters (112), shape (3, 42)."""
        return self._scheduler.membership

    @property
    def ekf(self) -> MembershipEkf:
        return self._ekf

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """As :meth:`QuadBaseline.reset`; also restores the membership, the EKF and the reference model."""
        if hasattr(self, "_K_nominal"):
            self._K = self._K_nominal.copy()
        super().reset(state, pwm)
        self._scheduler.reset()
        self._ekf.reset()
        self._twin.reset(state, pwm)
        q = self._quad
        x0 = np.zeros(_N_X) if state is None else np.asarray(state, dtype=float).copy()
        u0 = start_pwm(q.hover_pwm, pwm)
        self._model = np.concatenate([x0, q.motor_gain_n * (u0 - q.hover_pwm)])
        self._steps = 0
        self._kappa = np.ones(3)

    def _model_step(self, dt_s: float, reference: np.ndarray) -> np.ndarray:
        """Advance the fault-free reference model one step; return its x (12) before the step."""
        if dt_s != self._zoh_dt:
            self._phi, self._gam = plant_zoh(self._quad, dt_s)
            self._zoh_dt = dt_s
        x_m = self._model[:_N_X].copy()
        pwm_m, _ = self._twin.step(dt_s, x_m, reference)
        self._model = self._phi @ self._model + self._gam @ (pwm_m - self._quad.hover_pwm)
        return x_m

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One control step; see :meth:`QuadBaseline.step` for the arguments and the PWM."""
        x, r = check_step_args(dt_s, state, reference)
        out_idx, vel_idx = list(CHANNEL_OUTPUTS), list(CHANNEL_VELOCITIES)
        err = (r - self._C @ x)[out_idx]
        d_err = -x[vel_idx]
        kappa, fz = self._scheduler.step(err, d_err)  # (103)-(109), (113)
        if not np.array_equal(kappa, self._kappa):  # bumpless: u continuous (module text)
            ratio = np.ones(_N_INT)
            ratio[list(CHANNEL_ROWS)] = self._kappa / kappa
            self._integral = bumpless_integral(self._K_nominal, self._integral, x, ratio)
        self._kappa = kappa
        K = self._K_nominal.copy()
        K[list(CHANNEL_ROWS)] *= kappa[:, None]
        self._K = K
        pwm, diag = super().step(dt_s, x, r)

        x_m = self._model_step(dt_s, r)
        err_m = (r - self._C @ x_m)[out_idx]
        d_err_m = -x_m[vel_idx]
        self._steps += 1
        target = np.full(3, math.nan)
        updated = np.zeros(3, dtype=bool)
        if self._steps % self.params.ekf_period_steps == 0:
            p = self.params
            a = np.clip((np.abs(err) - np.abs(err_m)) / p.error_max_m, 0.0, 1.0)
            b = np.clip((np.abs(d_err) - np.abs(d_err_m)) / p.d_error_max_mps, 0.0, 1.0)
            target = 0.5 * (a + b)
            theta, ekf_diag = self._ekf.step(err, d_err, target)  # (110)-(112)
            updated = np.asarray(ekf_diag["updated"], dtype=bool)
            if updated.any():
                self._scheduler.set_membership(theta)
        diag.update({"gain_factor": kappa.copy(), "regulation": fz["regulation"], "fallback": fz["fallback"],
                     "ekf_updated": updated, "ekf_target": target, "model_error": err_m})
        self._diag = dict(diag)
        return pwm, diag
