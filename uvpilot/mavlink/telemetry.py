"""Encoders for the telemetry messages uvpilot sends, from a NavState.

Pure functions (no I/O): the daemon, the SITL peer and the .tlog writer of in-process
runs all encode position, attitude and navigation output the same way.
"""

from __future__ import annotations

import math
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.geo import geodetic_from_ned
from uvpilot.models.signals import NavState

__all__ = ["attitude", "local_position_ned", "global_position_int", "nav_controller_output", "time_boot_ms",
           "sys_status", "home_position"]


def time_boot_ms(t_s: float) -> int:
    return int(round(t_s * 1000)) & 0xFFFFFFFF


def _i16(x: float) -> int:
    return int(max(-32768, min(32767, round(x))))


def _bearing_deg(angle_rad: float) -> int:
    """An angle as NAV_CONTROLLER_OUTPUT's int16 degrees in (-180, 180]."""
    b = int(round(math.degrees(angle_rad))) % 360
    return b - 360 if b > 180 else b


def attitude(nav: NavState) -> Any:
    return mavlink2.MAVLink_attitude_message(
        time_boot_ms(nav.t_s), nav.roll_rad, nav.pitch_rad, nav.yaw_rad,
        nav.roll_rate_rad_s, nav.pitch_rate_rad_s, nav.yaw_rate_rad_s)


def local_position_ned(nav: NavState) -> Any:
    return mavlink2.MAVLink_local_position_ned_message(
        time_boot_ms(nav.t_s), nav.north_m, nav.east_m, nav.down_m, nav.vn_mps, nav.ve_mps, nav.vd_mps)


def global_position_int(nav: NavState, origin_lat_deg: float, origin_lon_deg: float, origin_alt_m: float = 0.0) -> Any:
    """Position about the local origin as WGS84 degE7; velocities in cm/s, heading in cdeg."""
    lat, lon = geodetic_from_ned(nav.north_m, nav.east_m, origin_lat_deg, origin_lon_deg)
    hdg = int(round(math.degrees(nav.yaw_rad) % 360.0 * 100)) % 36000
    alt_mm = int(round((origin_alt_m - nav.down_m) * 1000))
    return mavlink2.MAVLink_global_position_int_message(
        time_boot_ms(nav.t_s), int(round(float(lat) * 1e7)), int(round(float(lon) * 1e7)), alt_mm,
        int(round(-nav.down_m * 1000)), _i16(nav.vn_mps * 100), _i16(nav.ve_mps * 100), _i16(nav.vd_mps * 100), hdg)


def nav_controller_output(heading_cmd_rad: float, wp_dist_m: float, speed_error_mps: float, xtrack_m: float) -> Any:
    bearing = _bearing_deg(heading_cmd_rad)
    return mavlink2.MAVLink_nav_controller_output_message(
        0.0, 0.0, bearing, bearing, int(min(65535, max(0, round(wp_dist_m)))), 0.0, float(speed_error_mps),
        float(xtrack_m))


def sys_status(present: int, enabled: int, health: int) -> Any:
    """SYS_STATUS with the sensor bitmasks; no battery of our own (-1: not measured), no load figure."""
    return mavlink2.MAVLink_sys_status_message(present, enabled, health, 0, 0, -1, -1, 0, 0, 0, 0, 0, 0)


def home_position(lat_deg: float, lon_deg: float, north_m: float, east_m: float, down_m: float,
                  origin_alt_m: float = 0.0) -> Any:
    """HOME_POSITION: WGS84 degE7 and mm above mean sea level, and the local NED position of home, m."""
    alt_mm = int(round((origin_alt_m - down_m) * 1000))
    return mavlink2.MAVLink_home_position_message(
        int(round(lat_deg * 1e7)), int(round(lon_deg * 1e7)), alt_mm, float(north_m), float(east_m), float(down_m),
        [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0)
