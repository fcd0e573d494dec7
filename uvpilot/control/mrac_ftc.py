"""Direct adaptive fault-tolerant tracking with mu-modification (thesis 5.1.2, 5.2.2, Theorem 12).

The plant is the integral-augmented model (233), ``x_a = [int (r - C x); x]``,

    x_a' = A_a x_a + B_a u + G_a r,     u = (I - sigma) v + sigma u_bar                (233)-(235)

with stuck actuators ``sigma`` (234) and the amplitude limit ``u = u_max sat(v / u_max)`` (238).
The law (sign convention of the project: ``u = K x``, K is m x n_a):

    u_ad = K_s x_a + K_ad1 r + K_ad2                                                  (247)
    u_ac = (u_ad + mu v_max sat(u_ad / v_max)) / (1 + mu),  v_max = u_max - dv       (246), (248)
    u    = u_max sat(u_ac / u_max),  du = u - u_ad                                   (238), (249)
    x_m' = A_m x_m + G_a r + B_a K_m du,   A_m = A_a + B_a K_s0                       (251')
    e = x_a - x_m
    K_s'   = -B_a^T P e x_a^T Gamma_s,   K_ad1' = -gamma_1 B_a^T P e r^T,
    K_ad2' = -gamma_2 B_a^T P e,         K_m'   =  gamma_3 B_a^T P e du^T            (254')
    A_m^T P + P A_m = -Q                                                              (255)

K_s0 is the LQR gain of the healthy augmented model (Remark 15) and the estimates start at
the healthy ideal values (K_s = K_s0, K_ad1 = 0, K_ad2 = 0, K_m = I). With the matching
conditions (252') ``B_a Lambda K_s* = B_a K_s0``, ``B_a Lambda K_ad1* = 0``,
``B_a Lambda K_ad2* = -B_a sigma u_bar``, ``K_m* = Lambda`` (Lambda = I - sigma) the error obeys

    e' = A_m e + B_a Lambda (Kt_s x_a + Kt_ad1 r + Kt_ad2) - B_a Kt_m du,   Kt = K_hat - K*

and V = e^T P e + sum_i lambda_i (Kt_s,i Gamma_s^-1 Kt_s,i^T + Kt_ad1,i^2 / gamma_1 + Kt_ad2,i^2 /
gamma_2) + ||Kt_m||_F^2 / gamma_3 has V' = -e^T Q e (259), saturated or not: the modified
reference model absorbs the control deficiency. The classic direct adaptive FTC
(``mu_modification=False``) has no K_m and no virtual bound: the deficiency du enters e'
through B_a Lambda du unopposed whenever an actuator saturates.

Deviations (docs/thesis-deviations.md, "Fixed-wing inner loop"): the modification of the
reference model enters through B_a (the printed ``B_m K_m = B_a (I - sigma)`` cannot hold:
B_m = G_a acts only on the integrator states, B_a only on the plant's); K_m is m x m and
estimates I - sigma, so its law is the transpose of (254)'s with the sign that cancels the
cross term; K_s multiplies x_a (as in u_ad), not x. Lavretsky and Hovakimyan (2007), "Stable
adaptation in the presence of input constraints", Systems & Control Letters 56, is the
mu-modification the thesis cites as [190]; Tao, Chen, Tang and Joshi, *Adaptive Control of
Systems with Actuator Failures* (2004), the failure-compensation matching.

Parameter projection (Remark 16): with ``gain_bound`` each estimate's distance (Frobenius)
from its initial value is kept within the bound by radial projection after each update
(Ioannou and Sun, *Robust Adaptive Control*, 1996, section 4.11.3, in discrete form), so
that an unmatched fault cannot drive the gains without limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from uvpilot.control.lpv_ftc import lqr_gain
from uvpilot.control.synthesis import augment_integral
from uvpilot.models.discretisation import zoh

__all__ = ["MracDesign", "MracParams", "DirectAdaptiveFtc", "mu_modified", "lyapunov_value"]


@dataclass(frozen=True, eq=False)
class MracDesign:
    """The fixed part of the law: the augmented model (233), K_s0, A_m and P of (255)."""

    A_a: np.ndarray
    B_a: np.ndarray
    G_a: np.ndarray
    C: np.ndarray
    K_s0: np.ndarray
    A_m: np.ndarray
    P: np.ndarray
    Q: np.ndarray

    @classmethod
    def build(cls, A: ArrayLike, B: ArrayLike, C: ArrayLike, Q_lqr: ArrayLike, R_lqr: ArrayLike,
              Q_lyap: ArrayLike | None = None) -> "MracDesign":
        """(233) from (A, B, C); K_s0 the LQR gain on it (Remark 15); P from (255) (Q = I by default)."""
        A_a, B_a, G_a, _ = augment_integral(A, B, None, C)
        K_s0 = lqr_gain(A_a, B_a, Q_lqr, R_lqr)
        A_m = A_a + B_a @ K_s0
        n_a = A_a.shape[0]
        Q = np.eye(n_a) if Q_lyap is None else np.asarray(Q_lyap, dtype=float)
        P = scipy.linalg.solve_continuous_lyapunov(A_m.T, -Q)
        P = 0.5 * (P + P.T)
        if np.linalg.eigvalsh(P).min() <= 0:
            raise ValueError("the Lyapunov equation (255) has no positive definite solution: A_m is not Hurwitz")
        return cls(A_a, B_a, G_a, np.asarray(C, dtype=float).reshape(G_a.shape[1], -1), K_s0, A_m, P, Q)

    @classmethod
    def with_gain(cls, A: ArrayLike, B: ArrayLike, C: ArrayLike, K_s0: ArrayLike,
                  Q_lyap: ArrayLike | None = None) -> "MracDesign":
        """(233) from (A, B, C) with a given baseline gain K_s0 (``u = K_s0 x_a``), P from (255)."""
        A_a, B_a, G_a, _ = augment_integral(A, B, None, C)
        K_s0 = np.array(K_s0, dtype=float)
        if K_s0.shape != B_a.T.shape:
            raise ValueError(f"K_s0 must be {B_a.shape[1]} x {A_a.shape[0]}, got shape {K_s0.shape}")
        A_m = A_a + B_a @ K_s0
        n_a = A_a.shape[0]
        Q = np.eye(n_a) if Q_lyap is None else np.asarray(Q_lyap, dtype=float)
        if np.linalg.eigvals(A_m).real.max() >= 0:
            raise ValueError("A_a + B_a K_s0 is not Hurwitz: the Lyapunov equation (255) has no solution P > 0")
        P = scipy.linalg.solve_continuous_lyapunov(A_m.T, -Q)
        P = 0.5 * (P + P.T)
        return cls(A_a, B_a, G_a, np.asarray(C, dtype=float).reshape(G_a.shape[1], -1), K_s0, A_m, P, Q)

    @property
    def n_inputs(self) -> int:
        return self.B_a.shape[1]


@dataclass(frozen=True)
class MracParams:
    """Adaptation rates (Gamma_s = gamma_s I), mu, the limits u_max and margins dv per input, projection."""

    u_max: tuple[float, ...]
    delta_v: tuple[float, ...]
    gamma_s: float = 1.0
    gamma_1: float = 1.0
    gamma_2: float = 1.0
    gamma_3: float = 1.0
    mu: float = 1.0
    mu_modification: bool = True
    gain_bound: float | None = None

    def __post_init__(self) -> None:
        if len(self.u_max) != len(self.delta_v):
            raise ValueError(f"u_max and delta_v need one entry per input, got {len(self.u_max)} and "
                             f"{len(self.delta_v)}")
        for i, (um, dv) in enumerate(zip(self.u_max, self.delta_v)):
            if not (math.isfinite(um) and um > 0):
                raise ValueError(f"u_max[{i}] must be a finite number > 0, got {um!r}")
            if not (math.isfinite(dv) and 0 <= dv < um):
                raise ValueError(f"delta_v[{i}] must be in [0, u_max[{i}]) (246), got {dv!r}")
        for name in ("gamma_s", "gamma_1", "gamma_2", "gamma_3"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        if not (math.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"mu must be a finite number >= 0 (248), got {self.mu!r}")
        if self.gain_bound is not None and not (math.isfinite(self.gain_bound) and self.gain_bound > 0):
            raise ValueError(f"gain_bound must be a finite number > 0 or None, got {self.gain_bound!r}")


def mu_modified(u_ad: np.ndarray, v_max: np.ndarray, mu: float) -> np.ndarray:
    """(248): ``(u_ad + mu v_max sat(u_ad / v_max)) / (1 + mu)``, elementwise."""
    return (u_ad + mu * np.clip(u_ad, -v_max, v_max)) / (1.0 + mu)


def lyapunov_value(design: MracDesign, params: MracParams, e: np.ndarray, gains: dict[str, np.ndarray],
                   ideal: dict[str, np.ndarray], effectiveness: np.ndarray) -> float:
    """(257) in the form of this module's docstring: for checking V' <= 0 on a trajectory.

    ``gains`` and ``ideal`` hold ``K_s``, ``K_ad1``, ``K_ad2`` (and ``K_m``) as estimates and as the
    matching values; ``effectiveness`` is the diagonal of Lambda = I - sigma.
    """
    lam = np.asarray(effectiveness, dtype=float)
    V = float(e @ design.P @ e)
    dks = gains["K_s"] - ideal["K_s"]
    d1 = gains["K_ad1"] - ideal["K_ad1"]
    d2 = gains["K_ad2"] - ideal["K_ad2"]
    V += float(np.sum(lam * np.sum(dks * dks, axis=1)) / params.gamma_s)
    V += float(np.sum(lam * np.sum(d1 * d1, axis=1)) / params.gamma_1)
    V += float(np.sum(lam * d2 * d2) / params.gamma_2)
    if params.mu_modification:
        dm = gains["K_m"] - ideal["K_m"]
        V += float(np.sum(dm * dm) / params.gamma_3)
    return V


class DirectAdaptiveFtc:
    """(246)-(255): measured plant state x and reference r -> actuator command u (within u_max)."""

    def __init__(self, design: MracDesign, params: MracParams) -> None:
        m = design.n_inputs
        if len(params.u_max) != m:
            raise ValueError(f"the design has {m} inputs; params give limits for {len(params.u_max)}")
        self.design = design
        self.params = params
        self._u_max = np.asarray(params.u_max, dtype=float)
        self._v_max = self._u_max - np.asarray(params.delta_v, dtype=float)
        q = design.G_a.shape[1]
        self._q = q
        self._dt_s = -1.0
        self.reset()

    def reset(self) -> None:
        """Integrals and reference model to rest, estimates to their healthy ideal values."""
        d = self.design
        m = d.B_a.shape[1]
        self._z = np.zeros(self._q)
        self._x_m: np.ndarray | None = None
        self.K_s = d.K_s0.copy()
        self.K_ad1 = np.zeros((m, self._q))
        self.K_ad2 = np.zeros(m)
        self.K_m = np.eye(m)
        self._initial = {"K_s": d.K_s0.copy(), "K_ad1": np.zeros((m, self._q)), "K_ad2": np.zeros(m),
                         "K_m": np.eye(m)}

    def gains(self) -> dict[str, np.ndarray]:
        """The present estimates (copies)."""
        return {"K_s": self.K_s.copy(), "K_ad1": self.K_ad1.copy(), "K_ad2": self.K_ad2.copy(),
                "K_m": self.K_m.copy()}

    @property
    def reference_state(self) -> np.ndarray | None:
        return None if self._x_m is None else self._x_m.copy()

    def augmented_state(self, x: np.ndarray) -> np.ndarray:
        return np.concatenate((self._z, x))

    def _project(self, name: str, value: np.ndarray) -> np.ndarray:
        bound = self.params.gain_bound
        if bound is None:
            return value
        d = value - self._initial[name]
        norm = float(np.linalg.norm(d))
        return value if norm <= bound else self._initial[name] + d * (bound / norm)

    def shift_reference(self, delta: ArrayLike) -> None:
        """Move the reference model by ``delta`` (augmented coordinates) when the plant's coordinates move.

        A law that measures a state from a moving origin (the fixed-wing's heading from the course
        command) calls this with the jump of that origin, so that a change of coordinates is not
        taken for a tracking error e.
        """
        if self._x_m is not None:
            self._x_m = self._x_m + np.asarray(delta, dtype=float).reshape(self._x_m.shape)

    def step(self, dt_s: float, x: ArrayLike, r: ArrayLike,
             hold_integrals: bool = False) -> tuple[np.ndarray, dict[str, float]]:
        """The command held over the next ``dt_s``; then integrals, estimates and reference model advance.

        ``hold_integrals``: the integrals of (233) do not advance over this step (conditional
        integration by the caller, e.g. while its tracking error is clipped).
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        d, p = self.design, self.params
        x = np.asarray(x, dtype=float)
        r = np.asarray(r, dtype=float).reshape(self._q)
        x_a = self.augmented_state(x)
        if self._x_m is None:
            self._x_m = x_a.copy()
        u_ad = self.K_s @ x_a + self.K_ad1 @ r + self.K_ad2                       # (247)
        u_ac = mu_modified(u_ad, self._v_max, p.mu) if p.mu_modification else u_ad  # (248)
        u = np.clip(u_ac, -self._u_max, self._u_max)                              # (238)
        du = u - u_ad                                                              # (249)
        e = x_a - self._x_m
        bpe = d.B_a.T @ (d.P @ e)
        # (254'), forward Euler over the step
        self.K_s = self._project("K_s", self.K_s - dt_s * p.gamma_s * np.outer(bpe, x_a))
        self.K_ad1 = self._project("K_ad1", self.K_ad1 - dt_s * p.gamma_1 * np.outer(bpe, r))
        self.K_ad2 = self._project("K_ad2", self.K_ad2 - dt_s * p.gamma_2 * bpe)
        if p.mu_modification:
            self.K_m = self._project("K_m", self.K_m + dt_s * p.gamma_3 * np.outer(bpe, du))
            drive = d.B_a @ (self.K_m @ du)
        else:
            drive = np.zeros_like(x_a)
        # (251'): the reference model over the step with r and the deficiency held
        if dt_s != self._dt_s:
            self._Ad, self._Bd = zoh(d.A_m, np.eye(d.A_m.shape[0]), dt_s)
            self._dt_s = dt_s
        self._x_m = self._Ad @ self._x_m + self._Bd @ (d.G_a @ r + drive)
        if not hold_integrals:
            self._z = self._z + dt_s * (r - d.C @ x)                              # (233)'s integrals
        diag = {"e_norm": float(np.linalg.norm(e)), "deficiency_norm": float(np.linalg.norm(du)),
                "saturated": float(np.any(np.abs(u_ac) > self._u_max))}
        diag.update({f"du_{i}": float(v) for i, v in enumerate(du)})
        return u, diag
