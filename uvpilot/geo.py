"""WGS84 latitude/longitude <-> local NED north/east about an origin (flat-earth).

The map is the flat-earth approximation of Fossen (2011), sec. 2.4: about the
origin latitude mu0 the WGS84 meridian radius of curvature R_M and the
prime-vertical radius R_N are

    R_N = a / sqrt(1 - e^2 sin^2 mu0),   R_M = R_N (1 - e^2) / (1 - e^2 sin^2 mu0),

with e^2 = f (2 - f), and the tangent-plane coordinates are linear in the
angle differences:

    north = R_M (mu - mu0),   east = R_N cos(mu0) (l - l0).

It is what autopilots use for local positions. Being linear, it inverts
exactly. Its errors are second order in the offset d from the origin:
distances along the origin's meridian and parallel come out right to a few
millimetres at 2 km; but the east scale is taken at the origin latitude, so a
point ``n`` north and ``e`` east is placed about ``n e tan(mu0) / R`` too far
east (0.38 m for n = e = 2 km at 31.3 deg N), and parallels stay straight
here while in the exact tangent plane (ECEF rotated to NED) they bend towards
the pole by ``e^2 tan(mu0) / (2 R)`` (0.19 m at 2 km). Use one origin for
everything that must agree (the mission home).

Heights are ignored (a surface vessel sits on the ellipsoid for this purpose).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "WGS84_A_M", "WGS84_F", "WGS84_E2",
    "radii_of_curvature", "ned_from_geodetic", "geodetic_from_ned",
]

#: WGS84 semi-major axis (m) and flattening (defining constants)
WGS84_A_M = 6378137.0
WGS84_F = 1.0 / 298.257223563
#: first eccentricity squared, e^2 = f (2 - f)
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


def _check_origin(origin_lat_deg: float, origin_lon_deg: float) -> None:
    if not (math.isfinite(origin_lat_deg) and -90.0 < origin_lat_deg < 90.0):
        raise ValueError(f"origin latitude must be a finite number in (-90, 90) deg, got {origin_lat_deg!r}")
    if not math.isfinite(origin_lon_deg):
        raise ValueError(f"origin longitude must be finite, got {origin_lon_deg!r}")


def radii_of_curvature(lat_deg: float) -> tuple[float, float]:
    """WGS84 meridian and prime-vertical radii of curvature at a latitude.

    Returns
    -------
    (meridian_m, prime_vertical_m): R_M and R_N in metres.
    """
    s = math.sin(math.radians(lat_deg))
    w2 = 1.0 - WGS84_E2 * s * s
    prime_vertical_m = WGS84_A_M / math.sqrt(w2)
    meridian_m = prime_vertical_m * (1.0 - WGS84_E2) / w2
    return meridian_m, prime_vertical_m


def _out(x: np.ndarray) -> float | np.ndarray:
    return float(x) if x.ndim == 0 else x


def ned_from_geodetic(
    lat_deg: ArrayLike, lon_deg: ArrayLike, origin_lat_deg: float, origin_lon_deg: float
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """North and east (m) of points about an origin; arrays broadcast.

    The longitude difference is wrapped to [-180, 180) deg, so points across
    the antimeridian from the origin come out a short distance away.

    Parameters
    ----------
    lat_deg, lon_deg:
        Geodetic WGS84 position(s), degrees.
    origin_lat_deg, origin_lon_deg:
        The NED origin; latitude strictly inside (-90, 90).

    Returns
    -------
    (north_m, east_m): floats for scalar input, arrays otherwise.
    """
    _check_origin(origin_lat_deg, origin_lon_deg)
    r_m, r_n = radii_of_curvature(origin_lat_deg)
    if isinstance(lat_deg, (int, float)) and isinstance(lon_deg, (int, float)):
        return _ned_of_one(float(lat_deg), float(lon_deg), origin_lat_deg, origin_lon_deg, r_m, r_n)
    lat = np.asarray(lat_deg, dtype=float)
    lon = np.asarray(lon_deg, dtype=float)
    dlon_deg = np.mod(lon - origin_lon_deg + 180.0, 360.0) - 180.0
    north = r_m * np.radians(lat - origin_lat_deg)
    east = r_n * math.cos(math.radians(origin_lat_deg)) * np.radians(dlon_deg)
    north, east = np.broadcast_arrays(north, east)
    return _out(np.array(north)), _out(np.array(east))


def geodetic_from_ned(
    north_m: ArrayLike, east_m: ArrayLike, origin_lat_deg: float, origin_lon_deg: float
) -> tuple[float | np.ndarray, float | np.ndarray]:
    """Latitude and longitude (deg) of NED points about an origin; the inverse of
    :func:`ned_from_geodetic`. Longitudes come back wrapped to [-180, 180).
    """
    _check_origin(origin_lat_deg, origin_lon_deg)
    r_m, r_n = radii_of_curvature(origin_lat_deg)
    if isinstance(north_m, (int, float)) and isinstance(east_m, (int, float)):
        return _geodetic_of_one(float(north_m), float(east_m), origin_lat_deg, origin_lon_deg, r_m, r_n)
    n = np.asarray(north_m, dtype=float)
    e = np.asarray(east_m, dtype=float)
    lat = origin_lat_deg + np.degrees(n / r_m)
    lon = origin_lon_deg + np.degrees(e / (r_n * math.cos(math.radians(origin_lat_deg))))
    lon = np.mod(lon + 180.0, 360.0) - 180.0
    lat, lon = np.broadcast_arrays(lat, lon)
    return _out(np.array(lat)), _out(np.array(lon))


# One point (a navigation message's, a neighbour's: every step of a daemon): the same operations in the same
# order on Python floats, bit for bit the arrays' (math.radians and numpy's radians multiply by the same
# double pi/180, degrees by 180/pi, and Python's float % is numpy's floored mod), without numpy's
# per-call cost on 0-d arrays (measured: about 5 % of a formation follower's CPU).
def _ned_of_one(lat_deg: float, lon_deg: float, origin_lat_deg: float, origin_lon_deg: float, r_m: float,
                r_n: float) -> tuple[float, float]:
    dlon_deg = (lon_deg - origin_lon_deg + 180.0) % 360.0 - 180.0
    north = r_m * math.radians(lat_deg - origin_lat_deg)
    return north, r_n * math.cos(math.radians(origin_lat_deg)) * math.radians(dlon_deg)


def _geodetic_of_one(north_m: float, east_m: float, origin_lat_deg: float, origin_lon_deg: float, r_m: float,
                     r_n: float) -> tuple[float, float]:
    lat = origin_lat_deg + math.degrees(north_m / r_m)
    lon = origin_lon_deg + math.degrees(east_m / (r_n * math.cos(math.radians(origin_lat_deg))))
    return lat, (lon + 180.0) % 360.0 - 180.0
