"""LPV adaptive fault diagnosis observer (197)-(200), regressor filter (202), finite-time law (205)-(206).

The actuator effectiveness ``l = [l_thrust, l_rudder]`` (``L_f = diag(l)`` of (11),
1 healthy) enters (178) as ``x' = A(delta) x + Phi l`` with ``Phi = B(delta) diag(u)``.
All states are measured (C = I), so the integrators of (182), known exactly, are left
out of the observer. The observer is

    x_hat' = A(delta) x_hat + Phi l_hat - K_o(delta) (x_hat - x)                   (197)

with vertex gains ``K_oi = T^-1 F_i`` from ``A_i'T + T A_i - F_i - F_i' <= -2 alpha T``
(the continuous-time form of (200)). The regressor filter (202) runs on filtered,
measurable signals: with ``H = 1/(s + k_f)``, ``y_f = x - k_f xi - H[A x] = H[Phi] l``,
so ``M`` and ``N = M l`` are built without knowing ``l``. The law

    l_hat' = -Gamma [Phi' P e + M W1 N~/|N~| + M W2 N~],   N~ = M l_hat - N           (205)-(206)

converges in finite time once M is positive definite; ``l_hat`` is projected onto its bounds.

References
----------
J. Na, M. N. Mahyuddin, G. Herrmann, X. Ren, P. Barber, "Robust adaptive finite-time
parameter estimation and control for robotic systems", IJRNC 25(16), 2015.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.synthesis import schedule_gain
from uvpilot.errors import SynthesisError
from uvpilot.models.discretisation import first_order_zoh

__all__ = ["LpvFaultObserverParams", "observer_vertex_gains", "LpvFaultObserver", "LpvFaultObserverState"]


def observer_vertex_gains(A: ArrayLike, decay_per_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Observer gains ``K_oi`` (C = I) and the common Lyapunov matrix T of (200).

    Kept here: :mod:`uvpilot.control.synthesis` has no observer (dual, common-T) vertex LMI.

    Solves ``A_i'T + T A_i - F_i - F_i' <= -2 alpha T``, ``T >= I`` with the smallest
    ``sum |F_i|``; returns ``(K_o stacked (N, n, n), T)``.
    """
    import cvxpy as cp

    A = np.asarray(A, dtype=float)
    if A.ndim != 3 or A.shape[1] != A.shape[2] or not np.isfinite(A).all():
        raise ValueError("A must be a finite (N, n, n) stack")
    N, n, _ = A.shape
    T = cp.Variable((n, n), symmetric=True)
    F = [cp.Variable((n, n)) for _ in range(N)]
    cons = [T >> np.eye(n)]
    for i in range(N):
        L = A[i].T @ T + T @ A[i] - F[i] - F[i].T + 2 * decay_per_s * T
        cons.append((L + L.T) / 2 << 0)
    prob = cp.Problem(cp.Minimize(sum(cp.norm(Fi, "fro") for Fi in F) + cp.trace(T)), cons)
    prob.solve(solver="CLARABEL")
    if prob.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or T.value is None:
        raise SynthesisError(f"observer LMI (200) infeasible ({prob.status})")
    Tv = (T.value + T.value.T) / 2
    K = np.array([np.linalg.solve(Tv, Fi.value) for Fi in F])
    for i in range(N):
        if np.max(np.linalg.eigvals(A[i] - K[i]).real) >= 0:
            raise SynthesisError(f"observer error dynamics not Hurwitz at vertex {i}")
    return K, Tv


