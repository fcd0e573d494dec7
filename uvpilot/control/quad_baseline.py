"""Baseline quadrotor tracker: integral-augmented state feedback of Theorem 5, (93)-(96).

The design model is the hover linearisation (6) written as (93) with the wrench
``[u_z, u_theta, u_phi, u_psi]`` as input, augmented with the integrals of the
tracking errors of x, y, z and psi (94). Theorem 5 ((98)-(99)) is the
unconstrained case of :func:`uvpilot.control.synthesis.synthesize_tracking`; as
in the thesis it is one MIMO design (which, with the diagonal weights below,
decouples into the altitude, longitudinal x-theta, lateral y-phi and yaw
channels because (6) does). The law (95) is

    u = u_hover + K x_a,  x_a = [int (y_ref - C x) dt; x],  u_hover = [m g, 0, 0, 0]

and the motor PWM follows from the inverse mixer and the static motor gain
(F = K_m u_pwm, (7) at s = 0), clipped to the PWM amplitude and rate limits.

Deviations. (93)'s C picks x, y, z and theta (index 7 of its ordering); we
track psi instead, the fourth output a quadrotor can hold independently (theta
must return to 0 wherever x is held). (93) puts gravity in G w and leaves it to
the integral; we feed the hover trim forward, which gives the same closed loop
with the integrals starting at zero in hover at the origin (the integrals still
remove any remaining bias: a fault, a payload, drag); :meth:`QuadBaseline.reset`
can start them at the equilibrium of any other hover point. The disturbance channel G is an
earth-frame force on the three translational axes (the first column of (93)'s G
is not readable).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_pwm import check_step_args, limit_pwm, start_pwm
from uvpilot.control.synthesis import TrackingGain, TrackingProblem, augment_integral, synthesize_tracking
from uvpilot.models.quadrotor import (
    TRACKED_OUTPUTS,
    QuadrotorParams,
    disturbance_matrix,
    hover_linearization,
    output_matrix,
    thrust_from_wrench,
)

__all__ = ["QuadBaselineParams", "baseline_problem", "design_baseline", "QuadBaseline"]


@dataclass(frozen=True)
class QuadBaselineParams:
    """Weights of the LQ index (92) by Bryson's rule (Q_ii = 1 / scale_i^2), and gamma.

    Each scale is the size of that signal we accept; the thesis gives no Q or R.

    Parameters
    ----------
    integral_scale:
        Integrated errors of x, y, z (m s) and psi (rad s).
    position_scale_m, velocity_scale_mps:
        x, y, z and their rates.
    tilt_scale_rad, tilt_rate_scale_rad_s:
        phi, theta and their rates.
    yaw_scale_rad, yaw_rate_scale_rad_s:
        psi and its rate.
    lift_scale_n, tilt_torque_scale_nm, yaw_torque_scale_nm:
        Deviations of u_z, of u_theta and u_phi, and of u_psi.
    gamma:
        H-infinity bound of Theorem 5 from [force disturbance; y_ref] to the LQ
        output; None: minimised together with the cost bound.
    """

    integral_scale: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0)
    position_scale_m: float = 0.5
    velocity_scale_mps: float = 1.0
    tilt_scale_rad: float = 0.2
    tilt_rate_scale_rad_s: float = 1.0
    yaw_scale_rad: float = 0.5
    yaw_rate_scale_rad_s: float = 1.0
    lift_scale_n: float = 2.0
    tilt_torque_scale_nm: float = 0.2
    yaw_torque_scale_nm: float = 0.2
    gamma: float | None = None

    def __post_init__(self) -> None:
        scales = tuple(float(v) for v in self.integral_scale)
        if len(scales) != 4:
            raise ValueError(f"integral_scale needs 4 entries (x, y, z, psi), got {len(scales)}")
        object.__setattr__(self, "integral_scale", scales)
        for name in ("position_scale_m", "velocity_scale_mps", "tilt_scale_rad", "tilt_rate_scale_rad_s",
                     "yaw_scale_rad", "yaw_rate_scale_rad_s", "lift_scale_n", "tilt_torque_scale_nm",
                     "yaw_torque_scale_nm"):
            scales = scales + (getattr(self, name),)
        if not all(math.isfinite(v) and v > 0 for v in scales):
            raise ValueError("every scale must be a finite number > 0")
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be finite and > 0, or None, got {self.gamma!r}")

    def weights(self) -> tuple[np.ndarray, np.ndarray]:
        """Q (16, 16) on [int eps (x, y, z, psi); x] and R (4, 4) on the wrench."""
        s_pos, s_vel = self.position_scale_m, self.velocity_scale_mps
        s_til, s_tr = self.tilt_scale_rad, self.tilt_rate_scale_rad_s
        x_scales = (s_pos, s_pos, s_pos, s_til, s_til, self.yaw_scale_rad,
                    s_vel, s_vel, s_vel, s_tr, s_tr, self.yaw_rate_scale_rad_s)
        q = np.concatenate([self.integral_scale, x_scales])
        r = np.array([self.lift_scale_n, self.tilt_torque_scale_nm, self.tilt_torque_scale_nm,
                      self.yaw_torque_scale_nm])
        return np.diag(1.0 / q ** 2), np.diag(1.0 / r ** 2)


def baseline_problem(quad: QuadrotorParams, params: QuadBaselineParams = QuadBaselineParams()) -> TrackingProblem:
    """The Theorem 5 problem (94), (98)-(99) on (6): for caching with SynthesisCache.tracking."""
    A, B = hover_linearization(quad, "wrench")
    Aa, Ba, Ga, _ = augment_integral(A, B, disturbance_matrix(quad), output_matrix(TRACKED_OUTPUTS))
    Q, R = params.weights()
    return TrackingProblem(Aa, Ba, Ga, Q, R, gamma=params.gamma)


def design_baseline(quad: QuadrotorParams, params: QuadBaselineParams = QuadBaselineParams()) -> TrackingGain:
    """K = Y X^-1 of Theorem 5 (a cold LMI solve; cache it where it runs repeatedly)."""
    return synthesize_tracking(baseline_problem(quad, params))


class QuadBaseline:
    """The baseline tracker (95): PWM per motor from the state and the x, y, z, psi reference.

    Parameters
    ----------
    quad:
        The airframe the design and the trim use (nominal mass, K_m, limits).
    gain:
        The Theorem 5 result for this airframe (see :func:`design_baseline`); K is (4, 16).
    """

    def __init__(self, quad: QuadrotorParams, gain: TrackingGain) -> None:
        K = np.asarray(gain.K, dtype=float)
        if K.shape != (4, 16):
            raise ValueError(f"gain.K must be (4, 16), got {K.shape}")
        self._quad = quad
        self._gain = gain
        self._K = K
        self._C = output_matrix(TRACKED_OUTPUTS)
        self._trim = np.array([quad.weight_n, 0.0, 0.0, 0.0])
        self.reset()

    @property
    def gain(self) -> TrackingGain:
        return self._gain

    @property
    def integral(self) -> np.ndarray:
        """int eps dt of x, y, z (m s) and psi (rad s)."""
        return self._integral.copy()

    def live_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(the integrals, the last PWM) themselves, not copies: a compiled twin's step advances them in place.
        :meth:`step` and :meth:`reset` replace them, so take them again after either."""
        return self._integral, self._pwm

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """Start the integrals so that the law (95) asks for the hover trim at ``state``.

        In (95) the state feedback acts on the absolute state, so hover at a point
        other than the origin is an equilibrium only with the integrals at
        ``int eps = -K_e^-1 K_s x``; starting them there makes the switch-on
        bumpless. ``state`` None: the integrals start at zero (hover at the origin).
        ``pwm`` is the last PWM the rate limit starts from (default hover PWM).
        """
        q = self._quad
        if state is None:
            self._integral = np.zeros(4)
        else:
            x = np.asarray(state, dtype=float)
            if x.shape != (12,):
                raise ValueError(f"state must be (12,), got {x.shape}")
            self._integral = -np.linalg.solve(self._K[:, :4], self._K[:, 4:] @ x)
        self._pwm = start_pwm(q.hover_pwm, pwm)
        self._diag: dict[str, object] = {}

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One control step.

        Parameters
        ----------
        dt_s:
            Time since the previous step; the integral advances by eps(t) dt after u(t) is formed.
        state:
            The measured 12-state (:data:`uvpilot.models.quadrotor.STATE_NAMES`).
        reference:
            ``[x_ref_m, y_ref_m, z_ref_m, psi_ref_rad]`` (thesis earth frame, z up).

        Returns
        -------
        pwm (4,) front, rear, left, right, within [pwm_min, pwm_max] and the rate
        limit; diagnostics: ``wrench`` demanded, ``pwm_unclipped``, ``error``,
        ``integral``, ``saturated`` (amplitude, per motor), ``rate_saturated``.
        """
        x, r = check_step_args(dt_s, state, reference)
        q = self._quad
        err = r - self._C @ x
        wrench = self._trim + self._K @ np.concatenate([self._integral, x])  # (95)
        pwm_raw = thrust_from_wrench(q, wrench) / q.motor_gain_n  # inverse (5), then F = K_m u_pwm
        limited, saturated, rate_saturated = limit_pwm(q, pwm_raw, self._pwm, dt_s)
        self._pwm = limited
        self._integral = self._integral + err * dt_s
        self._diag = {"wrench": wrench, "pwm_unclipped": pwm_raw, "error": err, "integral": self._integral.copy(),
                      "saturated": saturated, "rate_saturated": rate_saturated}
        return limited.copy(), dict(self._diag)

    def diagnostics(self) -> dict[str, object]:
        return dict(self._diag)
