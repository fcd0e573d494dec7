"""Exact sampling of linear time-invariant models: zero-order hold and sampled process noise.

For ``x' = A x + B u`` with ``u`` held over ``[t, t + dt]`` (zero-order hold),

    x(t + dt) = Ad x(t) + Bd u(t),   Ad = e^{A dt},   Bd = int_0^dt e^{A s} ds B,

and both come out of one matrix exponential of the augmented matrix (Van Loan 1978,
Theorem 1; Franklin, Powell and Workman, *Digital Control of Dynamic Systems*, 3rd ed.,
section 4.3.3; Chen, *Linear System Theory and Design*, 3rd ed., (4.17)):

    exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]].

No inverse of ``A`` is taken, so singular ``A`` (integrators, ``a = 0``) is exact too.
With ``B = I`` the upper-right block is the input integral ``int_0^dt e^{A s} ds`` alone.

For white noise ``w`` of intensity ``Qc`` entering ``x' = A x + w``, the sampled process
noise covariance ``Qd = int_0^dt e^{A s} Qc e^{A^T s} ds`` follows from
``exp([[-A, Qc], [0, A^T]] dt) = [[., Ad^-1 Qd], [0, Ad^T]]`` (Van Loan 1978, Theorem 1).

References
----------
C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans.
Automatic Control 23(3), 395-404, 1978.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["zoh", "zoh_noise", "first_order_zoh"]


def _square(name: str, value: ArrayLike) -> np.ndarray:
    a = np.array(value, ndmin=2, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {a.shape}")
    return a


def _check_dt(dt_s: float) -> float:
    dt = float(dt_s)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    return dt


def zoh(A: ArrayLike, B: ArrayLike, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation ``(Ad, Bd)`` of ``x' = A x + B u`` over ``dt_s``.

    Parameters
    ----------
    A:
        State matrix, n x n.
    B:
        Input matrix, n x m (a 1-D array of length n is one input column).
    dt_s:
        Sample period, s, finite and > 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``Ad = e^{A dt}`` (n x n) and ``Bd = int_0^dt e^{A s} ds B`` (n x m), the blocks of
        ``exp([[A, B], [0, 0]] dt)`` (Van Loan 1978).
    """
    a = _square("A", A)
    b = np.asarray(B, dtype=float)
    n = a.shape[0]
    b = b.reshape(n, 1) if b.ndim == 1 else b
    if b.ndim != 2 or b.shape[0] != n:
        raise ValueError(f"B must have {n} rows like A, got shape {np.shape(B)}")
    dt = _check_dt(dt_s)
    m = b.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = a
    M[:n, n:] = b
    import scipy.linalg  # here, not at the top: uvpilot.config reaches this module, and a command that
    # only reads files (validate, check-config) need not pay for importing scipy

    E = scipy.linalg.expm(M * dt)
    return E[:n, :n], E[:n, n:]


def zoh_noise(A: ArrayLike, Qc: ArrayLike, dt_s: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Ad, Qd)`` of ``x' = A x + w``, ``E[w w^T] = Qc delta``, sampled exactly over ``dt_s``.

    ``x_{k+1} = Ad x_k + e_k`` with ``e_k ~ N(0, Qd)``, ``Ad = e^{A dt}`` and
    ``Qd = int_0^dt e^{A s} Qc e^{A^T s} ds``, from ``exp([[-A, Qc], [0, A^T]] dt)``
    (Van Loan 1978). ``Qd`` is returned symmetrised against rounding.
    """
    a = _square("A", A)
    q = _square("Qc", Qc)
    n = a.shape[0]
    if q.shape != (n, n):
        raise ValueError(f"Qc must be {n} x {n} like A, got shape {q.shape}")
    dt = _check_dt(dt_s)
    M = np.zeros((2 * n, 2 * n))
    M[:n, :n] = -a
    M[:n, n:] = q
    M[n:, n:] = a.T
    import scipy.linalg  # see zoh

    g = scipy.linalg.expm(M * dt)
    ad = g[n:, n:].T
    qd = ad @ g[:n, n:]
    return ad, 0.5 * (qd + qd.T)


def first_order_zoh(rate_per_s: float, dt_s: float) -> tuple[float, float]:
    """``(a, b)`` of the filter ``1/(s + rate)`` under zero-order hold: ``y+ = a y + b u``.

    The scalar case of :func:`zoh` with ``A = -rate``, ``B = 1``, in closed form:
    ``a = e^{-rate dt}``, ``b = (1 - a) / rate`` (``rate`` > 0).
    """
    lam = float(rate_per_s)
    if not (math.isfinite(lam) and lam > 0):
        raise ValueError(f"rate_per_s must be a finite number > 0, got {rate_per_s!r}")
    a = math.exp(-lam * _check_dt(dt_s))
    return a, (1.0 - a) / lam
