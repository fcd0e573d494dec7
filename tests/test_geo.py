"""Flat-earth WGS84 <-> NED conversion (uvpilot.geo)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uvpilot import geo

HOME = (31.3, 121.4)


def ecef(lat_deg, lon_deg, h_m=0.0):
    """Exact WGS84 geodetic -> ECEF (Fossen 2011 (2.80)), an independent reference."""
    a, e2 = 6378137.0, (1 / 298.257223563) * (2 - 1 / 298.257223563)
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
    return np.array([
        (n + h_m) * np.cos(lat) * np.cos(lon),
        (n + h_m) * np.cos(lat) * np.sin(lon),
        (n * (1 - e2) + h_m) * np.sin(lat),
    ])


def exact_tangent_ne(lat_deg, lon_deg, lat0_deg, lon0_deg):
    """North/east of the exact local tangent plane: ECEF difference rotated to NED."""
    d = ecef(lat_deg, lon_deg) - ecef(lat0_deg, lon0_deg)
    la, lo = math.radians(lat0_deg), math.radians(lon0_deg)
    north = -math.sin(la) * math.cos(lo) * d[0] - math.sin(la) * math.sin(lo) * d[1] + math.cos(la) * d[2]
    east = -math.sin(lo) * d[0] + math.cos(lo) * d[1]
    return north, east


def test_wgs84_constants():
    # e^2 = f (2 - f) = 0.00669437999014 (NIMA TR8350.2 table 3.3)
    assert geo.WGS84_E2 == pytest.approx(0.00669437999014, abs=1e-14)


@pytest.mark.parametrize(
    "lat_deg, meridian_m, prime_m",
    [
        # equator: R_M = a (1 - e^2), R_N = a
        (0.0, 6335439.327, 6378137.0),
        # pole: both a / sqrt(1 - e^2), the polar radius of curvature c = 6399593.626 m
        (90.0, 6399593.626, 6399593.626),
    ],
)
def test_radii_of_curvature_at_equator_and_pole(lat_deg, meridian_m, prime_m):
    r_m, r_n = geo.radii_of_curvature(lat_deg)
    assert r_m == pytest.approx(meridian_m, abs=1e-3)
    assert r_n == pytest.approx(prime_m, abs=1e-3)


@pytest.mark.parametrize(
    "lat_deg, metres_per_deg",
    # published lengths of one degree of latitude (meridian), e.g. the table in
    # Wikipedia "Latitude": 110.574 km at 0, 110.852 km at 30 deg
    [(0.0, 110574.0), (30.0, 110852.0)],
)
def test_metres_per_degree_of_latitude_match_published_table(lat_deg, metres_per_deg):
    north, east = geo.ned_from_geodetic(lat_deg + 1e-3, 0.0, lat_deg, 0.0)
    assert north * 1e3 == pytest.approx(metres_per_deg, abs=1.0)
    assert east == 0.0


def test_ten_microdegrees_of_latitude_at_31_3_north():
    # by hand: sin^2(31.3 deg) = 0.269900, 1 - e^2 sin^2 = 0.998193,
    # R_M = a (1 - e^2) / 0.998193^1.5 = 6335439.3 / 0.997291 = 6352649 m
    # -> 1e-5 deg = 1.745329e-7 rad -> 1.10875 m
    north, east = geo.ned_from_geodetic(31.3 + 1e-5, 121.4, *HOME)
    assert north == pytest.approx(1.10875, abs=1e-5)
    assert abs(east) < 1e-12
    # the chord between the two points in exact ECEF agrees to a micrometre
    chord = np.linalg.norm(ecef(31.3 + 1e-5, 121.4) - ecef(31.3, 121.4))
    assert north == pytest.approx(chord, abs=1e-6)


def test_ten_microdegrees_of_longitude_at_31_3_north():
    # R_N = a / sqrt(0.998193) = 6383907 m; R_N cos(lat) dlon = 6383907 * 0.854459 * 1.745329e-7 = 0.95204 m
    north, east = geo.ned_from_geodetic(31.3, 121.4 + 1e-5, *HOME)
    assert east == pytest.approx(0.95204, abs=2e-5)
    assert abs(north) < 1e-12
    chord = np.linalg.norm(ecef(31.3, 121.4 + 1e-5) - ecef(31.3, 121.4))
    assert east == pytest.approx(chord, abs=1e-6)


def test_round_trip_below_a_millimetre_over_2_km():
    rng = np.random.default_rng(3)
    ne = rng.uniform(-2000.0, 2000.0, size=(2, 500))
    lat, lon = geo.geodetic_from_ned(ne[0], ne[1], *HOME)
    n2, e2 = geo.ned_from_geodetic(lat, lon, *HOME)
    assert np.max(np.hypot(n2 - ne[0], e2 - ne[1])) < 1e-3
    lat2, lon2 = geo.geodetic_from_ned(n2, e2, *HOME)
    # and back: 1 mm is 9e-9 deg of latitude
    assert np.max(np.abs(lat2 - lat)) < 1e-9 and np.max(np.abs(lon2 - lon)) < 1e-9


@pytest.mark.parametrize("north_m, east_m", [(2000.0, 0.0), (0.0, 2000.0), (-1500.0, 0.0), (0.0, -1500.0)])
def test_distances_along_the_origin_axes_are_right_to_a_centimetre(north_m, east_m):
    # the ECEF chord is the true distance to 1e-5 m here (chord - arc ~ d^3 / 24 R^2);
    # along the meridian the flat map misses 0.5 R_M' dmu^2 = 2.8 mm at 2 km
    lat, lon = geo.geodetic_from_ned(north_m, east_m, *HOME)
    chord = np.linalg.norm(ecef(lat, lon) - ecef(*HOME))
    assert abs(math.hypot(north_m, east_m) - chord) < 0.01


def test_meridian_agrees_with_exact_tangent_plane_and_parallel_bends_as_documented():
    lat, lon = geo.geodetic_from_ned(2000.0, 0.0, *HOME)
    n_ex, e_ex = exact_tangent_ne(lat, lon, *HOME)
    assert abs(n_ex - 2000.0) < 0.01 and abs(e_ex) < 1e-6
    # a parallel is not a great circle: in the exact tangent plane it bends towards
    # the pole by e^2 tan(lat0) / (2 R) = 2000^2 * 0.6080 / (2 * 6.37e6) = 0.19 m
    lat, lon = geo.geodetic_from_ned(0.0, 2000.0, *HOME)
    n_ex, e_ex = exact_tangent_ne(lat, lon, *HOME)
    assert n_ex == pytest.approx(2000.0**2 * math.tan(math.radians(31.3)) / (2 * 6.37e6), rel=0.05)
    assert abs(e_ex - 2000.0) < 0.01


def test_diagonal_offset_error_is_the_documented_second_order_term():
    # the east scale is taken at the origin latitude: at n north the true scale is
    # smaller by about tan(lat0) n / R, so the point lies n e tan(lat0) / R nearer
    # than the flat map says: 2000 * 2000 * 0.6080 / 6.37e6 = 0.38 m
    n, e = 2000.0, 2000.0
    lat, lon = geo.geodetic_from_ned(n, e, *HOME)
    _, e_ex = exact_tangent_ne(lat, lon, *HOME)
    expected = n * e * math.tan(math.radians(31.3)) / 6.37e6
    assert e - e_ex == pytest.approx(expected, rel=0.05)


def test_vectorised_broadcast_and_scalar_types():
    lat = np.array([[31.3, 31.301], [31.302, 31.303]])
    north, east = geo.ned_from_geodetic(lat, 121.4, *HOME)
    assert north.shape == (2, 2) and east.shape == (2, 2)
    assert north[0, 1] == pytest.approx(110.8746, abs=1e-3)  # 1e-3 deg at R_M(31.3) = 6352649 m
    n_s, e_s = geo.ned_from_geodetic(31.301, 121.4, *HOME)
    assert isinstance(n_s, float) and isinstance(e_s, float)
    assert n_s == north[0, 1]


def test_one_point_gives_the_arrays_numbers_to_the_bit():
    # a point given as floats takes math's path (a daemon converts one per message); it must be the arrays'
    # path bit for bit, signed zeros, wrapped longitudes and non-finite values included
    rng = np.random.default_rng(20261224)
    special = [0.0, -0.0, 180.0, -180.0, 179.9999999, -179.9999999, 540.0, -359.0, math.nan, math.inf, -math.inf]
    for k in range(3000):
        o_lat, o_lon = rng.uniform(-89.9, 89.9), rng.uniform(-400.0, 400.0)
        pick = k % 3
        lat = (rng.uniform(-90, 90), o_lat + rng.uniform(-0.1, 0.1), special[k % len(special)])[pick]
        lon = (rng.uniform(-720, 720), o_lon + rng.uniform(-0.1, 0.1), special[(k // 3) % len(special)])[pick]
        north, east = rng.uniform(-5e3, 5e3), (rng.uniform(-5e3, 5e3), special[k % len(special)])[k % 2]
        with np.errstate(invalid="ignore"):
            ones = geo.ned_from_geodetic(lat, lon, o_lat, o_lon) + geo.geodetic_from_ned(north, east, o_lat, o_lon)
            arrays = geo.ned_from_geodetic(np.array([lat]), np.array([lon]), o_lat, o_lon) + \
                geo.geodetic_from_ned(np.array([north]), np.array([east]), o_lat, o_lon)
        for one, array in zip(ones, arrays):
            assert type(one) is float
            assert np.array_equal(np.array([one]), array, equal_nan=True) and \
                math.copysign(1.0, one) == math.copysign(1.0, array[0]), (lat, lon, north, east, o_lat, o_lon)


def test_antimeridian_is_a_short_step():
    # 2e-4 deg of longitude at the equator is 22.26 m (R_N = a)
    north, east = geo.ned_from_geodetic(0.0, -179.9999, 0.0, 179.9999)
    assert east == pytest.approx(6378137.0 * math.radians(2e-4), abs=1e-6)
    lat, lon = geo.geodetic_from_ned(0.0, 22.26, 0.0, 179.9999)
    assert -180.0 <= lon < -179.9998


@pytest.mark.parametrize("origin_lat", [90.0, -90.0, float("nan"), 95.0])
def test_origin_without_tangent_plane_is_refused(origin_lat):
    with pytest.raises(ValueError, match="origin latitude"):
        geo.ned_from_geodetic(0.0, 0.0, origin_lat, 0.0)
    with pytest.raises(ValueError, match="origin latitude"):
        geo.geodetic_from_ned(0.0, 0.0, origin_lat, 0.0)
