"""A follower's position in its leader's frame: unicycle kinematics (229) and offsets (230)-(231).

Frames and signs (one convention, used everywhere in :mod:`uvpilot.formation`): the earth
frame is local NED, x north and y east; a heading psi is measured from north, clockwise
(positive towards east), so a positive turn rate turns right. The leader's frame has its
forward axis along the leader's heading and its lateral axis to the leader's right
(starboard). A follower is steered through its control point, the point ``D`` metres
ahead of it on its heading (Desai, Ostrowski and Kumar 1998; the thesis's [192]):

    p_i = (x_i + D cos psi_i, y_i + D sin psi_i).

The offset of that point in the leader's frame is, with ``e = psi_i - psi_L``,

    d_f =  (x_i - x_L) cos psi_L + (y_i - y_L) sin psi_L + D cos e
    d_l = -(x_i - x_L) sin psi_L + (y_i - y_L) cos psi_L + D sin e                 (230')

and, along (229) for both vehicles, its rate is

    [d_f']   [-v_L + d_l w_L]   [cos e   -D sin e] [v_i]
    [d_l'] = [     -d_f w_L ] + [sin e    D cos e] [w_i]                          (231')

whose input matrix has determinant D and the inverse [[cos e, sin e], [-sin e / D, cos e / D]].
(231') is the thesis's (231) with the lateral axis pointing the other way (the thesis's
d_l is positive to the leader's left); as printed, (230) projects on psi_i rather than
psi_L and does not give (231). See docs/thesis-deviations.md, "Formation".

With this convention the thesis's start F1 = (-100, -100) m behind a leader at the origin
heading north is 100 m behind and 100 m to the leader's left, and its desired offset
(d_f, d_l) = (-100, -100) m is where it starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["UnicycleState", "unicycle_rates", "control_point_offset", "offset_rates", "input_matrix",
           "input_matrix_inverse"]


@dataclass(frozen=True)
class UnicycleState:
    """A vehicle of the planar model (229): NED position, heading, forward speed and turn rate."""

    north_m: float
    east_m: float
    heading_rad: float
    speed_mps: float = 0.0
    turn_rate_rad_s: float = 0.0


def unicycle_rates(state: UnicycleState) -> tuple[float, float, float]:
    """(229): ``(x', y', psi')`` = ``(v cos psi, v sin psi, w)``."""
    return (state.speed_mps * math.cos(state.heading_rad), state.speed_mps * math.sin(state.heading_rad),
            state.turn_rate_rad_s)


def control_point_offset(follower: UnicycleState, leader: UnicycleState, control_point_m: float) -> tuple[float, float]:
    """(230'): ``(d_f, d_l)`` of the follower's control point in the leader's frame, m (lateral positive right)."""
    dn = follower.north_m - leader.north_m
    de = follower.east_m - leader.east_m
    c, s = math.cos(leader.heading_rad), math.sin(leader.heading_rad)
    e = follower.heading_rad - leader.heading_rad
    return (dn * c + de * s + control_point_m * math.cos(e),
            -dn * s + de * c + control_point_m * math.sin(e))


def input_matrix(e_psi_rad: float, control_point_m: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The input matrix of (231'): ``[[cos e, -D sin e], [sin e, D cos e]]`` (determinant D)."""
    c, s = math.cos(e_psi_rad), math.sin(e_psi_rad)
    return ((c, -control_point_m * s), (s, control_point_m * c))


def input_matrix_inverse(e_psi_rad: float, control_point_m: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The inverse of :func:`input_matrix`: ``[[cos e, sin e], [-sin e / D, cos e / D]]``, D > 0.

    Non-singular for every ``e`` (the printed csc/sec form of (240) is singular at e = 0).
    """
    if not (math.isfinite(control_point_m) and control_point_m > 0):
        raise ValueError(f"the control point distance D must be finite and > 0, got {control_point_m!r}")
    c, s = math.cos(e_psi_rad), math.sin(e_psi_rad)
    return ((c, s), (-s / control_point_m, c / control_point_m))


def offset_rates(follower: UnicycleState, leader: UnicycleState, control_point_m: float) -> tuple[float, float]:
    """(231'): ``(d_f', d_l')`` for both vehicles moving as (229) with their speeds and turn rates."""
    d_f, d_l = control_point_offset(follower, leader, control_point_m)
    (m11, m12), (m21, m22) = input_matrix(follower.heading_rad - leader.heading_rad, control_point_m)
    v, w = follower.speed_mps, follower.turn_rate_rad_s
    v_l, w_l = leader.speed_mps, leader.turn_rate_rad_s
    return (-v_l + d_l * w_l + m11 * v + m12 * w, -d_f * w_l + m21 * v + m22 * w)
