"""Waypoint switching: the along-track criterion (37)-(39) and the circle of acceptance.

References
----------
Thesis section 3.1.3, equations (37)-(39). Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control* (2011), section 10.3.1, for the circle of
acceptance.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from uvpilot.guidance.params import SwitchingParams

__all__ = ["along_track_angle", "along_track_distance", "should_switch"]

# below this a vector has no direction (m); matches the path's duplicate-point tolerance
_TINY_M = 1e-9


def _xy(name: str, v: np.ndarray) -> tuple[float, float]:
    a = np.asarray(v, dtype=float)
    if a.shape != (2,):
        raise ValueError(f"{name} must be a (2,) north/east position, got shape {a.shape}")
    x, y = float(a[0]), float(a[1])
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"{name} must be finite, got {v!r}")
    return x, y


def _theta(ax: float, ay: float, bx: float, by: float) -> float:
    """(38) from R_A = (ax, ay) and R_B = (bx, by); 0.0 where it is undefined."""
    n_a, n_b = math.hypot(ax, ay), math.hypot(bx, by)
    if n_a < _TINY_M or n_b < _TINY_M:
        return 0.0
    # rounding can put the cosine a hair outside [-1, 1]
    c = (ax * bx + ay * by) / (n_a * n_b)
    return math.acos(min(1.0, max(-1.0, c)))


def _r_k(ax: float, ay: float, bx: float, by: float) -> float:
    """(39) R_k = |R_A| cos(theta); 0.0 on a zero-length leg."""
    if math.hypot(bx, by) < _TINY_M:
        return 0.0
    return math.hypot(ax, ay) * math.cos(_theta(ax, ay, bx, by))


def along_track_angle(p_ne: np.ndarray, wp_k: np.ndarray, wp_k1: np.ndarray) -> float:
    """(38) theta between R_A = p - wp_k and R_B = wp_k1 - wp_k, rad in [0, pi].

    Undefined when the vehicle sits on wp_k or the leg has zero length; 0.0 is
    returned then, which with (39) gives R_k = 0 because |R_A| or |R_B| is 0.
    """
    (px, py), (kx, ky), (lx, ly) = _xy("p_ne", p_ne), _xy("wp_k", wp_k), _xy("wp_k1", wp_k1)
    return _theta(px - kx, py - ky, lx - kx, ly - ky)


def along_track_distance(p_ne: np.ndarray, wp_k: np.ndarray, wp_k1: np.ndarray) -> float:
    """(39) R_k = |R_A| cos(theta): the vehicle's distance from wp_k along the leg, m.

    Negative behind wp_k, larger than the leg length past wp_k1. 0.0 on wp_k or
    on a zero-length leg.
    """
    (px, py), (kx, ky), (lx, ly) = _xy("p_ne", p_ne), _xy("wp_k", wp_k), _xy("wp_k1", wp_k1)
    return _r_k(px - kx, py - ky, lx - kx, ly - ky)


def should_switch(
    params: SwitchingParams,
    p_ne: np.ndarray,
    wp_k: np.ndarray,
    wp_k1: np.ndarray,
    radius_override: float | None = None,
) -> bool:
    """Whether the leg wp_k -> wp_k1 is done and the next one begins.

    ``along_track``: (37) R_B - R_k <= R_s with R_B = |wp_k1 - wp_k| and R_s =
    ``params.switch_distance_m``. ``circle``: |p - wp_k1| <= ``params.acceptance_radius_m``.
    ``radius_override`` (a waypoint's own acceptance radius, m) replaces R_s or
    the circle's radius when not None. A zero-length leg is always done.
    """
    (px, py), (kx, ky), (lx, ly) = _xy("p_ne", p_ne), _xy("wp_k", wp_k), _xy("wp_k1", wp_k1)
    if radius_override is not None and not (math.isfinite(radius_override) and radius_override > 0):
        raise ValueError(f"radius_override must be a finite distance > 0 m, got {radius_override!r}")
    if math.hypot(lx - kx, ly - ky) < _TINY_M:
        return True
    return _CRITERIA[params.kind](params, px - kx, py - ky, lx - kx, ly - ky, radius_override)


def _along_track_done(
    params: SwitchingParams, ax: float, ay: float, bx: float, by: float, radius: float | None
) -> bool:
    r_s = params.switch_distance_m if radius is None else radius
    return math.hypot(bx, by) - _r_k(ax, ay, bx, by) <= r_s  # (37)


def _circle_done(
    params: SwitchingParams, ax: float, ay: float, bx: float, by: float, radius: float | None
) -> bool:
    r = params.acceptance_radius_m if radius is None else radius
    return math.hypot(ax - bx, ay - by) <= r


# criteria take R_A = p - wp_k and R_B = wp_k1 - wp_k as (north, east) floats
_CRITERIA: Mapping[str, Callable[[SwitchingParams, float, float, float, float, float | None], bool]] = (
    MappingProxyType({"along_track": _along_track_done, "circle": _circle_done})
)
