"""Disturbance-compensating input by a small QP, (80)-(82), solved exactly.

The added input u_ad of (62) is the solution of

    min  || A x_eq + B u_ad + G wc ||^2 + rho u_ad^2 + mu s^2 + nu s     (80)
    s.t. lo_amp  <= u_ad <= hi_amp        |u + u_ad| <= T              (82)
         lo_rate <= u_ad <= hi_rate       |b (u + u_ad) - a theta| <= phi_r  (43)-(45)
         | S x(t+h | u_ad) | <= F + s,    s >= 0                       (81)

with u the normal command, x_eq(wc) the equilibrium the disturbance forces (the
tracked states pinned at their references: zero integral, zero cross-track error; the
heading settles at the crab angle, the sway at its drift) and x(t+h | u_ad) the state
predicted h seconds ahead with the command and the estimate held. The minimiser is the
input that holds that equilibrium; the normal controller regulates about x_eq (see
:mod:`uvpilot.control.sf_controllers`). Because the normal command is held to T - Delta T (the safety margin of
3.2.2.2), the box of (82) always contains [-Delta T, Delta T]: the added input stays
available when the normal input saturates.

Deviations from the thesis, with reasons: (80) as printed minimises
||B u_ad + G wc||; for (49) B and G have disjoint supports (the command enters the
rudder state, the disturbance the yaw and sway rows), so every u_ad gives the same
value and the minimiser is u_ad = 0. Evaluating the residual at the disturbed
equilibrium x_eq makes u_ad the steady input that holds the path against the
disturbance (the unmatched-disturbance compensation of Yang, Chen, Li 2011). (81) as printed has S B = 0 for the
yaw-rate selector S of (91), so it does not involve u_ad; we apply S to the state
predicted h ahead instead, and soften it with a slack s so that the QP is always
feasible (the slack is reported).

The QP has two variables (u_ad and the slack) and is solved in closed form by
:func:`uvpilot.control.exact_qp.solve_slack_qp` (our choice of solver; the thesis names
none): the answer is the exact KKT point, not an iterate good to a tolerance, so a
compiled twin reproduces it. The per-step sums are written out term by term in a fixed
order for the same reason.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from uvpilot.control.exact_qp import solve_slack_qp
from uvpilot.errors import SynthesisError
from uvpilot.models.discretisation import zoh

__all__ = ["DisturbanceQpParams", "DisturbanceQp", "QpCoefficients", "QpResult"]


@dataclass(frozen=True)
class DisturbanceQpParams:
    """Limits and weights of (80)-(82).

    Attributes
    ----------
    rudder_limit_rad:
        T of (82): bound on the total command |u + u_ad|.
    rate_limit_rad_s:
        phi_r of (45) on the demanded rudder rate b u_c - a theta.
    state_limit:
        F of (81): bound on |S x| (the yaw rate, rad/s, in 3.2).
    horizon_s:
        h of the prediction used in (81), > 0.
    regularization:
        rho > 0, keeps the QP strictly convex.
    slack_weight:
        mu = nu of the soft state constraint, large.
    constrained:
        False: the unconstrained least-squares minimiser of (80) (Controller-4).
    """

    rudder_limit_rad: float
    rate_limit_rad_s: float
    state_limit: float
    horizon_s: float = 1.0
    regularization: float = 1e-6
    slack_weight: float = 1e4
    constrained: bool = True

    def __post_init__(self) -> None:
        for name in ("rudder_limit_rad", "rate_limit_rad_s", "state_limit", "horizon_s", "regularization",
                     "slack_weight"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")


@dataclass(frozen=True)
class QpResult:
    """u_ad, the soft-constraint slack, the active set in words and whether the box was empty.

    ``status`` is ``"unconstrained"`` for Controller-4's least squares, otherwise the active
    set of :class:`uvpilot.control.exact_qp.SlackQpSolution` (``"free, yaw rate inside"``, ...).
    """

    u_ad: float
    slack: float
    status: str
    box_empty: bool


@dataclass(frozen=True)
class QpCoefficients:
    """The fixed numbers of a :class:`DisturbanceQp`'s per-step sums.

    Attributes
    ----------
    quad:
        The coefficient of u_ad^2 in (80): nb^T nb + rho.
    lin_w:
        Per disturbance channel j, the coefficient of wc_j u_ad in (80): 2 nb^T ng_j.
    actuator_a_per_s, actuator_b_per_s:
        a and b of the rudder model (43).
    rudder_index:
        Where the rudder angle theta sits in the augmented state.
    x_eq:
        n x q: the equilibrium per unit disturbance, x_eq = X_w w.
    s_phi, s_gw:
        S Phi and S Gamma_w of the prediction h ahead in (81).
    """

    quad: float
    lin_w: tuple[float, ...]
    actuator_a_per_s: float
    actuator_b_per_s: float
    rudder_index: int
    x_eq: np.ndarray
    s_phi: np.ndarray
    s_gw: np.ndarray


class DisturbanceQp:
    """The compensator (80)-(82) for a single-input augmented model.

    Parameters
    ----------
    A, B, G:
        Augmented model (49): n x n, n x 1, n x q.
    pinned:
        Indices of the states held at zero in the equilibrium x_eq (the integral and
        the cross-track error in 3.2).
    S:
        Row selecting the constrained state (the yaw rate), length n.
    rudder_index:
        Index of the rudder position theta in the state.
    actuator_a_per_s, actuator_b_per_s:
        a and b of (42)-(43).
    params:
        Limits and weights.

    Raises
    ------
    SynthesisError
        No equilibrium holds the pinned states for every disturbance, or non-finite
        matrices.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, G: np.ndarray, pinned: tuple[int, ...], S: np.ndarray,
                 rudder_index: int, actuator_a_per_s: float, actuator_b_per_s: float,
                 params: DisturbanceQpParams) -> None:
        A = np.array(A, dtype=float, ndmin=2)
        B = np.array(B, dtype=float, ndmin=2)
        G = np.array(G, dtype=float, ndmin=2)
        S = np.array(S, dtype=float).reshape(-1)
        n = A.shape[0]
        if B.shape != (n, 1) or G.shape[0] != n or S.shape != (n,):
            raise ValueError(f"shapes: A {A.shape}, B {B.shape}, G {G.shape}, S {S.shape} "
                             "do not fit one input and n states")
        for name, M in (("A", A), ("B", B), ("G", G), ("S", S)):
            if not np.isfinite(M).all():
                raise SynthesisError(f"disturbance QP: {name} has non-finite entries")
        pins = tuple(int(i) for i in pinned)
        if any(not 0 <= i < n for i in pins):
            raise ValueError(f"pinned indices must lie in [0, {n}), got {pinned!r}")
        q = G.shape[1]
        # equilibrium: A x + B u + G w = 0 with the pinned states at 0, for each unit w
        M = np.vstack([np.hstack([A, B]), np.eye(n + 1)[list(pins)]])
        rhs = np.vstack([-G, np.zeros((len(pins), q))])
        sol, *_ = np.linalg.lstsq(M, rhs, rcond=None)
        if np.linalg.norm(M @ sol - rhs) > 1e-9 * (1.0 + np.linalg.norm(rhs)) or np.linalg.matrix_rank(M) < n + 1:
            raise SynthesisError("disturbance QP: no unique equilibrium holds the pinned states against "
                                 "the disturbance (the model is singular for this compensation)")
        self._x_eq = sol[:n]  # n x q: x_eq = X_w w
        self._params = params
        self._a, self._b = float(actuator_a_per_s), float(actuator_b_per_s)
        self._iu = int(rudder_index)
        self._nb = B.reshape(-1)  # (80) residual per unit u_ad
        self._ng = A @ self._x_eq + G  # (80) residual per unit disturbance, at x_eq
        # open-loop prediction over h with command and disturbance held (zero-order hold)
        h = params.horizon_s
        phi, gam = zoh(A, np.hstack([B, G]), h)
        self._s_phi = S @ phi
        self._s_gu = float(S @ gam[:, 0])
        self._s_gw = S @ gam[:, 1:]
        # (80) per step: (nb2 + rho) u_ad^2 + lin u_ad with lin = 2 nb^T ng w, written per channel
        self._quad = float(self._nb @ self._nb) + params.regularization
        self._lin_w = tuple(float(2.0 * (self._nb @ self._ng[:, j])) for j in range(q))
        self._last = QpResult(0.0, 0.0, "not run", False)

    @property
    def params(self) -> DisturbanceQpParams:
        return self._params

    @property
    def coefficients(self) -> QpCoefficients:
        """The per-step sums' fixed numbers (copies): what a compiled twin of :meth:`solve` needs."""
        return QpCoefficients(quad=self._quad, lin_w=self._lin_w, actuator_a_per_s=self._a,
                              actuator_b_per_s=self._b, rudder_index=self._iu, x_eq=self._x_eq.copy(),
                              s_phi=self._s_phi.copy(), s_gw=self._s_gw.copy())

    @property
    def input_effect(self) -> float:
        """c1 of the exact solve: S Gamma_u, the change of the predicted constrained state per unit u_ad."""
        return self._s_gu

    def reset(self) -> None:
        """Forget the last result (the solve itself keeps no state)."""
        self._last = QpResult(0.0, 0.0, "not run", False)

    def equilibrium(self, w_estimate: np.ndarray) -> np.ndarray:
        """x_eq: the state the disturbance estimate forces with the pinned states at zero."""
        return self._x_eq @ np.asarray(w_estimate, dtype=float).reshape(-1)

    def box(self, u_normal: float, theta: float) -> tuple[float, float]:
        """Bounds on u_ad from (82) and the rate window of (43)-(45)."""
        p = self._params
        lo = max(-p.rudder_limit_rad - u_normal, (self._a * theta - p.rate_limit_rad_s) / self._b - u_normal)
        hi = min(p.rudder_limit_rad - u_normal, (self._a * theta + p.rate_limit_rad_s) / self._b - u_normal)
        return lo, hi

    def solve(self, x: np.ndarray, u_normal: float, w_estimate: np.ndarray) -> QpResult:
        """u_ad for the measured augmented state ``x``, normal command and estimate.

        Raises
        ------
        ValueError
            Non-finite arguments.
        """
        xv = np.asarray(x, dtype=float).reshape(-1)
        wv = np.asarray(w_estimate, dtype=float).reshape(-1)
        if not (np.isfinite(xv).all() and np.isfinite(wv).all() and math.isfinite(u_normal)):
            raise ValueError("disturbance QP got a non-finite state, command or estimate")
        lin = 0.0
        for j, g in enumerate(self._lin_w):
            lin += g * float(wv[j])
        p = self._params
        if not p.constrained:
            u = -lin / (2.0 * self._quad)
            self._last = QpResult(u, 0.0, "unconstrained", False)
            return self._last
        lo, hi = self.box(u_normal, float(xv[self._iu]))
        empty = lo > hi
        if empty:  # the rate window and the amplitude box do not meet: stay as close as allowed
            lo = hi = 0.5 * (lo + hi)
        c0 = self.predicted_constrained_state(xv, u_normal, wv)
        sol = solve_slack_qp(self._quad, lin, p.slack_weight, p.slack_weight, c0, self._s_gu, p.state_limit, lo, hi)
        self._last = QpResult(sol.u, sol.slack, sol.status, empty)
        return self._last

    def predicted_constrained_state(self, x: np.ndarray, u_normal: float, w_estimate: np.ndarray) -> float:
        """S x(t+h) with u_ad = 0: S Phi x + S Gamma_u u + S Gamma_w w, summed term by term in index order."""
        c0 = 0.0
        for i in range(self._s_phi.shape[0]):
            c0 += float(self._s_phi[i]) * float(x[i])
        c0 += self._s_gu * u_normal
        for j in range(self._s_gw.shape[0]):
            c0 += float(self._s_gw[j]) * float(w_estimate[j])
        return c0

    def diagnostics(self) -> Mapping[str, object]:
        r = self._last
        return {"u_ad": r.u_ad, "slack": r.slack, "status": r.status, "box_empty": r.box_empty}
