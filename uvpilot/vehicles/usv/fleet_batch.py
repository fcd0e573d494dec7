"""Many route-flying compiled USVs of one world stepped by one compiled call per period: :class:`UsvFleetBatch`.

A boat joins when its pipeline is a :class:`CompiledGncPipeline` flying a compiled route (started,
not delegated to the reference) and its plant a :class:`CompiledUsv`; :func:`batch_refusal` says
why another cannot (it keeps the world's per-vehicle path). Joining copies the boat's pipeline and
plant state (:meth:`CompiledGncPipeline.batch_state`, :meth:`CompiledUsv.kernel_state`) into stacked
arrays; :func:`uvpilot.kernels.fleet_step.fleet_tick` then advances every member a period (navigation,
GNC, trace row, plant) and :meth:`UsvFleetBatch.release` writes the state back into those objects' own
arrays (and :meth:`CompiledGncPipeline.resume_from_batch`), so the pipeline and the plant stand where
the batch left them. Between the two, only the batch's arrays are current.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvpilot.kernels import fleet_step as kfs
from uvpilot.kernels import usv_loop as kl
from uvpilot.kernels import usv_plant as kp
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.vehicles.usv.compiled_pipeline import CompiledGncPipeline
from uvpilot.vehicles.usv.compiled_plant import CompiledUsv

__all__ = ["UsvFleetBatch", "batch_refusal"]


def batch_refusal(pipeline: Any, plant: Any) -> str | None:
    """Why this boat cannot join a batch (it then flies the per-vehicle path), or None when it can."""
    if not isinstance(plant, CompiledUsv):
        return "its plant is the reference engine, with no compiled twin of its sim world"
    if not isinstance(pipeline, CompiledGncPipeline):
        return "its pipeline is the reference engine, its law without a compiled twin"
    return plant.batch_refusal() or pipeline.batch_refusal()


@dataclass(frozen=True)
class _PlantArrays:
    """:meth:`CompiledUsv.kernel_state` by name: the arrays a batch stacks (the plant's own, not copies)."""

    vessel_p: np.ndarray
    state: np.ndarray
    rudder_p: np.ndarray
    rudder_s: np.ndarray
    rudder_f: np.ndarray
    thrust_p: np.ndarray
    thrust_s: np.ndarray
    thrust_f: np.ndarray
    current_ne: np.ndarray
    substeps: int

    @classmethod
    def of(cls, plant: CompiledUsv) -> "_PlantArrays":
        (_, vp, _, _, _, state, rudder_p, rudder_s, rudder_f, thrust_p, thrust_s, thrust_f, current_ne, _, _, _,
         substeps) = plant.kernel_state()
        return cls(vp, state, rudder_p, rudder_s, rudder_f, thrust_p, thrust_s, thrust_f, current_ne, substeps)


def _ragged(parts: Sequence[np.ndarray], width: int | None) -> tuple[np.ndarray, np.ndarray]:
    """The parts stacked along their first axis, and where each starts (one more offset: the end)."""
    offsets = np.zeros(len(parts) + 1, dtype=np.int64)
    offsets[1:] = np.cumsum([len(p) for p in parts])
    shape = (int(offsets[-1]),) if width is None else (int(offsets[-1]), width)
    flat = np.zeros(shape)
    for p, a, b in zip(parts, offsets[:-1], offsets[1:]):
        flat[a:b] = p
    return flat, offsets


class UsvFleetBatch:
    """The boats ``pipelines[b]`` / ``plants[b]`` (each accepted by :func:`batch_refusal`), at the world's
    places ``slots[b]``, with room for ``capacity`` trace rows each (the USV's trace columns).

    Raises ValueError for a boat :func:`batch_refusal` refuses, or plants on different clocks.
    """

    def __init__(self, pipelines: Sequence[Any], plants: Sequence[Any], slots: Sequence[int], capacity: int) -> None:
        if not (len(pipelines) == len(plants) == len(slots)) or not plants:
            raise ValueError("a batch needs one pipeline, plant and world place per boat, and at least one boat")
        for pipe, plant in zip(pipelines, plants, strict=True):
            reason = batch_refusal(pipe, plant)
            if reason is not None:
                raise ValueError(f"a boat cannot join the batch: {reason}")
        if len({(p.step_index, p.dt_ms) for p in plants}) != 1:
            raise ValueError("every boat of a batch is on one clock (the same step index and period)")
        self.pipelines = tuple(pipelines)
        self.plants = tuple(plants)
        self._pipe_in = [p.batch_state() for p in pipelines]
        self._plant_in = [_PlantArrays.of(p) for p in plants]
        self.slots = np.array(slots, dtype=np.int64)
        self.step_index = int(plants[0].step_index)
        self.dt_ms = int(plants[0].dt_ms)
        self._pack_routes()
        self._pack_pipelines()
        self._pack_plants()
        n = len(plants)
        self.rows = np.empty((n, capacity, len(kl.COLUMNS)))
        self.n_rows = np.zeros(n, dtype=np.int64)
        self.done_t = np.full(n, math.nan)
        self._gnc_steps = np.zeros(n, dtype=np.int64)
        self.nav_next = np.zeros((n, kfs.N_NAV))
        for b, plant in enumerate(plants):
            kp.nav_values(plant.state, plant.t_s, self.nav_next[b])
        # a period logs each boat's path points reached; a boat reaches each point once at most
        self._reached_log = np.zeros((int(self._point_off[-1]) + 2 * n, 3))
        self._reached = np.zeros(max(int(np.max(np.diff(self._point_off))), 1) + 1)
        self._work = np.zeros((5, kp.N_STATE))
        # the waypoints a pipeline reports at its first step (those on its start), until that step
        self.pending: dict[int, tuple[int, ...]] = {b: p.pending for b, p in enumerate(self._pipe_in) if p.pending}
        self.route_of_point = [p.route.route_of_point for p in self._pipe_in]

    def __len__(self) -> int:
        return len(self.plants)

    def _pack_routes(self) -> None:
        routes = [p.route for p in self._pipe_in]
        self._kind = np.array([r.kind for r in routes], dtype=np.int64)
        self._pts, self._point_off = _ragged([r.pts for r in routes], 2)
        self._chords, self._piece_off = _ragged([r.chords for r in routes], 2)
        self._lengths = _ragged([r.lengths for r in routes], None)[0]
        self._coef = _ragged([r.coef for r in routes], 8)[0]
        self._radius = _ragged([r.radius for r in routes], None)[0]
        self._target_of_piece = _ragged([r.target_of_piece for r in routes], None)[0]
        self._speed_of_piece = _ragged([r.speed_of_piece for r in routes], None)[0]
        self._need = _ragged([r.need for r in routes], None)[0]
        self._sradius = _ragged([r.sradius for r in routes], None)[0]
        self._last_index = _ragged([r.last_index for r in routes], None)[0]
        self._station_speed = _ragged([r.station_speed for r in routes], None)[0]

    def _pack_pipelines(self) -> None:
        ps = self._pipe_in
        self._station_p = np.array([p.station_p for p in ps])
        self._law = np.array([p.law for p in ps], dtype=np.int64)
        self._law_p = np.array([p.law_p for p in ps])
        self._look_p = np.array([p.look_p for p in ps])
        self._switch_p = np.array([p.switch_p for p in ps])
        self._min_speed = np.array([p.min_speed_mps for p in ps])
        self._ctrl_p = np.array([p.ctrl_p for p in ps])
        self._pipe_s = np.array([p.pipe_s for p in ps])
        self._fol_s = np.array([p.fol_s for p in ps])
        self._law_s = np.array([p.law_s for p in ps])
        self._ctrl_s = np.array([p.ctrl_s for p in ps])
        self._out = np.array([p.out for p in ps])
        self._last_cmd = np.array([(p.last.steering, p.last.throttle) for p in ps], dtype=np.float64)
        self.active = np.array([1 if p.active else 0 for p in self.pipelines], dtype=np.int64)

    def _pack_plants(self) -> None:
        ps = self._plant_in
        self._vp = np.array([p.vessel_p for p in ps])
        self._x = np.array([p.state for p in ps])
        self._rudder_p = np.array([p.rudder_p for p in ps])
        self._rudder_s = np.array([p.rudder_s for p in ps])
        self._rudder_f, self._rudder_off = _ragged([p.rudder_f for p in ps], kp.N_FAULT_COLUMNS)
        self._thrust_p = np.array([p.thrust_p for p in ps])
        self._thrust_s = np.array([p.thrust_s for p in ps])
        self._thrust_f, self._thrust_off = _ragged([p.thrust_f for p in ps], kp.N_FAULT_COLUMNS)
        self._current = np.array([p.current_ne for p in ps])
        self._substeps = np.array([p.substeps for p in ps], dtype=np.int64)

    @property
    def t_s(self) -> float:
        return self.step_index * self.dt_ms / 1000.0

    def step(self, positions_ned_m: np.ndarray) -> list[tuple[int, int, float]]:
        """Advance every boat one period; their positions go into ``positions_ned_m`` at their places.

        Returns the route waypoints reached in the period, as (boat, waypoint index, navigation time),
        each boat's in the order its pipeline reports them.
        """
        full = np.flatnonzero((self.n_rows >= self.rows.shape[1]) & (self.active != 0))
        if full.size:  # the kernel does not check bounds: it would write past the block
            raise RuntimeError(f"boat {int(full[0])} of the batch has filled its {self.rows.shape[1]} trace rows: "
                               "its rows must be taken (and n_rows set to 0) before it steps again")
        told = {b: float(self.nav_next[b, 0]) for b in self.pending}  # this period's navigation time
        n = kfs.fleet_tick(
            self._kind, self._point_off, self._piece_off, self._pts, self._chords, self._lengths, self._coef,
            self._radius, self._target_of_piece, self._speed_of_piece, self._need, self._sradius, self._last_index,
            self._station_speed, self._station_p, self._law, self._law_p, self._look_p, self._switch_p,
            self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s, self._ctrl_s, self._out,
            self._last_cmd, self.active, self._vp, self._x, self._rudder_p, self._rudder_s, self._rudder_off,
            self._rudder_f, self._thrust_p, self._thrust_s, self._thrust_off, self._thrust_f, self._current,
            self._substeps, self.step_index, self.dt_ms, self.rows, self.n_rows, self._reached_log, self.done_t,
            self._gnc_steps, self.nav_next, positions_ned_m, self.slots, self._reached, self._work)
        self.step_index += 1
        events: list[tuple[int, int, float]] = []
        for b, t_s in told.items():
            if self._gnc_steps[b] > 0:  # CompiledGncPipeline.step tells them at its first step
                events.extend((b, k, t_s) for k in self.pending.pop(b))
        if n:
            for b, point, t_s in self._reached_log[:n].tolist():
                events.extend((int(b), k, t_s) for k in self.route_of_point[int(b)][int(point)])
        return events

    def nav(self, b: int) -> NavState:
        """Boat ``b``'s navigation now (``CompiledUsv.nav()``)."""
        t, n, e, vn, ve, yaw, r = self.nav_next[b].tolist()
        return NavState(t, n, e, 0.0, vn, ve, 0.0, 0.0, 0.0, yaw, 0.0, 0.0, r)

    def trace_rows(self, b: int) -> np.ndarray:
        """Boat ``b``'s row block (capacity rows; the first ``n_rows[b]`` written)."""
        return self.rows[b]

    def release(self) -> None:
        """Copy every boat's state back into its pipeline's and plant's own arrays (they fly on alone from here)."""
        for b, (pipe, plant, pipe_in, plant_in) in enumerate(zip(self.pipelines, self.plants, self._pipe_in,
                                                                  self._plant_in, strict=True)):
            plant_in.state[:] = self._x[b]
            plant_in.rudder_s[:] = self._rudder_s[b]
            plant_in.thrust_s[:] = self._thrust_s[b]
            plant_in.rudder_f[:] = self._rudder_f[self._rudder_off[b]:self._rudder_off[b + 1]]
            plant_in.thrust_f[:] = self._thrust_f[self._thrust_off[b]:self._thrust_off[b + 1]]
            plant.step_index = self.step_index
            pipe_in.pipe_s[:] = self._pipe_s[b]
            pipe_in.fol_s[:] = self._fol_s[b]
            pipe_in.law_s[:] = self._law_s[b]
            pipe_in.ctrl_s[:] = self._ctrl_s[b]
            pipe_in.out[:] = self._out[b]
            pipe.resume_from_batch(ActuatorCommand(float(self._last_cmd[b, 0]), float(self._last_cmd[b, 1])),
                                   bool(self.active[b] == 0), self.pending.get(b, ()))
