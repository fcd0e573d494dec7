"""Scalar helpers that reproduce CPython's float semantics inside compiled code.

``py_min``/``py_max`` are the builtins' choice for two floats (the first argument unless the second
is strictly smaller/larger, which decides the sign of a zero); ``py_hypot`` is CPython 3.11's
``math.hypot`` of two floats (its lossless scaling, Dekker products and differential correction),
which differs in the last bit from the C library's ``hypot`` numba would call; ``wrap_pi`` is
:func:`uvpilot.control.angles.wrap_pi`; ``f32`` the float32 rounding of a MAVLink field.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit

__all__ = ["py_min", "py_max", "py_hypot", "wrap_pi", "clip", "f32"]

_DBL_MIN = 2.2250738585072014e-308


@njit(cache=True)
def py_min(a: float, b: float) -> float:
    """``min(a, b)`` as Python picks it."""
    return b if b < a else a


@njit(cache=True)
def py_max(a: float, b: float) -> float:
    """``max(a, b)`` as Python picks it."""
    return b if b > a else a


@njit(cache=True)
def clip(x: float, lo: float, hi: float) -> float:
    """:func:`uvpilot.models.actuator._clip`."""
    return lo if x < lo else hi if x > hi else x


@njit(cache=True)
def wrap_pi(angle_rad: float) -> float:
    """:func:`uvpilot.control.angles.wrap_pi`: wrap to [-pi, pi) with Python's float modulo."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True)
def f32(x: float) -> float:
    """:func:`uvpilot.models.signals.to_f32`: the nearest float32."""
    return float(np.float32(x))


@njit(cache=True)
def _split(x: float) -> tuple[float, float]:
    t = x * 134217729.0  # Veltkamp: 2**27 + 1
    hi = t - (t - x)
    return hi, x - hi


@njit(cache=True)
def _mul(x: float, y: float) -> tuple[float, float]:
    """Dekker's exact product: x y = hi + lo."""
    xh, xl = _split(x)
    yh, yl = _split(y)
    p = xh * yh
    q = xh * yl + xl * yh
    z = p + q
    zz = p - z + q + xl * yl
    return z, zz


@njit(cache=True)
def _norm(x: float, y: float, m: float) -> float:
    """CPython's ``vector_norm`` for two finite coordinates no larger than ``m`` > 0."""
    _, max_e = math.frexp(m)
    if max_e < -1023:
        return _DBL_MIN * _norm(x / _DBL_MIN, y / _DBL_MIN, m / _DBL_MIN)
    scale = math.ldexp(1.0, -max_e)
    csum = 1.0
    frac1 = 0.0
    frac2 = 0.0
    for v in (x, y):
        v = v * scale
        p_hi, p_lo = _mul(v, v)
        s_hi = csum + p_hi
        s_lo = p_hi - (s_hi - csum)
        csum = s_hi
        frac1 += p_lo
        frac2 += s_lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    p_hi, p_lo = _mul(-h, h)
    s_hi = csum + p_hi
    s_lo = p_hi - (s_hi - csum)
    csum = s_hi
    frac1 += p_lo
    frac2 += s_lo
    v = csum - 1.0 + (frac1 + frac2)
    h += v / (2.0 * h)
    return h / scale


@njit(cache=True)
def py_hypot(x: float, y: float) -> float:
    """``math.hypot(x, y)`` of CPython 3.11, bit for bit."""
    ax = abs(x)
    ay = abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    m = ax if ax > ay else ay
    if m == 0.0:
        return m
    return _norm(ax, ay, m)
