"""Adaptive disturbance observer (63), (67) and its time-varying correction (75), (79).

For a system x' = A x + B u + G w (+ E_ref y_ref, known) with every state measured,
the observer (63)

    xh' = A xh + B u + G wh + L (xh - x)

gives the error e = xh - x the dynamics (64) e' = A_L e + G (wh - w), A_L = A + L.
With P solving the Lyapunov equation (66) P A_L + A_L^T P = -Q, the adaptive law (67)

    wh' = Proj_[w_lo, w_hi] { -Gamma G^T P e }

makes V = e^T P e + (wh - w)^T Gamma^-1 (wh - w) non-increasing for a constant w
(Theorem 3); Proj stops an estimate at its bound when the law pushes it outwards
(Ioannou & Sun 1996, sec. 4.11). That estimate is a pure integral of e (74), so it lags
a time-varying w. The correction of Theorem 4 integrates the matrix Riccati equation (75)

    L0' = -(L0 A_L + L0 G L0 + Gamma G^T P)

and reports wc = wh - L0 e (79). Its stable equilibrium is close to L0 = -G^+ A_L, for
which wc = wh - G^+ (A_L e) is the quasi-static inversion of (64): wc follows w within
the observer's own time constant instead of the adaptation's.

Choices of ours (reported as deviations): the gain k of (67) is a diagonal matrix
Gamma, one gain per disturbance channel, because the channels of (41) differ by the
ratio of the inertias; L is chosen so that A_L = -lambda I; L0 starts at -G^+ A_L, in
the basin of the stable equilibrium (from L0 = 0 the Riccati flow diverges).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from uvpilot.errors import SynthesisError
from uvpilot.models.discretisation import zoh

__all__ = ["DisturbanceObserverParams", "DisturbanceObserver", "ObserverMatrices", "project_rate"]


@dataclass(frozen=True)
class DisturbanceObserverParams:
    """Parameters of (63), (67) and (75).

    Attributes
    ----------
    observer_rate_per_s:
        lambda > 0: the observer gain is L = -A - lambda I, so A_L = -lambda I.
    adaptation_gain:
        Diagonal of Gamma (the k of (67)), one entry > 0 per disturbance channel.
    lower, upper:
        Projection box [w_lo, w_hi] of (67), one entry per channel, lower < upper.
    time_varying:
        True: also integrate (75) and report wc of (79); False: wc = wh (Theorem 3 only).
    """

    observer_rate_per_s: float
    adaptation_gain: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    time_varying: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.observer_rate_per_s) and self.observer_rate_per_s > 0):
            raise ValueError(f"observer_rate_per_s must be a finite number > 0, got {self.observer_rate_per_s!r}")
        n = len(self.adaptation_gain)
        if n == 0 or len(self.lower) != n or len(self.upper) != n:
            raise ValueError("adaptation_gain, lower and upper need one entry per disturbance channel")
        for k in self.adaptation_gain:
            if not (math.isfinite(k) and k > 0):
                raise ValueError(f"adaptation gains must be finite and > 0, got {self.adaptation_gain!r}")
        for lo, hi in zip(self.lower, self.upper):
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ValueError(f"projection box needs finite lower < upper, got {self.lower!r}, {self.upper!r}")


def project_rate(rate: np.ndarray, estimate: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """The projection of (67), channel by channel.

    A channel's rate is set to 0 when its estimate is at (or beyond) the lower bound
    and the rate is <= 0, or at (or beyond) the upper bound and the rate is >= 0.
    """
    out = np.array(rate, dtype=float, copy=True)
    stop = ((estimate <= lower) & (out <= 0.0)) | ((estimate >= upper) & (out >= 0.0))
    out[stop] = 0.0
    return out


def _matrix(value: object, name: str, shape: tuple[int | None, int | None]) -> np.ndarray:
    arr = np.array(value, dtype=float, ndmin=2)
    for got, want in zip(arr.shape, shape):
        if want is not None and got != want:
            raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise SynthesisError(f"{name} has non-finite entries")
    return arr


@dataclass(frozen=True)
class ObserverMatrices:
    """The fixed matrices of a :class:`DisturbanceObserver` (copies): what a compiled twin of its step needs.

    Attributes
    ----------
    B, G:
        Input and disturbance matrices of (63).
    L, A_L:
        The observer gain of (63) and A + L.
    H, gamma:
        H = G^T P of (66) and the diagonal adaptation gain of (67).
    lower, upper:
        The projection box of (67).
    L0_init:
        The correction gain (75) starts from: -G^+ A_L.
    """

    B: np.ndarray
    G: np.ndarray
    L: np.ndarray
    A_L: np.ndarray
    H: np.ndarray
    gamma: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    L0_init: np.ndarray


class DisturbanceObserver:
    """Adaptive observer (63) with the projected law (67) and, optionally, (75)/(79).

    Parameters
    ----------
    A, B, G:
        n x n, n x m and n x q matrices of the (augmented) model.
    params:
        Gains, projection box and whether to apply the time-varying correction.
    E_ref:
        n x p matrix of a known reference input (None: no reference input).
    Q:
        Right-hand side of the Lyapunov equation (66); identity when None.

    Notes
    -----
    :meth:`step` propagates the state estimate exactly over the last interval
    (zero-order hold of measurement, input and estimate, through expm), the adaptive
    law by Euler with the projection and a final clip to the box, and (75) by one RK4
    step.
    """

    def __init__(
        self,
        A: object,
        B: object,
        G: object,
        params: DisturbanceObserverParams,
        E_ref: object | None = None,
        Q: object | None = None,
    ) -> None:
        self._A = _matrix(A, "A", (None, None))
        n = self._A.shape[0]
        if self._A.shape != (n, n):
            raise ValueError(f"A must be square, got {self._A.shape}")
        self._B = _matrix(B, "B", (n, None))
        self._G = _matrix(G, "G", (n, None))
        q = self._G.shape[1]
        if len(params.adaptation_gain) != q:
            raise ValueError(f"params have {len(params.adaptation_gain)} channels, G has {q} columns")
        if np.linalg.matrix_rank(self._G) < q:
            raise SynthesisError("G has dependent columns: the disturbance channels cannot be told apart")
        self._E = np.zeros((n, 1)) if E_ref is None else _matrix(E_ref, "E_ref", (n, None))
        self._params = params
        lam = params.observer_rate_per_s
        self._L = -self._A - lam * np.eye(n)
        self._AL = self._A + self._L
        Qm = np.eye(n) if Q is None else _matrix(Q, "Q", (n, n))
        # (66): P A_L + A_L^T P = -Q
        self._P = scipy.linalg.solve_continuous_lyapunov(self._AL.T, -Qm)
        self._gamma = np.diag(np.asarray(params.adaptation_gain, dtype=float))
        self._H = self._G.T @ self._P  # (66): H = G^T P
        self._lo = np.asarray(params.lower, dtype=float)
        self._hi = np.asarray(params.upper, dtype=float)
        self._L0_init = -np.linalg.pinv(self._G) @ self._AL
        self._dt_cache: tuple[float, np.ndarray, np.ndarray] | None = None
        self.reset()

    @property
    def params(self) -> DisturbanceObserverParams:
        return self._params

    @property
    def L(self) -> np.ndarray:
        """Observer gain of (63)."""
        return self._L.copy()

    @property
    def P(self) -> np.ndarray:
        """Solution of (66)."""
        return self._P.copy()

    @property
    def L0(self) -> np.ndarray:
        """Current correction gain of (75)."""
        return self._L0.copy()

    @property
    def matrices(self) -> ObserverMatrices:
        """The fixed matrices of (63)-(79), copied."""
        return ObserverMatrices(B=self._B.copy(), G=self._G.copy(), L=self._L.copy(), A_L=self._AL.copy(),
                                H=self._H.copy(), gamma=self._gamma.copy(), lower=self._lo.copy(),
                                upper=self._hi.copy(), L0_init=self._L0_init.copy())

    def transition(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, Gamma) of (63) over ``dt_s``, copies of the ones :meth:`step` propagates with: e^{A_L dt} and
        its zero-order-hold input integral (B = I)."""
        phi, gam = self._discretization(float(dt_s))
        return phi.copy(), gam.copy()

    @property
    def estimate(self) -> np.ndarray:
        """wh of (67): the time-invariant estimate."""
        return self._w.copy()

    @property
    def corrected_estimate(self) -> np.ndarray:
        """wc of (79) (equal to wh when ``time_varying`` is False), clipped to the box."""
        return self._wc.copy()

    def reset(self, x0: Sequence[float] | np.ndarray | None = None) -> None:
        """Forget the past: xh = x0 (zeros when None; the next step re-initialises it from
        its measurement), wh = 0 clipped into the box, L0 = -G^+ A_L."""
        n = self._A.shape[0]
        self._xh = np.zeros(n) if x0 is None else np.array(x0, dtype=float).reshape(n)
        self._w = np.clip(np.zeros(self._G.shape[1]), self._lo, self._hi)
        self._wc = self._w.copy()
        self._L0 = self._L0_init.copy()
        self._e = np.zeros(n)
        self._x_prev: np.ndarray | None = None

    def _discretization(self, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
        if self._dt_cache is None or self._dt_cache[0] != dt_s:
            # B = I: Phi and the ZOH input integral int_0^dt e^{A_L s} ds
            phi, gam = zoh(self._AL, np.eye(self._A.shape[0]), dt_s)
            self._dt_cache = (dt_s, phi, gam)
        return self._dt_cache[1], self._dt_cache[2]

    def _riccati_rate(self, L0: np.ndarray) -> np.ndarray:
        # (75)
        return -(L0 @ self._AL + L0 @ self._G @ L0 + self._gamma @ self._H)

    def step(self, dt_s: float, x: Sequence[float] | np.ndarray, u_prev: Sequence[float] | np.ndarray | float,
             reference: Sequence[float] | np.ndarray | float = 0.0) -> np.ndarray:
        """Take the measurement at time t; return the estimate to compensate with at t.

        The state estimate is first propagated from the previous measurement over
        ``dt_s`` with the input ``u_prev`` that was applied over that interval, then
        compared with ``x`` (64), then the adaptive law (67) and the correction (75)
        advance. The first call after :meth:`reset` only initialises xh = x.

        Parameters
        ----------
        dt_s:
            Time since the previous call, > 0.
        x:
            Measured state at t.
        u_prev:
            Input applied over [t - dt_s, t] (the total command of (62)).
        reference:
            Known reference input over [t - dt_s, t].

        Returns
        -------
        numpy.ndarray
            wc of (79) (wh when ``time_varying`` is False), within the projection box.

        Raises
        ------
        ValueError
            Non-finite x, u_prev or reference, or dt_s not > 0; the observer is unchanged.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        xv = np.asarray(x, dtype=float).reshape(-1)
        uv = np.atleast_1d(np.asarray(u_prev, dtype=float)).reshape(-1)
        rv = np.atleast_1d(np.asarray(reference, dtype=float)).reshape(-1)
        if xv.shape != self._xh.shape:
            raise ValueError(f"x must have {self._xh.size} entries, got {xv.size}")
        if not (np.isfinite(xv).all() and np.isfinite(uv).all() and np.isfinite(rv).all()):
            raise ValueError("disturbance observer got a non-finite measurement or input")
        if self._x_prev is None:
            self._xh = xv.copy()
        else:
            phi, gam = self._discretization(float(dt_s))
            drive = self._B @ uv + self._G @ self._w + self._E @ rv - self._L @ self._x_prev
            self._xh = phi @ self._xh + gam @ drive  # (63)
            if self._params.time_varying:
                L0 = self._L0
                k1 = self._riccati_rate(L0)
                k2 = self._riccati_rate(L0 + 0.5 * dt_s * k1)
                k3 = self._riccati_rate(L0 + 0.5 * dt_s * k2)
                k4 = self._riccati_rate(L0 + dt_s * k3)
                L0 = L0 + dt_s / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)  # (75)
                if not np.isfinite(L0).all():
                    raise SynthesisError("the correction gain L0 of (75) diverged; lower the adaptation "
                                         "gain or raise the observer rate")
                self._L0 = L0
        self._x_prev = xv.copy()
        e = self._xh - xv  # (64)
        self._e = e
        rate = project_rate(-self._gamma @ (self._H @ e), self._w, self._lo, self._hi)  # (67)
        self._w = np.clip(self._w + dt_s * rate, self._lo, self._hi)
        if self._params.time_varying:
            self._wc = np.clip(self._w - self._L0 @ e, self._lo, self._hi)  # (79)
        else:
            self._wc = self._w.copy()
        return self._wc.copy()

    def diagnostics(self) -> Mapping[str, object]:
        """wh, wc, the last error norm and whether a channel sits on its bound."""
        return {
            "w_hat": self._w.copy(),
            "w_corrected": self._wc.copy(),
            "error_norm": float(np.linalg.norm(self._e)),
            "at_bound": bool(np.any((self._w <= self._lo) | (self._w >= self._hi))),
        }
