"""LPV control of the quadrotor against payload and battery drainage (4.4.5), with observer and filter (228).

The scheduling parameters are ``delta = (delta^A, delta^B)``: the total mass m in
[1.4, 1.6] kg (it enters A through the drag terms -K_i / m and B through 1 / m)
and the thrust effectiveness eta in [0.7, 1.0] that a drained battery leaves
(4.4.5: 12.5 V -> 100 %, 11.7 V -> 80 %). Each corner of the box gives a vertex
model: the hover linearisation of (4) with drag at that mass, PWM inputs with
the static motor F = eta K_m u_pwm, integral-augmented as (182):

    x_a = [int (y_ref - C x) dt; x],   A_i = Aa(m_i),   B_i = eta_i K_m Bw(m_i) M.

The vertex gains ``K_i = Y_i X^-1`` come from Theorem 9 ((188)-(189)) through the
shared :func:`uvpilot.control.synthesis.synthesize_polytopic` with one common X,
and the law is (185) with (194):

    u_pwm = u_trim(delta) + K(delta) x_a,   K(delta) = sum mu_i(delta) K_i,

mu from the bounding box (227) (:func:`uvpilot.control.synthesis.bounding_box_weights`).
``u_trim(delta) = m g / (4 eta K_m)`` per motor is the equilibrium the vertex
linearisations are taken about (a scheduled controller works in deviations from
the operating point of its scheduled model); ``QuadLpvParams.scheduled_trim``
False keeps the nominal trim so the gain scheduling alone can be judged.

The fixed comparison ``K_lqr`` is one vertex gain of the same design with the
nominal trim and the nominal observer model: 4.4.5 says it equals the gain of
the lower vertices "in the absence of battery drainage and mass variation",
i.e. the vertex (1.4 kg, eta = 1.0) (see :data:`NOMINAL_VERTEX`).

Measurements. 4.4.5 says the state is only partially measurable, and its test
rig (Fig. 4.48, like Fig. 4.17) localises the vehicle with cameras: we take the
pose (x, y, z, phi, theta, psi) as measured and estimate the velocities and
rates. Every measured pose entry first passes the low-pass filter (228)
30 / (s + 30); a classic Luenberger observer then estimates the 12-state from
the filtered pose. Its model is the (scheduled) hover linearisation followed by
the filter (228) itself (:func:`observer_model`): left out, the filter's lag plus
the motor lag (7), which the design model (6) also leaves out, make the loop
unstable. Its gain is pole placement per axis (:func:`observer_gain`), its update
the exact zero-order-hold discretisation of the continuous observer. So
:meth:`QuadLpvController.step` takes the measured state
(:meth:`uvpilot.models.quadrotor.QuadrotorSim.measure`, of which it reads only the
pose entries), not the true state.

Scheduling parameters. The thesis says delta "can be measured or estimated in
real time" (194) and gives no estimator for the 4.4.5 experiment; the payload
is put on by the experimenters and the battery voltage is what every flight
controller measures. We take both as known: the caller passes them through
:meth:`QuadLpvController.schedule` (the scenario reads them from the sim).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_baseline import QuadBaselineParams
from uvpilot.control.quad_pwm import check_step_args, limit_pwm, start_pwm
from uvpilot.control.synthesis import (PolytopicGain, PolytopicProblem, augment_integral, bounding_box_vertices,
                                       bounding_box_weights, schedule_gain, synthesize_polytopic)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.discretisation import zoh
from uvpilot.models.quadrotor import (TRACKED_OUTPUTS, QuadrotorParams, disturbance_matrix, hover_linearization,
                                      mixer_matrix, output_matrix)

__all__ = [
    "MEASURED_STATES", "NOMINAL_VERTEX", "QuadLpvParams", "vertex_model", "lpv_problem", "design_lpv",
    "nominal_vertex_index", "LowPassFilter", "observer_model", "observer_gain", "LuenbergerObserver",
    "QuadLpvController",
]

#: State indices the camera system measures: x, y, z, phi, theta, psi.
MEASURED_STATES = (0, 1, 2, 3, 4, 5)
#: (mass kg, effectiveness) of the flight without payload and with a full battery: K_lqr's vertex.
NOMINAL_VERTEX = (1.4, 1.0)


@dataclass(frozen=True)
class QuadLpvParams:
    """Box, weights, observer and filter of the 4.4.5 design.

    Parameters
    ----------
    mass_range_kg:
        (delta^A_min, delta^A_max) of (227): 1.4 and 1.6 kg.
    effectiveness_range:
        (delta^B_min, delta^B_max) of (227): 0.7 and 1.0.
    weights:
        Bryson scales of the LQ index (those of the baseline); the wrench weight R_w
        becomes the PWM weight ``(K_m M)^T R_w (K_m M)`` (the same physical penalty).
    gamma:
        H-infinity bound of (189); None: minimised with the cost bound.
    filter_bandwidth_rad_s:
        The pole of (228): 30 rad/s.
    observer_bandwidth_rad_s, observer_damping:
        Natural frequency and damping of each measured axis's observer error (pole placement).
    scheduled_trim:
        True: u_trim(delta) = m g / (4 eta K_m); False: the nominal trim (gains scheduled only).
    """

    mass_range_kg: tuple[float, float] = (1.4, 1.6)
    effectiveness_range: tuple[float, float] = (0.7, 1.0)
    weights: QuadBaselineParams = QuadBaselineParams()
    gamma: float | None = None
    filter_bandwidth_rad_s: float = 30.0
    observer_bandwidth_rad_s: float = 10.0
    observer_damping: float = 0.8
    scheduled_trim: bool = True

    def __post_init__(self) -> None:
        for name in ("mass_range_kg", "effectiveness_range"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
                raise ValueError(f"{name} must be two finite numbers 0 < low < high, got {getattr(self, name)!r}")
            object.__setattr__(self, name, (lo, hi))
        if self.effectiveness_range[1] > 1.0:
            raise ValueError("effectiveness cannot exceed 1 (a full battery)")
        for name in ("filter_bandwidth_rad_s", "observer_bandwidth_rad_s", "observer_damping"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if self.gamma is not None and not (math.isfinite(self.gamma) and self.gamma > 0):
            raise ValueError(f"gamma must be finite and > 0, or None, got {self.gamma!r}")

    @property
    def lower(self) -> tuple[float, float]:
        return (self.mass_range_kg[0], self.effectiveness_range[0])

    @property
    def upper(self) -> tuple[float, float]:
        return (self.mass_range_kg[1], self.effectiveness_range[1])

    def vertices(self) -> np.ndarray:
        """(4, 2) corners (mass, eta) in the order of the weights: bit 0 mass, bit 1 eta."""
        return bounding_box_vertices(self.lower, self.upper)

    def weights_mu(self, mass_kg: float, effectiveness: float) -> np.ndarray:
        """mu of (227): products of the normalised distances to the box faces."""
        return bounding_box_weights((mass_kg, effectiveness), self.lower, self.upper)


def _linear_model(quad: QuadrotorParams, mass_kg: float, effectiveness: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of (4) with drag at hover for a mass and an effectiveness, PWM inputs."""
    A, B = hover_linearization(replace(quad, mass_kg=float(mass_kg)), "pwm", include_drag=True)
    return A, float(effectiveness) * B


