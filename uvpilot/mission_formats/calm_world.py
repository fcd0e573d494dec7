"""The simulated world for a mission file that describes none (.plan, WPL): calm water.

A QGroundControl plan or a waypoint file holds a route only. To fly one with
``uvpilot sim`` the vessel starts at home at rest heading north (the defaults
of a YAML ``sim.start``), with no current, no waves, no faults, seed 0 and the
default 0.02 s step, for long enough to finish: twice the time the route takes
at its slowest leg speed, plus 120 s for starting from rest and turning.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.mission import Mission
from uvpilot.vehicles.usv.schema import SimSpec, SimStart
from uvpilot.models.current import CurrentParams

__all__ = ["CALM_TIME_FACTOR", "CALM_MARGIN_S", "route_length_m", "calm_sim"]

#: the run lasts CALM_TIME_FACTOR * (route length / slowest leg speed) + CALM_MARGIN_S
CALM_TIME_FACTOR = 2.0
CALM_MARGIN_S = 120.0


def route_length_m(mission: Mission) -> float:
    """Length of the polyline home (0, 0) -> waypoint 1 -> ... -> waypoint N, in m."""
    pts = np.vstack(([0.0, 0.0], mission.waypoints_ne()))
    return float(np.sum(np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))))


def calm_sim(mission: Mission) -> SimSpec:
    """A calm-water SimSpec for ``mission`` (see the module docstring), duration rounded up to 1 s."""
    slowest_mps = min(mission.route().speeds_mps)
    duration_s = math.ceil(CALM_TIME_FACTOR * route_length_m(mission) / slowest_mps + CALM_MARGIN_S)
    return SimSpec(start=SimStart(0.0, 0.0, 0.0, 0.0), current=CurrentParams(), waves=None,
                   duration_s=float(duration_s), seed=0, faults=(), dt_s=0.02, disturbances=())
