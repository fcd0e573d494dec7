"""What a vehicle knows of another: the state carried by GLOBAL_POSITION_INT and ATTITUDE.

A follower learns its leader's (or a consensus member its neighbours') state only from
those two messages, as ArduPilot's Follow mode does: latitude and longitude (int32 degE7),
ground velocity north/east (int16 cm/s), and from ATTITUDE the yaw and yaw rate (float32).
:func:`neighbour_from_messages` decodes them about the receiver's home; in one process the
world passes the same values (:func:`messages_from_nav` then the decoder), so a formation
flown in-process and over MAVLink sees identical numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uvpilot import geo
from uvpilot.formation.leader_frame import UnicycleState
from uvpilot.models.signals import NavState, to_f32

__all__ = ["PositionMessages", "NeighbourState", "messages_from_nav", "neighbour_from_messages", "own_state"]


@dataclass(frozen=True)
class PositionMessages:
    """The fields of GLOBAL_POSITION_INT and ATTITUDE a neighbour's state is made of."""

    system_id: int
    time_boot_ms: int
    lat_e7: int
    lon_e7: int
    vx_cm_s: int
    vy_cm_s: int
    yaw_rad: float
    yawspeed_rad_s: float


@dataclass(frozen=True)
class NeighbourState:
    """Another vehicle's planar state about the receiver's home, and when it was sent (its boot time)."""

    system_id: int
    t_s: float
    state: UnicycleState


def _int16(v: float) -> int:
    return int(max(-32768, min(32767, round(v))))


def messages_from_nav(system_id: int, nav: NavState, home_lat_deg: float, home_lon_deg: float) -> PositionMessages:
    """What a vehicle at ``nav`` (local NED about ``home``) sends as GLOBAL_POSITION_INT and ATTITUDE."""
    lat, lon = geo.geodetic_from_ned(nav.north_m, nav.east_m, home_lat_deg, home_lon_deg)
    return PositionMessages(system_id, int(round(nav.t_s * 1000.0)), int(round(float(lat) * 1e7)),
                            int(round(float(lon) * 1e7)), _int16(nav.vn_mps * 100.0), _int16(nav.ve_mps * 100.0),
                            to_f32(nav.yaw_rad), to_f32(nav.yaw_rate_rad_s))


def neighbour_from_messages(msg: PositionMessages, home_lat_deg: float, home_lon_deg: float) -> NeighbourState:
    """The neighbour's planar state about the receiver's ``home``: position, heading, ground speed, yaw rate."""
    north, east = geo.ned_from_geodetic(msg.lat_e7 / 1e7, msg.lon_e7 / 1e7, home_lat_deg, home_lon_deg)
    speed = math.hypot(msg.vx_cm_s / 100.0, msg.vy_cm_s / 100.0)
    state = UnicycleState(float(north), float(east), float(msg.yaw_rad), speed, float(msg.yawspeed_rad_s))
    return NeighbourState(msg.system_id, msg.time_boot_ms / 1000.0, state)


def own_state(nav: NavState) -> UnicycleState:
    """The vehicle's own planar state from its navigation: position, heading, ground speed, yaw rate."""
    return UnicycleState(nav.north_m, nav.east_m, nav.yaw_rad, float(np.hypot(nav.vn_mps, nav.ve_mps)),
                         nav.yaw_rate_rad_s)