@dataclass(frozen=True)
class LpvFaultObserverParams:
    """Tuning of :class:`LpvFaultObserver`.

    Attributes
    ----------
    filter_rate_per_s:
        ``k_f`` of the signal filter ``1/(s + k_f)``.
    forgetting_per_s:
        ``k_FF`` of (202).
    gamma:
        Learning rates Gamma (one per actuator).
    omega1, omega2:
        ``omega_f1``, ``omega_f2`` of (206) (Omega = I).
    boundary:
        Width of the layer that smooths ``N~/|N~|`` (avoids chattering at a fixed step).
    bounds:
        Projection interval of each effectiveness.
    """

    filter_rate_per_s: float = 5.0
    forgetting_per_s: float = 1.0
    gamma: tuple[float, float] = (1e4, 1e4)
    omega1: float = 0.02
    omega2: float = 50.0
    boundary: float = 1e-4
    bounds: tuple[float, float] = (0.05, 1.0)

    def __post_init__(self) -> None:
        for name in ("filter_rate_per_s", "forgetting_per_s", "omega1", "omega2", "boundary"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if len(self.gamma) != 2 or not all(math.isfinite(g) and g > 0 for g in self.gamma):
            raise ValueError("gamma must be two finite numbers > 0")
        if not 0 <= self.bounds[0] < self.bounds[1]:
            raise ValueError("bounds must satisfy 0 <= low < high")


@dataclass(frozen=True)
class LpvFaultObserverState:
    """What an :class:`LpvFaultObserver` carries from step to step: the effectiveness estimate, the state
    estimate (None before the first step), the filters of (202) (xi, Phi_f, A x_f) and the least-squares sums
    M, N of (204)."""

    effectiveness: np.ndarray
    x_hat: np.ndarray | None
    xi: np.ndarray
    phi_f: np.ndarray
    ax_f: np.ndarray
    M: np.ndarray
    N: np.ndarray


class LpvFaultObserver:
    """Estimate of the actuator effectiveness from (197)-(206).

    Parameters
    ----------
    params:
        Tuning.
    matrices:
        ``delta -> (A, B)`` of the healthy model (178) (``LpvUsvModel.matrices``).
    vertex_A:
        ``A`` at each vertex of the scheduling box (for the gains of (198), (200)).
    weights:
        ``delta -> mu`` of (194), matching ``vertex_A``.
    decay_per_s:
        Decay rate of the observer error (200).
    """

    def __init__(self, params: LpvFaultObserverParams, matrices: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
                 vertex_A: ArrayLike, weights: Callable[[np.ndarray], np.ndarray], decay_per_s: float = 2.0) -> None:
        self.params = params
        self._matrices = matrices
        self._weights = weights
        self.K_o, self.T = observer_vertex_gains(vertex_A, decay_per_s)
        self.reset()

    @property
    def weights(self) -> Callable[[np.ndarray], np.ndarray]:
        """``delta -> mu`` of (194) the gains are scheduled with (a bound method compares equal to the same
        object's)."""
        return self._weights

    def reset(self) -> None:
        self.effectiveness = np.ones(2)
        self._xhat: np.ndarray | None = None
        self._xi = np.zeros(3)
        self._Phi_f = np.zeros((3, 2))
        self._Ax_f = np.zeros(3)
        self.M = np.zeros((2, 2))
        self.N = np.zeros(2)

    def state(self) -> LpvFaultObserverState:
        """The state carried to the next step (copies)."""
        return LpvFaultObserverState(effectiveness=self.effectiveness.copy(),
                                     x_hat=None if self._xhat is None else self._xhat.copy(), xi=self._xi.copy(),
                                     phi_f=self._Phi_f.copy(), ax_f=self._Ax_f.copy(), M=self.M.copy(), N=self.N.copy())

    def restore(self, state: LpvFaultObserverState) -> None:
        """Carry on from ``state`` (a compiled twin's, or one :meth:`state` returned), copied."""
        self.effectiveness = np.array(state.effectiveness, dtype=float)
        self._xhat = None if state.x_hat is None else np.array(state.x_hat, dtype=float)
        self._xi = np.array(state.xi, dtype=float)
        self._Phi_f = np.array(state.phi_f, dtype=float)
        self._Ax_f = np.array(state.ax_f, dtype=float)
        self.M = np.array(state.M, dtype=float)
        self.N = np.array(state.N, dtype=float)

    def step(self, dt_s: float, x: ArrayLike, u_applied: ArrayLike, delta: ArrayLike
             ) -> tuple[np.ndarray, dict[str, Any]]:
        """Advance by ``dt_s``; ``u_applied`` is the commanded ``[tau, theta]`` sent to the actuators.

        Returns the effectiveness estimate and diagnostics (``residual`` x_hat - x,
        ``M``, ``fallback``). NaN inputs leave everything unchanged and set ``fallback``.
        """
        x = np.asarray(x, dtype=float).reshape(3)
        u = np.asarray(u_applied, dtype=float).reshape(2)
        d = np.asarray(delta, dtype=float)
        if not (np.isfinite(x).all() and np.isfinite(u).all() and np.isfinite(d).all()
                and math.isfinite(dt_s) and dt_s > 0):
            return self.effectiveness.copy(), {"residual": np.full(3, np.nan), "M": self.M.copy(), "fallback": True}
        p = self.params
        if self._xhat is None:
            self._xhat = x.copy()
            self._xi = x / p.filter_rate_per_s
        A, B = self._matrices(d)
        mu = self._weights(d)
        K_o = schedule_gain(self.K_o, mu)  # (198)
        Phi = B * u  # B diag(u)
        e = self._xhat - x
        # (202) on measurable filtered signals: y_f = H[Phi] l
        y_f = x - p.filter_rate_per_s * self._xi - self._Ax_f
        Nt = self.M @ self.effectiveness - self.N
        nrm = max(float(np.linalg.norm(Nt)), p.boundary)
        R = self.M @ (p.omega1 * Nt / nrm) + self.M @ (p.omega2 * Nt)  # (206)
        dl = -np.asarray(p.gamma) * (Phi.T @ self.T @ e + R)  # (205)
        lo, hi = p.bounds
        l_new = self.effectiveness + dt_s * dl
        self.effectiveness = np.clip(l_new, lo, hi)
        # observer (197), forward Euler at the step
        self._xhat = self._xhat + dt_s * (A @ self._xhat + Phi @ self.effectiveness - K_o @ e)
        # (202) with y_f and H[Phi] taken at the same instant, then the filters (exact zero-order hold)
        c = math.exp(-p.forgetting_per_s * dt_s)
        self.M = c * self.M + (1 - c) * (self._Phi_f.T @ self._Phi_f)
        self.N = c * self.N + (1 - c) * (self._Phi_f.T @ y_f)
        a, b = first_order_zoh(p.filter_rate_per_s, dt_s)
        self._xi = a * self._xi + b * x
        self._Ax_f = a * self._Ax_f + b * (A @ x)
        self._Phi_f = a * self._Phi_f + b * Phi
        return self.effectiveness.copy(), {"residual": e, "M": self.M.copy(), "fallback": False}
