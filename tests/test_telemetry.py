"""Telemetry encoders: units and ranges of the MAVLink fields, by hand."""

from __future__ import annotations

import math

import pytest

from uvpilot.mavlink import telemetry
from uvpilot.models.signals import NavState


def nav(**kw) -> NavState:
    base = dict(t_s=12.345, north_m=0.0, east_m=0.0, down_m=0.0, vn_mps=1.5, ve_mps=-0.25, vd_mps=0.0,
                roll_rad=0.0, pitch_rad=0.0, yaw_rad=math.radians(-90.0), roll_rate_rad_s=0.0,
                pitch_rate_rad_s=0.0, yaw_rate_rad_s=0.1)
    base.update(kw)
    return NavState(**base)


def test_global_position_at_the_origin_is_the_origin_in_deg_e7_with_cm_s_and_cdeg():
    m = telemetry.global_position_int(nav(), 31.3, 121.4)
    assert (m.lat, m.lon) == (313000000, 1214000000)
    assert (m.vx, m.vy, m.hdg, m.time_boot_ms) == (150, -25, 27000, 12345)  # -90 deg is 270.00 deg


def test_one_metre_north_is_about_nine_e7_degrees_of_latitude():
    m = telemetry.global_position_int(nav(north_m=1.0), 31.3, 121.4)
    assert m.lat - 313000000 == round(1e7 / 110_861.0)  # metres per degree of latitude at 31.3 N


def test_velocities_clamp_to_int16():
    assert telemetry.global_position_int(nav(vn_mps=1e6), 0.0, 0.0).vx == 32767


@pytest.mark.parametrize("deg, expected", [(0.0, 0), (180.0, 180), (190.0, -170), (-45.0, -45), (359.6, 0)])
def test_nav_controller_bearing_is_int16_degrees_in_minus_180_180(deg, expected):
    m = telemetry.nav_controller_output(math.radians(deg), 12.6, 0.1, -0.5)
    assert m.nav_bearing == expected and m.target_bearing == expected
    assert m.wp_dist == 13 and m.xtrack_error == pytest.approx(-0.5)