def vertex_model(quad: QuadrotorParams, mass_kg: float, effectiveness: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A_i, B_i, G_i) of (182) at one (mass, eta): 16 states, 4 PWM inputs, [force (3); y_ref (4)].

    ``B_i[4 + 8, j] = eta K_m / m`` for every motor j (the z row), ``A_i[4 + 6, 4 + 6] = -K_1 / m``.
    """
    A, B = _linear_model(quad, mass_kg, effectiveness)
    G = disturbance_matrix(replace(quad, mass_kg=float(mass_kg)))
    Aa, Ba, Ga, _ = augment_integral(A, B, G, output_matrix(TRACKED_OUTPUTS))
    return np.array(Aa), np.array(Ba), np.array(Ga)


def lpv_problem(quad: QuadrotorParams, params: QuadLpvParams = QuadLpvParams()) -> PolytopicProblem:
    """Theorem 9 over the four corners of the (mass, eta) box (for :class:`SynthesisCache`.polytopic)."""
    mats = [vertex_model(quad, m, eta) for m, eta in params.vertices()]
    Q, Rw = params.weights.weights()
    KmM = quad.motor_gain_n * mixer_matrix(quad)
    R = KmM.T @ Rw @ KmM
    return PolytopicProblem(A_vertices=tuple(a for a, _, _ in mats), B_vertices=tuple(b for _, b, _ in mats),
                            G_vertices=tuple(g for _, _, g in mats), Q=Q, R=0.5 * (R + R.T), gamma=params.gamma,
                            lyapunov="common")


def design_lpv(quad: QuadrotorParams, params: QuadLpvParams = QuadLpvParams(),
               cache_dir: str | Path | None = None) -> PolytopicGain:
    """Vertex gains K_i (4, 4, 16) of (188)-(189); cached under ``cache_dir`` when given."""
    problem = lpv_problem(quad, params)
    if cache_dir is None:
        return synthesize_polytopic(problem)
    return SynthesisCache(cache_dir).polytopic(problem)


def nominal_vertex_index(params: QuadLpvParams = QuadLpvParams(), vertex: tuple[float, float] = NOMINAL_VERTEX
                         ) -> int:
    """Index of the box corner ``vertex`` (mass, eta); ValueError if it is not a corner."""
    v = params.vertices()
    hit = np.nonzero(np.all(np.isclose(v, np.asarray(vertex, dtype=float)[None, :]), axis=1))[0]
    if hit.size != 1:
        raise ValueError(f"{vertex!r} is not a corner of the box {params.lower} - {params.upper}")
    return int(hit[0])


# --------------------------------------------------------------------------- filter (228)


class LowPassFilter:
    """(228) x_out / x_in = w / (s + w) on each channel, discretised exactly for a held input.

    Over a step dt with the input held, ``y_k = a y_{k-1} + (1 - a) u_k``, ``a = exp(-w dt)``:
    the exact response at the end of the hold, so a unit step from rest reads
    ``1 - exp(-w k dt)`` after k samples for any dt.
    """

    def __init__(self, bandwidth_rad_s: float = 30.0, size: int = 1) -> None:
        if not (math.isfinite(bandwidth_rad_s) and bandwidth_rad_s > 0):
            raise ValueError(f"bandwidth_rad_s must be finite and > 0, got {bandwidth_rad_s!r}")
        self.bandwidth_rad_s = float(bandwidth_rad_s)
        self._size = int(size)
        self.reset()

    @property
    def output(self) -> np.ndarray:
        return self._y.copy()

    def live_output(self) -> np.ndarray:
        """The output array itself, not a copy (C-contiguous float64): a compiled twin's step advances it in
        place. :meth:`step` and :meth:`reset` replace it, so take it again after either."""
        return self._y

    def reset(self, value: ArrayLike | None = None) -> None:
        """Start at ``value`` (default zero), i.e. in steady state for that input."""
        self._y = np.zeros(self._size) if value is None else np.broadcast_to(
            np.asarray(value, dtype=float), (self._size,)).copy()

    def step(self, dt_s: float, value: ArrayLike) -> np.ndarray:
        """Hold ``value`` over the next ``dt_s`` (> 0); the filtered output at its end."""
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        u = np.broadcast_to(np.asarray(value, dtype=float), (self._size,))
        a = math.exp(-self.bandwidth_rad_s * dt_s)
        self._y = a * self._y + (1.0 - a) * u
        return self._y.copy()


# --------------------------------------------------------------------------- observer


def observer_model(A: ArrayLike, filter_bandwidth_rad_s: float = 30.0,
                   measured: tuple[int, ...] = MEASURED_STATES) -> tuple[np.ndarray, np.ndarray]:
    """The observer's model: the plant (12) followed by the filter (228) on each measured entry.

    States ``[x (12); f (6)]`` with ``f' = w_f (C_m x - f)``; output ``f`` (what the observer
    is given is the filtered pose). Modelling the filter keeps its lag out of the
    estimation error: without it the loop with the motor lag (7) is not stable.
    Returns (A_o (18, 18), C_o (6, 18)); the input matrix is ``[B; 0]``.
    """
    A = np.asarray(A, dtype=float)
    n, p, w = A.shape[0], len(measured), float(filter_bandwidth_rad_s)
    Cm = np.zeros((p, n))
    Cm[np.arange(p), list(measured)] = 1.0
    Ao = np.block([[A, np.zeros((n, p))], [w * Cm, -w * np.eye(p)]])
    Co = np.hstack([np.zeros((p, n)), np.eye(p)])
    return Ao, Co


def observer_gain(A: ArrayLike, filter_bandwidth_rad_s: float = 30.0, bandwidth_rad_s: float = 10.0,
                  damping: float = 0.8, measured: tuple[int, ...] = MEASURED_STATES) -> np.ndarray:
    """Luenberger gain L (18, 6) for :func:`observer_model` by pole placement, one measured axis at a time.

    One axis is (q, v, f): q' = v, v' = -d v + (tilt coupling), f' = w_f (q - f), output f.
    Gains (l_q, l_v, l_f) on the innovation give the error matrix
    ``[[0, 1, -l_q], [0, -d, -l_v], [w_f, 0, -w_f - l_f]]`` with characteristic polynomial
    ``s^3 + (d + w_f + l_f) s^2 + (d (w_f + l_f) + w_f l_q) s + w_f (d l_q + l_v)``.
    Matching ``(s^2 + 2 zeta w s + w^2)(s + w_f)`` (the filter's own pole kept):
    ``l_f = 2 zeta w - d``, ``l_q = (w^2 + 2 zeta w w_f - d (w_f + l_f)) / w_f``,
    ``l_v = w^2 - d l_q``. The tilt coupling (x'' = g theta, y'' = -g phi) only feeds
    position blocks from tilt blocks, so A_o - L C_o is block triangular and its
    eigenvalues are those of the blocks.
    """
    A = np.asarray(A, dtype=float)
    n, p = A.shape[0], len(measured)
    L = np.zeros((n + p, p))
    w, z, wf = float(bandwidth_rad_s), float(damping), float(filter_bandwidth_rad_s)
    for col, i in enumerate(measured):
        d = -A[i + 6, i + 6]
        lf = 2.0 * z * w - d
        lq = (w * w + 2.0 * z * w * wf - d * (wf + lf)) / wf
        L[i, col] = lq
        L[i + 6, col] = w * w - d * lq
        L[n + col, col] = lf
    return L


class LuenbergerObserver:
    """x^' = A x^ + B (u - u_trim) + L (y - C x^) (classic Luenberger), advanced by its exact zero-order-hold map.

    With u and y held over [t, t + dt], ``x^(t + dt) = Phi x^ + Gamma (B du + L y)`` where
    ``Phi = exp((A - L C) dt)`` and ``Gamma = int_0^dt exp((A - L C) s) ds`` (computed
    once per dt through the exponential of the block matrix [[A - LC, I], [0, 0]]).
    B and the trim may change every step (scheduled model).
    """

    def __init__(self, A: ArrayLike, C: ArrayLike, L: ArrayLike) -> None:
        self._A = np.asarray(A, dtype=float)
        self._C = np.asarray(C, dtype=float)
        self._L = np.asarray(L, dtype=float)
        self._F = self._A - self._L @ self._C
        self._dt: float | None = None
        self.reset()

    @property
    def error_matrix(self) -> np.ndarray:
        """A - L C: its eigenvalues govern the estimation error."""
        return self._F.copy()

    @property
    def estimate(self) -> np.ndarray:
        return self._x.copy()

    @property
    def gain(self) -> np.ndarray:
        """L, the innovation gain (a copy)."""
        return self._L.copy()

    def live_estimate(self) -> np.ndarray:
        """x^ itself, not a copy (C-contiguous float64): a compiled twin's step advances it in place.
        :meth:`step` and :meth:`reset` replace it, so take it again after either."""
        return self._x

    def transition(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, Gamma) of the zero-order hold over ``dt_s`` (copies of the maps :meth:`step` uses)."""
        phi, gamma = self._maps(float(dt_s))
        return phi.copy(), gamma.copy()

    def reset(self, state: ArrayLike | None = None) -> None:
        self._x = np.zeros(self._A.shape[0]) if state is None else np.asarray(state, dtype=float).copy()

    def _maps(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        if self._dt != dt_s:
            self._phi, self._gamma = zoh(self._F, np.eye(self._F.shape[0]), dt_s)
            self._dt = dt_s
        return self._phi, self._gamma

    def step(self, dt_s: float, y: ArrayLike, B: ArrayLike, du: ArrayLike) -> np.ndarray:
        """Advance over ``dt_s`` with the measured output ``y``, the input matrix ``B`` and the input
        deviation ``du`` held; the new estimate."""
        phi, gamma = self._maps(float(dt_s))
        self._x = phi @ self._x + gamma @ (np.asarray(B, dtype=float) @ np.asarray(du, dtype=float)
                                           + self._L @ np.asarray(y, dtype=float))
        return self._x.copy()


# --------------------------------------------------------------------------- controller


class QuadLpvController:
    """The 4.4.5 controller (185), (194), (227) on filtered (228), observed pose measurements.

    Parameters
    ----------
    quad:
        Airframe (nominal mass, K_m, limits).
    gain:
        The vertex gains of :func:`design_lpv` (K is (4, 4, 16)).
    params:
        The box, observer and filter used for the design.
    fixed_vertex:
        None: the LPV controller (gain, trim and observer model scheduled on delta).
        A corner (mass, eta): the fixed comparison with that vertex's gain, the
        nominal trim and the nominal observer model; :meth:`schedule` is ignored.
        ``NOMINAL_VERTEX`` gives the thesis's K_lqr.
    """

    def __init__(self, quad: QuadrotorParams, gain: PolytopicGain, params: QuadLpvParams = QuadLpvParams(),
                 fixed_vertex: tuple[float, float] | None = None) -> None:
        K = np.asarray(gain.K, dtype=float)
        if K.shape != (4, 4, 16):
            raise ValueError(f"gain.K must be (4, 4, 16), got {K.shape}")
        self._quad = quad
        self._params = params
        self._K = K
        self._fixed = None if fixed_vertex is None else nominal_vertex_index(params, fixed_vertex)
        self._C = output_matrix(TRACKED_OUTPUTS)
        A_nom, _ = _linear_model(quad, quad.mass_kg, 1.0)  # A varies over the box only by drag / m: one gain
        Ao, Co = observer_model(A_nom, params.filter_bandwidth_rad_s)
        self._observer = LuenbergerObserver(Ao, Co, observer_gain(
            A_nom, params.filter_bandwidth_rad_s, params.observer_bandwidth_rad_s, params.observer_damping))
        self._filter = LowPassFilter(params.filter_bandwidth_rad_s, len(MEASURED_STATES))
        self._delta = (quad.mass_kg, 1.0)
        self._refresh()
        self.reset()

    @property
    def observer(self) -> LuenbergerObserver:
        return self._observer

    @property
    def scheduled(self) -> bool:
        return self._fixed is None

    def schedule(self, mass_kg: float, effectiveness: float) -> None:
        """Set delta = (mass, eta) for the next steps (clipped onto the box by the weights)."""
        if not (math.isfinite(mass_kg) and math.isfinite(effectiveness) and mass_kg > 0 and effectiveness > 0):
            raise ValueError(f"need a finite mass > 0 and effectiveness > 0, got {mass_kg!r}, {effectiveness!r}")
        delta = (float(mass_kg), float(effectiveness))
        if delta != self._delta and self._fixed is None:
            self._delta = delta
            self._refresh()

    def _refresh(self) -> None:
        """mu, K(delta), trims and the observer's B for the current delta (recomputed only when it changes)."""
        q = self._quad
        m, eta = self._model_point()
        if self._fixed is not None:
            self._mu = np.eye(4)[self._fixed]
            self._gain = self._K[self._fixed].copy()
        else:
            self._mu = self._params.weights_mu(*self._delta)
            self._gain = schedule_gain(self._K, self._mu)
        _, B = _linear_model(q, m, eta)
        self._obs_B = np.vstack([B, np.zeros((len(MEASURED_STATES), 4))])
        self._obs_trim = m * q.gravity_mps2 / (4.0 * eta * q.motor_gain_n)
        if self._fixed is None and self._params.scheduled_trim:
            self._trim = self._obs_trim
        else:
            self._trim = q.mass_kg * q.gravity_mps2 / (4.0 * q.motor_gain_n)

    def _model_point(self) -> tuple[float, float]:
        """The (mass, eta) of the trim and the observer model: delta in the box, or nominal when fixed."""
        if self._fixed is not None:
            return self._quad.mass_kg, 1.0
        lo, hi = self._params.lower, self._params.upper
        return (min(max(self._delta[0], lo[0]), hi[0]), min(max(self._delta[1], lo[1]), hi[1]))

    def trim_pwm(self) -> float:
        """Per-motor trim m g / (4 eta K_m) at the model point (nominal unless scheduled_trim)."""
        return self._trim

    def gain(self) -> np.ndarray:
        """K(delta) of (194), or the fixed vertex gain."""
        return self._gain.copy()

    def weights(self) -> np.ndarray:
        """mu(delta) of (227) (a unit vector for the fixed gain)."""
        return self._mu.copy()

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """Observer and filter start at ``state`` (default hover at the origin), integrals at its equilibrium.

        As :meth:`uvpilot.control.quad_baseline.QuadBaseline.reset`: the integrals start
        where the law asks for the trim at ``state`` (zero at the origin), using the
        gain at the current delta; ``pwm`` is where the rate limit starts (default the trim).
        """
        x = np.zeros(12) if state is None else np.asarray(state, dtype=float)
        if x.shape != (12,):
            raise ValueError(f"state must be (12,), got {x.shape}")
        K = self.gain()
        self._integral = np.zeros(4) if state is None else -np.linalg.solve(K[:, :4], K[:, 4:] @ x)
        pose = x[list(MEASURED_STATES)]
        self._observer.reset(np.concatenate([x, pose]))
        self._filter.reset(pose)
        self._pwm = start_pwm(self.trim_pwm(), pwm)
        self._diag: dict[str, object] = {}

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """One control step on the measured state.

        The law uses the observer's estimate for this instant, predicted from the
        filtered measurements up to the previous step (predictor form); the current
        measurement then enters the filter and, with the PWM just sent, the observer.

        Parameters
        ----------
        dt_s:
            Step length; the filter, observer and integrals advance by it after u is formed.
        state:
            The measured 12-state (``QuadrotorSim.measure()``); only the pose entries
            :data:`MEASURED_STATES` are read.
        reference:
            ``[x_ref_m, y_ref_m, z_ref_m, psi_ref_rad]``.

        Returns
        -------
        pwm (4,) within [pwm_min, pwm_max] and the rate limit; diagnostics: ``estimate``
        (the observer's state used), ``filtered`` pose, ``mu``, ``trim_pwm``,
        ``pwm_unclipped``, ``error``, ``integral``, ``saturated``, ``rate_saturated``.
        """
        y, r = check_step_args(dt_s, state, reference)
        q = self._quad
        x_hat = self._observer.estimate[:12]
        K, trim = self._gain, self._trim
        err = r - self._C @ x_hat
        pwm_raw = trim + K @ np.concatenate([self._integral, x_hat])  # (185) in deviations from the trim
        limited, saturated, rate_saturated = limit_pwm(q, pwm_raw, self._pwm, dt_s)
        self._pwm = limited
        filtered = self._filter.step(dt_s, y[list(MEASURED_STATES)])  # (228)
        self._observer.step(dt_s, filtered, self._obs_B, limited - self._obs_trim)
        self._integral = self._integral + err * dt_s
        self._diag = {"estimate": x_hat, "filtered": filtered, "mu": self._mu.copy(), "trim_pwm": trim,
                      "pwm_unclipped": pwm_raw, "error": err, "integral": self._integral.copy(),
                      "saturated": saturated, "rate_saturated": rate_saturated}
        return limited.copy(), dict(self._diag)

    def diagnostics(self) -> dict[str, object]:
        return dict(self._diag)

