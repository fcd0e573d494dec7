"""A route's path packed as :mod:`uvpilot.kernels.path`'s kernels read it: the kinds ``STRAIGHT`` and
``HERMITE``, :func:`pack_path` and :class:`PackedRoute`.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uvpilot.guidance.path import HermitePath, Path, StraightPath

__all__ = ["STRAIGHT", "HERMITE", "PackedPath", "PackedRoute", "pack_path"]

STRAIGHT = 0
HERMITE = 1

_NEWTON_STEPS = 8
_NEWTON_STEPS_REFINE = 30
_NEWTON_TOL = 1e-12
_COARSE_SAMPLES = 65


class PackedPath:
    """The arrays the path kernels read, from a reference :class:`StraightPath` or :class:`HermitePath`."""

    __slots__ = ("kind", "pts", "chords", "lengths", "coef")

    def __init__(self, kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray,
                 coef: np.ndarray) -> None:
        self.kind, self.pts, self.chords, self.lengths, self.coef = kind, pts, chords, lengths, coef


def pack_path(path: Path) -> PackedPath:
    """The kernels' view of ``path`` (its own arrays and coefficients, copied contiguous)."""
    # copies: the reference's arrays are read-only, and numba compiles read-only arrays separately
    pts = np.array(path.points_ne, dtype=np.float64, order="C")
    n = pts.shape[0] - 1
    if isinstance(path, HermitePath):
        return PackedPath(HERMITE, pts, np.zeros((n, 2)), np.zeros(n), path.coefficients)
    if isinstance(path, StraightPath):
        # the properties hand out fresh float64 arrays: these only make sure of the layout, copying nothing more
        return PackedPath(STRAIGHT, pts, np.ascontiguousarray(path.chords_ne, dtype=np.float64),
                          np.ascontiguousarray(path.lengths_m, dtype=np.float64), np.zeros((n, 8)))
    raise TypeError(f"no compiled twin for a {type(path).__name__}")


class PackedRoute:
    """``route`` as the follower kernels read it, from ``follower`` reset on it (its path must have a leg).

    ``pts``, ``chords``, ``lengths``, ``coef`` and ``kind``: the path; per point, ``radius`` (NaN: none),
    ``need`` (station time), ``sradius`` (station radius), ``last_index`` (the station's target: the last
    route waypoint on the point, -1 for the start) and ``station_speed``; per piece, ``target_of_piece``
    and ``speed_of_piece``. ``route_of_point``, ``start_station`` and ``pending`` are the layout's.
    """

    __slots__ = ("kind", "pts", "chords", "lengths", "coef", "radius", "target_of_piece", "speed_of_piece",
                 "need", "sradius", "last_index", "station_speed", "route_of_point", "start_station", "pending",
                 "path", "route")

    def __init__(self, route: Any, follower: Any) -> None:
        layout = follower.layout()
        path = follower.path
        if path is None:
            raise ValueError("a route with no leg (every waypoint on the start) has nothing to pack")
        packed = pack_path(path)
        self.kind, self.pts, self.chords, self.lengths, self.coef = (packed.kind, packed.pts, packed.chords,
                                                                     packed.lengths, packed.coef)
        self.radius = np.array([math.nan if r is None else r for r in layout.radius_of_point], dtype=np.float64)
        targets = [layout.route_of_point[k + 1][0] for k in range(path.n_pieces)]
        self.target_of_piece = np.array(targets, dtype=np.float64)
        self.speed_of_piece = np.array([route.speeds_mps[t] for t in targets], dtype=np.float64)
        self.need = np.array(layout.station_need, dtype=np.float64)
        self.sradius = np.array(layout.station_radius, dtype=np.float64)
        # the station's target is the last route waypoint on its point (-1: the start, which has none)
        last = [owners[-1] if owners else -1 for owners in layout.route_of_point]
        self.last_index = np.array(last, dtype=np.float64)
        self.station_speed = np.array([route.speeds_mps[i] if i >= 0 else 1.0 for i in last], dtype=np.float64)
        self.route_of_point = layout.route_of_point
        self.start_station = layout.start_station
        self.pending = layout.pending
        self.path = path
        self.route = route

    @property
    def path_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(pts, chords, lengths, coef)``, in the kernels' argument order."""
        return self.pts, self.chords, self.lengths, self.coef

    @property
    def tables(self) -> tuple[np.ndarray, ...]:
        """``(radius, target_of_piece, speed_of_piece, need, sradius, last_index, station_speed)``, in the
        kernels' argument order."""
        return (self.radius, self.target_of_piece, self.speed_of_piece, self.need, self.sradius, self.last_index,
                self.station_speed)
