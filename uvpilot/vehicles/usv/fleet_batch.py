"""Many route-flying compiled USVs of one world stepped by one compiled call per period: :class:`UsvFleetBatch`.

A boat joins when its pipeline is a :class:`CompiledGncPipeline` flying a compiled route (started,
not delegated to the reference) and its plant a :class:`CompiledUsv`; :func:`batch_refusal` says
why another cannot (it keeps the world's per-vehicle path). Joining copies the boat's pipeline and
plant state into stacked arrays; :func:`uvpilot.kernels.fleet_step.fleet_tick` then advances every
member a period (navigation, GNC, trace row, plant) and :meth:`UsvFleetBatch.release` copies the
state back, so the pipeline and the plant objects stand where the batch left them. Between the
two, only the batch's arrays are current.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from uvpilot.kernels import fleet_step as kfs
from uvpilot.kernels import gnc as kg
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
    if plant._lpv:
        return "its plant flies the LPV model (178), which the batch's plant step does not"
    if plant._forces.shape[0]:
        return "its sim world has disturbances (sim.disturbances), which the batch's plant step does not take"
    if pipeline._heading_law != kg.LOS_HEADING:
        return f"its control law is {pipeline.params.control.law}, which the batch's GNC step (los-heading) does not fly"
    if pipeline.following:
        return "it follows formation references, on the reference pipeline"
    if pipeline._packed is None or pipeline._delegate:
        return "its route is not flown compiled: " + (pipeline.reference_note or "no route started")
    return None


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
        self.pending: dict[int, tuple[int, ...]] = {b: p._pending for b, p in enumerate(pipelines) if p._pending}
        self.route_of_point = [p._packed.route_of_point for p in pipelines]

    def __len__(self) -> int:
        return len(self.plants)

    def _pack_routes(self) -> None:
        routes = [p._packed for p in self.pipelines]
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
        ps = self.pipelines
        self._station_p = np.array([p._station_p for p in ps])
        self._law = np.array([p._law for p in ps], dtype=np.int64)
        self._law_p = np.array([p._law_p for p in ps])
        self._look_p = np.array([p._look_p for p in ps])
        self._switch_p = np.array([p._switch_p for p in ps])
        self._min_speed = np.array([p._min_speed for p in ps])
        self._ctrl_p = np.array([p._ctrl_p for p in ps])
        self._pipe_s = np.array([p._pipe_s for p in ps])
        self._fol_s = np.array([p._fol_s for p in ps])
        self._law_s = np.array([p._law_s for p in ps])
        self._ctrl_s = np.array([p._ctrl_s for p in ps])
        self._out = np.array([p._out for p in ps])
        self._last_cmd = np.array([(p._last.steering, p._last.throttle) for p in ps], dtype=np.float64)
        self.active = np.array([1 if p.active else 0 for p in ps], dtype=np.int64)

    def _pack_plants(self) -> None:
        ps = self.plants
        self._vp = np.array([p._vp for p in ps])
        self._x = np.array([p.state for p in ps])
        self._rudder_p = np.array([p._rudder_p for p in ps])
        self._rudder_s = np.array([p._rudder_s for p in ps])
        self._rudder_f, self._rudder_off = _ragged([p._rudder_f for p in ps], kp.N_FAULT_COLUMNS)
        self._thrust_p = np.array([p._thrust_p for p in ps])
        self._thrust_s = np.array([p._thrust_s for p in ps])
        self._thrust_f, self._thrust_off = _ragged([p._thrust_f for p in ps], kp.N_FAULT_COLUMNS)
        self._current = np.array([p._current_ne for p in ps])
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
        """Copy every boat's state back into its pipeline and plant objects (they fly on alone from here)."""
        for b, (pipe, plant) in enumerate(zip(self.pipelines, self.plants, strict=True)):
            plant.state[:] = self._x[b]
            plant._rudder_s[:] = self._rudder_s[b]
            plant._thrust_s[:] = self._thrust_s[b]
            plant._rudder_f = self._rudder_f[self._rudder_off[b]:self._rudder_off[b + 1]].copy()
            plant._thrust_f = self._thrust_f[self._thrust_off[b]:self._thrust_off[b + 1]].copy()
            plant.step_index = self.step_index
            pipe._pipe_s[:] = self._pipe_s[b]
            pipe._fol_s[:] = self._fol_s[b]
            pipe._law_s[:] = self._law_s[b]
            pipe._ctrl_s[:] = self._ctrl_s[b]
            pipe._out[:] = self._out[b]
            pipe._last = ActuatorCommand(float(self._last_cmd[b, 0]), float(self._last_cmd[b, 1]))
            pipe._finished = pipe._finished or self.active[b] == 0
            pipe._pending = self.pending.get(b, ())
