"""The route a vehicle flies: waypoints in local NED with a speed for each leg.

Built from a mission YAML (``uvpilot.mission``) or from MAVLink mission items
(``uvpilot.mavlink.mission_items``); both hold waypoints at MAVLink
MISSION_ITEM_INT resolution, so the same mission gives the same Route either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["Route"]


@dataclass(frozen=True, eq=False)
class Route:
    """``waypoints_ne``: (N, 2) north/east in m, N >= 1, read-only.

    ``speeds_mps[i]`` is the speed commanded on the leg that ends at waypoint i;
    ``acceptance_radii_m[i]`` overrides the switching distance for waypoint i
    (None: use the guidance default). ``mission_seq[i]`` is the MAVLink mission
    sequence number of waypoint i (what MISSION_CURRENT / MISSION_ITEM_REACHED
    report); it defaults to 0..N-1.
    """

    waypoints_ne: np.ndarray
    speeds_mps: tuple[float, ...]
    acceptance_radii_m: tuple[float | None, ...]
    mission_seq: tuple[int, ...]

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints_ne, dtype=float, ndmin=2)
        if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 1:
            raise ValueError(f"waypoints_ne must have shape (N, 2) with N >= 1, got {wp.shape}")
        if not np.all(np.isfinite(wp)):
            raise ValueError("waypoints_ne must be finite")
        n = wp.shape[0]
        if len(self.speeds_mps) != n or len(self.acceptance_radii_m) != n or len(self.mission_seq) != n:
            raise ValueError("speeds_mps, acceptance_radii_m and mission_seq need one entry per waypoint")
        if not all(math.isfinite(s) and s > 0 for s in self.speeds_mps):
            raise ValueError("every leg speed must be a finite number > 0 m/s")
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints_ne", wp)

    @staticmethod
    def simple(waypoints_ne: np.ndarray, speed_mps: float) -> "Route":
        n = np.asarray(waypoints_ne).reshape(-1, 2).shape[0]
        return Route(np.asarray(waypoints_ne, dtype=float), (speed_mps,) * n, (None,) * n, tuple(range(n)))

    def __len__(self) -> int:
        return int(self.waypoints_ne.shape[0])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Route):
            return NotImplemented
        return (
            np.array_equal(self.waypoints_ne, other.waypoints_ne)
            and self.speeds_mps == other.speeds_mps
            and self.acceptance_radii_m == other.acceptance_radii_m
            and self.mission_seq == other.mission_seq
        )
