"""PD-type indirect adaptive fault estimation with projection (166).

For the state error e = x_a - x_hat_a between the plant and a target model whose
error dynamics are e' = A_st e + sum_i E_ai f~_i (163), Theorem 8 estimates each
fault amplitude with

    f_hat_i' = Proj_[f_lo_i, f_hi_i] { k_P_i Xi^T P E_ai },    Xi = e + k_D_i e'    (166)

with P = X_a^{-1} > 0 from (165). Because the derivative term integrates to a
difference, the law is applied over one sample as

    f_hat_i(k+1) = clip( f_hat_i(k) + k_P_i [ e(k)^T P E_ai dt + k_D_i (e(k) - e(k-1))^T P E_ai ] )

which is (166) integrated exactly for e piecewise linear between samples: no
numerical differentiation of e is needed. The clip to [f_lo_i, f_hi_i] is the
discrete projection operator (Ioannou & Sun 1996, sec. 4.11.3): the update that
would leave the interval is stopped at its boundary, an update pointing back
inside is applied.

References
----------
Thesis section 4.3.1, Theorem 8, equations (163)-(166), Remark 12.
P. A. Ioannou and J. Sun, Robust Adaptive Control, Prentice Hall 1996, sec. 4.11.3.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["AdaptiveFaultEstimatorParams", "AdaptiveFaultEstimator"]


def _per_channel(name: str, value: float | Sequence[float] | ArrayLike, n: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.shape != (n,):
        raise ValueError(f"{name} must be a number or {n} numbers, got shape {arr.shape}")
    return arr


@dataclass(frozen=True)
class AdaptiveFaultEstimatorParams:
    """Gains and fault intervals of (166); each is one number or one per fault channel.

    Attributes
    ----------
    k_p:
        k_P_i > 0, adaptation gain (fault unit^2 per unit of e^T P E_ai per s).
    k_d:
        k_D_i >= 0, s: weight of the derivative of e in Xi (Remark 12). 0 is the
        proportional law of Theorem 7 (144).
    lower, upper:
        The admissible fault interval [f_lo_i, f_hi_i] of the projection, lower < upper.
    """

    k_p: float | tuple[float, ...]
    k_d: float | tuple[float, ...]
    lower: float | tuple[float, ...]
    upper: float | tuple[float, ...]

    def __post_init__(self) -> None:
        for name in ("k_p", "k_d", "lower", "upper"):
            v = np.atleast_1d(np.asarray(getattr(self, name), dtype=float))
            if not np.isfinite(v).all():
                raise ValueError(f"adaptive fault estimator {name} must be finite, got {getattr(self, name)!r}")
        if np.any(np.atleast_1d(self.k_p) <= 0):
            raise ValueError(f"k_p must be > 0, got {self.k_p!r}")
        if np.any(np.atleast_1d(self.k_d) < 0):
            raise ValueError(f"k_d must be >= 0, got {self.k_d!r}")
        try:
            lo, hi = np.broadcast_arrays(np.atleast_1d(self.lower), np.atleast_1d(self.upper))
        except ValueError:
            raise ValueError(f"lower and upper must have the same length, got {self.lower!r}, {self.upper!r}") from None
        if np.any(lo >= hi):
            raise ValueError(f"need lower < upper, got lower={self.lower!r}, upper={self.upper!r}")


class AdaptiveFaultEstimator:
    """Estimate n_f fault amplitudes from the target-model state error e (166).

    Parameters
    ----------
    params:
        Gains and fault intervals.
    p_matrix:
        P = X_a^{-1}, symmetric positive definite, n_e x n_e.
    e_matrix:
        E_a, n_e x n_f: column i is how fault i enters the error dynamics (163).
    """

    def __init__(self, params: AdaptiveFaultEstimatorParams, p_matrix: np.ndarray, e_matrix: np.ndarray) -> None:
        p = np.array(p_matrix, dtype=float, ndmin=2)
        e = np.array(e_matrix, dtype=float, ndmin=2)
        if p.shape[0] != p.shape[1]:
            raise ValueError(f"p_matrix must be square, got shape {p.shape}")
        if e.shape[0] != p.shape[0]:
            if e.shape[1] == p.shape[0] and e.shape[0] == 1:
                e = e.T  # a single fault column given as a row
            else:
                raise ValueError(f"e_matrix must have {p.shape[0]} rows (one per error state), got shape {e.shape}")
        if not (np.isfinite(p).all() and np.isfinite(e).all()):
            raise ValueError("p_matrix and e_matrix must be finite")
        if not np.allclose(p, p.T, rtol=1e-9, atol=1e-12 * max(1.0, float(np.abs(p).max()))):
            raise ValueError("p_matrix must be symmetric")
        if np.linalg.eigvalsh(p).min() <= 0:
            raise ValueError("p_matrix must be positive definite")
        n_f = e.shape[1]
        self.params = params
        self._pe = p @ e  # column i is P E_ai
        self._k_p = _per_channel("k_p", params.k_p, n_f)
        self._k_d = _per_channel("k_d", params.k_d, n_f)
        self._lo = _per_channel("lower", params.lower, n_f)
        self._hi = _per_channel("upper", params.upper, n_f)
        if np.any(self._lo >= self._hi):
            raise ValueError(f"need lower < upper per channel, got {self._lo} and {self._hi}")
        self.n_error = p.shape[0]
        self.n_fault = n_f
        self.reset()

    @property
    def estimate(self) -> np.ndarray:
        """f_hat, a copy."""
        return self._f.copy()

    @property
    def last_error(self) -> np.ndarray | None:
        """e(k-1), the error of the last step (None after a reset), a copy."""
        return None if self._e_prev is None else self._e_prev.copy()

    @property
    def error_weights(self) -> np.ndarray:
        """P E_a (n_e x n_f): column i weighs the error into fault i's update (166); a copy."""
        return self._pe.copy()

    def channel_params(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(k_P, k_D, f_lo, f_hi) of (166), one value per fault channel each; copies."""
        return self._k_p.copy(), self._k_d.copy(), self._lo.copy(), self._hi.copy()

    def live_estimate(self) -> np.ndarray:
        """f_hat itself, not a copy: a compiled twin's step advances it in place. :meth:`step`, :meth:`reset`
        and :meth:`restart` replace it, so take it again after any of them."""
        return self._f

    def continue_from(self, last_error: np.ndarray) -> None:
        """Take the array ``last_error`` itself as e(k-1), unchecked: a compiled twin that advanced f_hat in
        place (:meth:`live_estimate`) hands its own e(k-1) over so, each step, at no cost. Anyone else calls
        :meth:`restart`."""
        self._e_prev = last_error

    def project(self, f: ArrayLike) -> np.ndarray:
        """``f`` (one value per fault) clipped to the projection interval [f_lo_i, f_hi_i] of (166)."""
        return np.clip(_per_channel("f", f, self.n_fault), self._lo, self._hi)

    def restart(self, estimate: ArrayLike, last_error: ArrayLike) -> None:
        """Go on from f_hat = ``estimate`` (projected) and e(k-1) = ``last_error``, as if it had stepped there:
        an estimator carried over to another model (a re-based re-design) keeps its derivative term."""
        e = np.asarray(last_error, dtype=float).reshape(-1)
        if e.shape != (self.n_error,) or not np.isfinite(e).all():
            raise ValueError(f"last_error must be {self.n_error} finite numbers, got {last_error!r}")
        self._f = self.project(estimate)
        self._e_prev = e.copy()

    def reset(self, f0: float | Sequence[float] | None = None) -> None:
        """Start from f_hat = f0 (0 by default, clipped to the interval); forget e(k-1)."""
        f = np.zeros(self.n_fault) if f0 is None else _per_channel("f0", f0, self.n_fault)
        self._f = np.clip(f, self._lo, self._hi)
        self._e_prev: np.ndarray | None = None

    def step(self, dt_s: float, error: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
        """One sample of (166) with the state error e(k); returns f_hat(k+1) and diagnostics.

        The first sample after ``reset`` has no e(k-1) and applies the proportional part only.
        """
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        e = np.asarray(error, dtype=float).reshape(-1)
        if e.shape != (self.n_error,):
            raise ValueError(f"error must have {self.n_error} entries, got shape {np.shape(error)}")
        if not np.isfinite(e).all():
            raise ValueError(f"error must be finite, got {e}")
        de = np.zeros_like(e) if self._e_prev is None else e - self._e_prev
        self._e_prev = e.copy()
        # (166): Xi^T P E_ai dt, with Xi dt = e dt + k_D de
        xi_pe = e @ self._pe * dt_s + self._k_d * (de @ self._pe)
        raw = self._f + self._k_p * xi_pe
        self._f = np.clip(raw, self._lo, self._hi)
        projected = raw != self._f
        diag = {f"f_hat_{i}": float(self._f[i]) for i in range(self.n_fault)}
        diag["projection_active"] = float(np.any(projected))
        return self._f.copy(), diag
