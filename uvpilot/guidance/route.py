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

    ``loiter_s[i]`` is how long to keep station at waypoint i once it is reached
    (s, >= 0; an empty tuple means 0 everywhere). ``hold_at_end``: after the last
    waypoint keep station there (a return-to-launch leg, a GUIDED target) instead
    of stopping the thrust. A waypoint with a loiter time, and the last one when
    ``hold_at_end``, counts as reached only inside its acceptance radius.
    """

    waypoints_ne: np.ndarray
    speeds_mps: tuple[float, ...]
    acceptance_radii_m: tuple[float | None, ...]
    mission_seq: tuple[int, ...]
    loiter_s: tuple[float, ...] = ()
    hold_at_end: bool = False

    def __post_init__(self) -> None:
        wp = np.array(self.waypoints_ne, dtype=float, ndmin=2)
        if wp.ndim != 2 or wp.shape[1] != 2 or wp.shape[0] < 1:
            raise ValueError(f"waypoints_ne must have shape (N, 2) with N >= 1, got {wp.shape}")
        if not np.isfinite(wp).all():
            raise ValueError("waypoints_ne must be finite")
        n = wp.shape[0]
        if len(self.speeds_mps) != n or len(self.acceptance_radii_m) != n or len(self.mission_seq) != n:
            raise ValueError("speeds_mps, acceptance_radii_m and mission_seq need one entry per waypoint")
        if not all(math.isfinite(s) and s > 0 for s in self.speeds_mps):
            raise ValueError("every leg speed must be a finite number > 0 m/s")
        if self.loiter_s and len(self.loiter_s) != n:
            raise ValueError("loiter_s needs one entry per waypoint (or none)")
        if not all(math.isfinite(t) and t >= 0 for t in self.loiter_s):
            raise ValueError("every loiter time must be a finite number >= 0 s")
        wp.setflags(write=False)
        object.__setattr__(self, "waypoints_ne", wp)

    @staticmethod
    def simple(waypoints_ne: np.ndarray, speed_mps: float) -> "Route":
        n = np.asarray(waypoints_ne).reshape(-1, 2).shape[0]
        return Route(np.asarray(waypoints_ne, dtype=float), (speed_mps,) * n, (None,) * n, tuple(range(n)))

    def loiter_at(self, i: int) -> float:
        """Loiter time at waypoint ``i``, s (0 when the route has none)."""
        return self.loiter_s[i] if self.loiter_s else 0.0

    def select(self, keep: "list[int]") -> "Route":
        """The route through waypoints ``keep`` (route indices, in order); ``hold_at_end`` kept."""
        return Route(self.waypoints_ne[keep], tuple(self.speeds_mps[i] for i in keep),
                     tuple(self.acceptance_radii_m[i] for i in keep), tuple(self.mission_seq[i] for i in keep),
                     tuple(self.loiter_s[i] for i in keep) if self.loiter_s else (), self.hold_at_end)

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
            and tuple(self.loiter_at(i) for i in range(len(self))) == tuple(other.loiter_at(i) for i in range(len(other)))
            and self.hold_at_end == other.hold_at_end
        )
