"""LPV fault-tolerant state feedback: vertex gains (188)-(189), bounding-box scheduling (194), (226), smooth switch (225).

The closed loop is the integral-augmented system (182) with ``x_a = [z, x - x_r]``,
``z = int(y_r - y)``. Vertex gains ``K_i = Y_i X^-1`` come from one polytopic LMI
problem with a Lyapunov matrix X common to all vertices, so that the scheduled gain
``K(delta) = sum mu_i K_i`` of (194) equals ``Y(delta) X^-1`` exactly and the closed
loop is quadratically stable for any (even fast) variation of ``delta`` in the box.

References
----------
S. Boyd, L. El Ghaoui, E. Feron, V. Balakrishnan, *Linear Matrix Inequalities in
System and Control Theory*, SIAM, 1994, sec. 5.1 (quadratic stabilization of
polytopic systems), 6.3.2 (L2 gain), 7.2.3 (input amplitude constraints).
H. D. Tuan, P. Apkarian, T. Narikiyo, Y. Yamamoto, "Parameterized linear matrix
inequality techniques in fuzzy control system design", IEEE TFS 9(2), 2001
(the double-sum relaxation (188)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from uvpilot.control.synthesis import (PolytopicGain, PolytopicProblem, bounding_box_vertices, bounding_box_weights,
                                       command_bound, schedule_gain, synthesize_polytopic)
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.errors import SynthesisError

__all__ = [
    "BoundingBox",
    "VertexDesign",
    "VertexGains",
    "synthesize_vertex_gains",
    "lqr_gain",
    "GainSwitch",
    "LpvFtcParams",
    "LpvFtcController",
    "LpvLawState",
]


# ---------------------------------------------------------------- scheduling (194), (226)

class BoundingBox:
    """Convex coordinates of a point in a box of scheduling parameters, (194), (226).

    A view of :func:`uvpilot.control.synthesis.bounding_box_vertices` and
    :func:`~uvpilot.control.synthesis.bounding_box_weights` with their vertex order:
    vertex ``k`` of ``2**p`` has parameter ``j`` at its upper value when bit ``j`` of
    ``k`` is set. The weights are >= 0, sum to 1 and reproduce ``delta`` (and any
    multi-affine function of it) exactly.

    Parameters
    ----------
    lower, upper:
        Box corners, ``lower < upper`` elementwise.
    """

    def __init__(self, lower: ArrayLike, upper: ArrayLike) -> None:
        self._vertices = bounding_box_vertices(lower, upper)  # validates: ValueError unless finite lower < upper
        self.lower = np.asarray(lower, dtype=float).ravel()
        self.upper = np.asarray(upper, dtype=float).ravel()

    @property
    def n_params(self) -> int:
        return self.lower.size

    @property
    def n_vertices(self) -> int:
        return 2 ** self.lower.size

    def vertices(self) -> np.ndarray:
        """The ``2**p`` corners, one a row, in the weight order."""
        return self._vertices.copy()

    def weights(self, delta: ArrayLike) -> np.ndarray:
        """``mu`` of (194) for ``delta``; points outside the box are clipped onto it first."""
        return bounding_box_weights(delta, self.lower, self.upper)


# ---------------------------------------------------------------- synthesis (188)-(189)

@dataclass(frozen=True)
class VertexDesign:
    """Weights and limits of the polytopic mixed LQ/H-infinity design.

    Attributes
    ----------
    Q, R:
        LQ weights on ``x_a`` and ``u`` (positive definite).
    input_limits:
        Per-input amplitude bound the linear feedback may use, or None for no bound.
    initial_states:
        Points of ``x_a`` the invariant ellipsoid must contain (Boyd 7.2.3); the
        input bound holds along every trajectory starting inside it. Used only
        together with ``input_limits``.
    gamma_max:
        Bound on ``gamma`` of (189) (the squared L2 gain from ``w`` to ``[Q^1/2 x; R^1/2 u]``).
    gamma_weight:
        The objective is ``trace(Z) + gamma_weight gamma`` with ``Z >= X^-1`` (the LQ
        cost bound averaged over unit initial states, Boyd 7.2.1, plus the attenuation).
    decay_rate:
        Guaranteed exponential decay alpha (1/s): ``A X + X A' + 2 alpha X`` in (189).
    """

    Q: np.ndarray
    R: np.ndarray
    input_limits: np.ndarray | None = None
    initial_states: tuple[np.ndarray, ...] = ()
    gamma_max: float = 1e6
    gamma_weight: float = 1.0
    decay_rate: float = 0.0


@dataclass(frozen=True)
class VertexGains:
    """Result of :func:`synthesize_vertex_gains`: ``K[i] = Y_i X^-1`` and the certificate."""

    K: np.ndarray  # (N, m, n)
    X: np.ndarray
    gamma: float
    solver: str
    cached: bool = False

    def scheduled(self, mu: ArrayLike) -> np.ndarray:
        """``K(delta) = sum mu_i K_i`` (194)."""
        return schedule_gain(self.K, mu)


def synthesize_vertex_gains(A: ArrayLike, B: ArrayLike, G: ArrayLike, design: VertexDesign,
                            cache_dir: str | Path | None = None) -> VertexGains:
    """Vertex gains of the LPV state feedback from LMIs (188)-(189) with a common X.

    For every pair of vertices ``i <= j`` the LMI ``Xi_ij + Xi_ji < 0`` with

        Xi_ij = [[A_j X + B_j Y_i + (.)' + 2 alpha X, G_j, Y_i' R^1/2, X Q^1/2],
                 [*, -gamma I, 0, 0], [*, *, -I, 0], [*, *, *, -I]]

    guarantees ``V' + x'Qx + u'Ru < gamma |w|^2`` for ``V = x' X^-1 x`` under
    ``K(delta)``; input bounds add ``[[X, Y_i' e_c], [e_c' Y_i, u_c^2]] >= 0`` and
    ``[[1, x0'], [x0, X]] >= 0`` (Boyd 7.2.3). ``trace(Z) + w gamma`` is minimised, ``Z >= X^-1``.
    Solved by :func:`uvpilot.control.synthesis.synthesize_polytopic` (its ``gamma^2`` is
    this ``gamma``; ``2 alpha X`` is the shift ``A_j + alpha I``).

    Parameters
    ----------
    A, B, G:
        Vertex matrices stacked on the first axis: ``(N, n, n)``, ``(N, n, m)``, ``(N, n, q)``.
    design:
        Weights and limits.
    cache_dir:
        When given, the result is stored there by
        :class:`uvpilot.control.synthesis_cache.SynthesisCache` and read back on the
        next call with the same inputs.

    Raises
    ------
    SynthesisError
        When the LMIs are infeasible or the solution fails its checks.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    G = np.asarray(G, dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2]:
        raise ValueError(f"A must be (N, n, n), got {A.shape}")
    N, n, _ = A.shape
    if B.ndim != 3 or B.shape[:2] != (N, n):
        raise ValueError(f"B must be (N, {n}, m), got {B.shape}")
    if G.ndim != 3 or G.shape[:2] != (N, n):
        raise ValueError(f"G must be (N, {n}, q), got {G.shape}")
    if not all(np.isfinite(M).all() for M in (A, B, G)):
        raise SynthesisError("vertex matrices contain NaN or inf")
    m = B.shape[2]
    Q = np.asarray(design.Q, dtype=float)
    R = np.asarray(design.R, dtype=float)
    if Q.shape != (n, n) or R.shape != (m, m):
        raise ValueError(f"Q must be ({n}, {n}) and R ({m}, {m}), got {Q.shape} and {R.shape}")
    # (189) needs Q > 0; the shared problem accepts Q >= 0, so the stricter 4.4 precondition stays here
    if np.min(np.linalg.eigvalsh(Q)) <= 0 or np.min(np.linalg.eigvalsh(R)) <= 0:
        raise ValueError("Q and R must be positive definite")
    for k in range(N):
        # 4.4 promises controllable vertices, stricter than the shared stabilisability (PBH) test
        ctrb = np.hstack([np.linalg.matrix_power(A[k], p) @ B[k] for p in range(n)])
        if np.linalg.matrix_rank(ctrb, tol=1e-9 * max(1.0, np.abs(ctrb).max())) < n:
            raise SynthesisError(f"vertex {k}: (A, B) is not controllable (singular model), no stabilising gain")
    bounds: tuple = ()
    x0s = None
    if design.input_limits is not None:
        lim = np.asarray(design.input_limits, dtype=float).ravel()
        if lim.shape != (m,) or not np.all(lim > 0):
            raise ValueError(f"input_limits must be {m} numbers > 0")
        bounds = tuple(command_bound(c, lim[c], n, m, name=f"input {c}") for c in range(m))
        if design.initial_states:
            x0s = np.array([np.asarray(x0, dtype=float).reshape(n) for x0 in design.initial_states])
    problem = PolytopicProblem(
        A_vertices=tuple(A[k] + design.decay_rate * np.eye(n) for k in range(N)),  # A X + X A' + 2 alpha X
        B_vertices=tuple(B), G_vertices=tuple(G), Q=Q, R=R, gamma=None, lyapunov="common", bounds=bounds,
        r_max=1.0, gamma_weight=design.gamma_weight, initial_states=x0s,
        cost_weight=np.eye(n))  # trace(X^-1) in the original coordinates, as (189)'s objective
    cache = None if cache_dir is None else SynthesisCache(cache_dir)
    res = _solve_polytopic(problem, cache, N)
    gamma = 0.0 if res.gamma is None else res.gamma ** 2
    if gamma > design.gamma_max:
        # the shared problem has no cap on a free gamma; a binding cap is the design with gamma fixed at it
        res = _solve_polytopic(replace(problem, gamma=math.sqrt(design.gamma_max)), cache, N)
        gamma = float(design.gamma_max)
    Xv = np.array(res.X[0])
    K = np.array(res.K)
    _check_pairs(A, B, K, Xv)
    return VertexGains(K=K, X=Xv, gamma=gamma, solver=res.solver,
                       cached=cache is not None and cache.solves == 0)


def _solve_polytopic(problem: PolytopicProblem, cache: SynthesisCache | None, N: int) -> PolytopicGain:
    try:
        return synthesize_polytopic(problem) if cache is None else cache.polytopic(problem)
    except SynthesisError as exc:
        raise SynthesisError(f"LPV vertex LMIs (188)-(189) for {N} vertices: {exc}; relax the limits, "
                             "shrink the initial-state set or the scheduling box") from None


def _check_pairs(A: np.ndarray, B: np.ndarray, K: np.ndarray, X: np.ndarray) -> None:
    """V' < 0 for every vertex pair's average loop under the common X of (188).

    Kept here: the shared routine checks the vertex loops (i, i) only, and the mixed
    pairs are what make fast variation of ``delta`` safe.
    """
    N = A.shape[0]
    P = np.linalg.inv(X)
    for i in range(N):
        for j in range(N):
            Acl = 0.5 * ((A[i] + B[i] @ K[j]) + (A[j] + B[j] @ K[i])) if i != j else A[i] + B[i] @ K[i]
            L = Acl.T @ P + P @ Acl
            if np.max(np.linalg.eigvalsh((L + L.T) / 2)) >= 0:
                raise SynthesisError(f"synthesised gains fail the Lyapunov check at vertices ({i}, {j})")


def lqr_gain(A: ArrayLike, B: ArrayLike, Q: ArrayLike, R: ArrayLike) -> np.ndarray:
    """Continuous LQR gain ``K = -R^-1 B' P`` (sign convention ``u = K x``)."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    try:
        P = scipy.linalg.solve_continuous_are(A, B, np.asarray(Q, float), np.asarray(R, float))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise SynthesisError(f"LQR Riccati equation has no stabilising solution: {exc}") from None
    return -np.linalg.solve(np.asarray(R, float), B.T @ P)


# ---------------------------------------------------------------- smooth switch (225)

class GainSwitch:
    """Smooth gain transition (225): ``K(t) = K_f + (K(t0) - K_f) exp(-tau (t - t0))``.

    Applied step by step toward a target that may itself move, it is the first-order
    filter ``K' = -tau (K - K_target)`` whose response to a step of the target is (225).

    Parameters
    ----------
    rate_per_s:
        ``tau`` of (225), 1/s; ``inf`` switches at once.
    """

    def __init__(self, rate_per_s: float) -> None:
        if not (rate_per_s > 0):
            raise ValueError(f"rate_per_s must be > 0, got {rate_per_s!r}")
        self.rate_per_s = rate_per_s
        self.K: np.ndarray | None = None

    def reset(self, K0: ArrayLike | None = None) -> None:
        self.K = None if K0 is None else np.array(K0, dtype=float)

    def step(self, dt_s: float, K_target: ArrayLike) -> np.ndarray:
        """Move K toward ``K_target`` over ``dt_s`` by (225); with no K yet (reset without K0) take it at once."""
        target = np.asarray(K_target, dtype=float)
        if self.K is None:
            self.K = target.copy()
        else:
            self.K = target + (self.K - target) * math.exp(-self.rate_per_s * dt_s)
        return self.K


# ---------------------------------------------------------------- controller

@dataclass(frozen=True)
class LpvFtcParams:
    """Parameters of :class:`LpvFtcController`.

    Attributes
    ----------
    input_limits:
        ``[thrust N, rudder rad]``; commands are clipped to these and flagged.
    d11:
        Surge damping for the speed feedforward ``tau_ff = d11 u_r``.
    switch_rate_per_s:
        ``tau`` of (225).
    """

    input_limits: tuple[float, float]
    d11: float
    switch_rate_per_s: float = 2.0

    def __post_init__(self) -> None:
        if len(self.input_limits) != 2 or not all(math.isfinite(v) and v > 0 for v in self.input_limits):
            raise ValueError("input_limits must be two finite numbers > 0")
        if not (math.isfinite(self.d11) and self.d11 >= 0):
            raise ValueError("d11 must be finite and >= 0")
        if not self.switch_rate_per_s > 0:
            raise ValueError("switch_rate_per_s must be > 0")


@dataclass
class _State:
    z: np.ndarray = field(default_factory=lambda: np.zeros(2))
    last_cmd: np.ndarray = field(default_factory=lambda: np.zeros(2))
    last_err: np.ndarray | None = None  # [u - u_r, psi - psi_r, r] of the last step computed from finite data

@dataclass(frozen=True)
class LpvLawState:
    """What an :class:`LpvFtcController` carries from step to step: the integrals z, the last command, the last
    error ``[u - u_r, psi - psi_r, r]`` (None before a step on finite data) and the gain K(t) of (225) in use (None
    before the first step)."""

    z: np.ndarray
    last_cmd: np.ndarray
    last_err: np.ndarray | None
    gain: np.ndarray | None


#: above this condition number of the new gain's integral block the integrals are not rescaled at a retarget
_RESCALE_COND_MAX = 1e8


class LpvFtcController:
    """Scheduled state feedback (185), (194) with the smooth switch (225) and integral action.

    ``u = u_ff + K(t) [z, x - x_r]`` with ``z = int(y_r - y)``, ``x_r = [u_r, psi_r, 0]``,
    ``u_ff = [d11 u_r, 0]``; ``K(t)`` follows ``sum mu_i(delta) K_i`` through (225).
    With a box of one vertex (``gains.K`` of length 1) it is the fixed-gain controller.

    Parameters
    ----------
    params:
        Limits, feedforward and switch rate.
    gains:
        Vertex gains from :func:`synthesize_vertex_gains` (or one fixed gain).
    box:
        Scheduling box matching ``gains``; None for a fixed gain.
    """

    def __init__(self, params: LpvFtcParams, gains: VertexGains, box: BoundingBox | None = None) -> None:
        if box is not None and box.n_vertices != gains.K.shape[0]:
            raise ValueError(f"box has {box.n_vertices} vertices but gains {gains.K.shape[0]}")
        if box is None and gains.K.shape[0] != 1:
            raise ValueError("a controller without a box needs exactly one gain")
        self.params = params
        self.gains = gains
        self.box = box
        self._switch = GainSwitch(params.switch_rate_per_s)
        self._s = _State()

    def reset(self) -> None:
        self._switch.reset()
        self._s = _State()

    def state(self) -> LpvLawState:
        """The state carried to the next step (copies)."""
        err, k = self._s.last_err, self._switch.K
        return LpvLawState(z=self._s.z.copy(), last_cmd=self._s.last_cmd.copy(),
                           last_err=None if err is None else err.copy(), gain=None if k is None else k.copy())

    def restore(self, state: LpvLawState) -> None:
        """Carry on from ``state`` (a compiled twin's, or one :meth:`state` returned), copied."""
        err = state.last_err
        self._s = _State(np.array(state.z, dtype=float), np.array(state.last_cmd, dtype=float),
                         None if err is None else np.array(err, dtype=float))
        self._switch.reset(state.gain)

    def retarget(self, gains: VertexGains, box: BoundingBox | None = None, delta: ArrayLike | None = None) -> None:
        """Fly new vertex gains (a re-design) from the next step, bumplessly.

        The gain in use becomes the new one at once, ``K_n = sum mu_i(delta) K_i`` (``delta``: the latest
        scheduling estimate, in the new box's coordinates; ignored for a fixed gain), and the integrals are
        rescaled so that the command is unchanged at the switch instant (the last step's error ``e``):
        ``K_n,z z' + K_n,x e = K_o,z z + K_o,x e``, ``K_o`` the gain in use before. At the next step the
        command then differs from the old gain's by ``(K_n,x - K_o,x) (e_next - e)`` alone, a one-step change
        of the error, and in steady state (``e = 0``) not at all: the integrals take the value the new gain
        needs for the same input. Where ``K_n,z`` is singular (condition number above 1e8), the integrals
        stay and (225) carries the gain from ``K_o`` to the new target instead. Before the law's first
        step the new gains simply take over.
        """
        if box is not None and box.n_vertices != gains.K.shape[0]:
            raise ValueError(f"box has {box.n_vertices} vertices but gains {gains.K.shape[0]}")
        if box is None and gains.K.shape[0] != 1:
            raise ValueError("a controller without a box needs exactly one gain")
        if self.gains.K.shape[1:] != gains.K.shape[1:]:
            raise ValueError(f"new gains are {gains.K.shape[1:]}, the law's {self.gains.K.shape[1:]}")
        if box is not None and (delta is None or not np.all(np.isfinite(np.asarray(delta, dtype=float)))):
            raise ValueError("a scheduled retarget needs the present scheduling estimate delta (finite)")
        k_old, err = self._switch.K, self._s.last_err
        self.gains = gains
        self.box = box
        if k_old is None or err is None:
            return
        k_new = gains.scheduled(np.ones(1) if box is None else box.weights(delta))
        kz = k_new[:, :2]
        if np.linalg.cond(kz) > _RESCALE_COND_MAX:
            return  # (225) moves K(t) from k_old; the integrals are kept
        self._s.z = np.linalg.solve(kz, k_old[:, :2] @ self._s.z + (k_old[:, 2:] - k_new[:, 2:]) @ err)
        self._switch.reset(k_new)

    def step(self, dt_s: float, x: ArrayLike, y_ref: ArrayLike, delta: ArrayLike | None = None
             ) -> tuple[np.ndarray, dict[str, Any]]:
        """One control step.

        Parameters
        ----------
        dt_s:
            Step length (s), > 0.
        x:
            Measured ``[u_u m/s, psi rad, r rad/s]``.
        y_ref:
            ``[u_r m/s, psi_r rad]``.
        delta:
            Estimated scheduling vector (ignored by a fixed gain).

        Returns
        -------
        command, diagnostics
            ``[tau N, theta rad]`` within the limits; diagnostics hold the unclipped
            command ``raw``, ``saturated`` flags, ``mu``, ``fallback`` (True when a
            NaN input made it hold the last safe command) and the applied gain.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        x = np.asarray(x, dtype=float).reshape(3)
        y_ref = np.asarray(y_ref, dtype=float).reshape(2)
        lim = np.asarray(self.params.input_limits)
        bad = not (np.isfinite(x).all() and np.isfinite(y_ref).all())
        if self.box is not None:
            d = None if delta is None else np.asarray(delta, dtype=float)
            bad = bad or d is None or not np.isfinite(d).all()
        if bad:
            # hold the last command that was computed from finite data
            return self._s.last_cmd.copy(), {"raw": self._s.last_cmd.copy(), "saturated": np.zeros(2, bool),
                                             "mu": None, "fallback": True, "K": self._switch.K}
        mu = np.ones(1) if self.box is None else self.box.weights(delta)
        K = self._switch.step(dt_s, self.gains.scheduled(mu))
        e_psi = math.remainder(x[1] - y_ref[1], 2 * math.pi)
        err = np.array([x[0] - y_ref[0], e_psi, x[2]])
        u_ff = np.array([self.params.d11 * y_ref[0], 0.0])
        raw = u_ff + K @ np.concatenate([self._s.z, err])
        cmd = np.clip(raw, -lim, lim)
        sat = np.abs(raw) > lim
        # conditional integration: freeze an integrator whose channel it would push further into saturation
        zdot = -err[:2]
        push = K[:, :2] @ np.diag(zdot)  # effect of each integrator on each input
        for k in range(2):
            if any(sat[c] and np.sign(raw[c]) == np.sign(push[c, k]) and push[c, k] != 0 for c in range(2)):
                zdot[k] = 0.0
        self._s.z = self._s.z + dt_s * zdot
        self._s.last_cmd = cmd
        self._s.last_err = err
        return cmd.copy(), {"raw": raw, "saturated": sat, "mu": mu, "fallback": False, "K": K}
