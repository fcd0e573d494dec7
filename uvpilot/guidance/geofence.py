"""Geofence geometry in local NED: inclusion/exclusion polygons and circles, with a margin.

A fence is breached when the vehicle is inside any exclusion zone, or outside every
inclusion group; it is inside an inclusion group when it is inside all of that group's
inclusion zones (the MAVLink FENCE rule: MAV_CMD_NAV_FENCE_*_INCLUSION param2). With one
group (the default, 0) that is "outside any inclusion zone".

``signed_clearance_m`` is how far the vehicle is from breaching (negative once it has),
so a failsafe can trigger at ``clearance < margin`` and clear only when the clearance
is back above ``margin + hysteresis``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["PolygonZone", "CircleZone", "Geofence"]


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    L2 = float(ab @ ab)
    t = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((p - a) @ ab) / L2))
    return float(np.linalg.norm(p - (a + t * ab)))


def _inside_polygon(p: np.ndarray, v: np.ndarray) -> bool:
    """Even-odd rule (ray to +east)."""
    n, e = p
    inside = False
    for i in range(len(v)):
        (n1, e1), (n2, e2) = v[i], v[(i + 1) % len(v)]
        if (n1 > n) != (n2 > n):
            e_cross = e1 + (n - n1) * (e2 - e1) / (n2 - n1)
            if e < e_cross:
                inside = not inside
    return inside


@dataclass(frozen=True, eq=False)
class PolygonZone:
    """Vertices (N, 2) north/east in m, N >= 3, in order; ``inclusion`` or exclusion."""

    vertices_ne: np.ndarray
    inclusion: bool = True
    group: int = 0

    def __post_init__(self) -> None:
        v = np.array(self.vertices_ne, dtype=float, ndmin=2)
        if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 3 or not np.isfinite(v).all():
            raise ValueError(f"a fence polygon needs >= 3 finite (north, east) vertices, got shape {v.shape}")
        v.setflags(write=False)
        object.__setattr__(self, "vertices_ne", v)

    def clearance_m(self, p_ne: np.ndarray) -> float:
        """Distance to the boundary, positive on the allowed side."""
        p = np.asarray(p_ne, dtype=float)
        v = self.vertices_ne
        d = min(_segment_distance(p, v[i], v[(i + 1) % len(v)]) for i in range(len(v)))
        inside = _inside_polygon(p, v)
        return d if inside == self.inclusion else -d


@dataclass(frozen=True)
class CircleZone:
    north_m: float
    east_m: float
    radius_m: float
    inclusion: bool = True
    group: int = 0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.north_m) and math.isfinite(self.east_m) and self.radius_m > 0):
            raise ValueError("a fence circle needs a finite centre and a radius > 0 m")

    def clearance_m(self, p_ne: np.ndarray) -> float:
        r = math.hypot(float(p_ne[0]) - self.north_m, float(p_ne[1]) - self.east_m)
        return self.radius_m - r if self.inclusion else r - self.radius_m


@dataclass(frozen=True)
class Geofence:
    zones: tuple[PolygonZone | CircleZone, ...] = ()

    def signed_clearance_m(self, p_ne: np.ndarray) -> float:
        """How far from a breach (+inf with no zones; negative once breached).

        min(exclusion clearances, max over inclusion groups of the group's min clearance):
        inside a group means inside all its zones, and one group is enough.
        """
        excl = min((z.clearance_m(p_ne) for z in self.zones if not z.inclusion), default=math.inf)
        groups: dict[int, float] = {}
        for z in self.zones:
            if z.inclusion:
                groups[z.group] = min(groups.get(z.group, math.inf), z.clearance_m(p_ne))
        incl = max(groups.values(), default=math.inf)
        return min(excl, incl)
