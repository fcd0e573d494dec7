"""A world of many vehicles: N plants of any kinds and moving obstacles on one clock.

:class:`World` steps every vehicle's plant one period together and keeps the
:class:`SeparationMonitor` of the closest approaches: between any two vehicles (3-D
distance between their reference points) and between any vehicle and any obstacle
(horizontal distance to the obstacle's centre less its radius). :func:`run_fleet` flies
a :class:`uvpilot.loading.fleet.Fleet` in one process, in lockstep, as ``uvpilot sim`` does for
one vehicle; ``uvpilot sitl --world`` serves the same world over MAVLink, one link per
vehicle (:mod:`uvpilot.sitl.world_peer`).

Each step of the in-process run is the sequence a daemon per vehicle runs over MAVLink
in lockstep: every vehicle reports its navigation, its pipeline decides (a vehicle whose
route has ended gets its plant's idle command, as a daemon in HOLD sends neutral), then
the world advances. A route that ends in a return to launch keeps station there, and
its pipeline keeps flying, as a daemon does in RTL.

Batched stepping (``run_fleet(..., batch=True)``, the default): the vehicles a kind can step
together (its ``fleet_batch``: the USV's compiled route-flying boats,
:mod:`uvpilot.vehicles.usv.fleet_batch`) are advanced by one compiled call per period over
stacked state (navigation, GNC, trace row, plant), and the separations by compiled kernels
(:class:`CompiledSeparationMonitor`); the others (other kinds, formation followers, a leader
given ``leader_motion``, the reference engine) keep the per-vehicle path in the same world, and
:attr:`FleetRun.per_vehicle` says why for each. Both paths give the same numbers to the bit.

A fleet with ``trace_every_s`` keeps one trace row per that many seconds of each vehicle
(:class:`uvpilot.sitl.trace.ThinnedTrace`; a batch's boats write theirs in blocks of
:data:`TRACE_BLOCK_ROWS`, a few boats' blocks moved into their traces each tick), and its summaries
still cover every step: a thousand boats over ten minutes with ``trace_every_s: 1`` keep 600 rows of
20 columns each instead of 30,000.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from uvpilot.formation.impedance import Obstacle as AvoidObstacle
from uvpilot.formation.member import FormationMember
from uvpilot.guidance.route import Route
from uvpilot.loading.fleet import Fleet, Obstacle
from uvpilot.sitl.formation_links import FormationLinks, FormationRecord
from uvpilot.sitl.inprocess import SimRun
from uvpilot.sitl.trace import ThinnedTrace, Trace

__all__ = ["Separation", "SeparationMonitor", "CompiledSeparationMonitor", "World", "FleetRun", "run_fleet"]


@dataclass(frozen=True)
class Separation:
    """The closest approach seen: its distance, when, and between what (two names)."""

    distance_m: float
    t_s: float
    between: tuple[str, str]

    def as_dict(self) -> dict[str, Any]:
        return {"distance_m": self.distance_m, "t_s": self.t_s, "between": list(self.between)}


class SeparationMonitor:
    """Minimum vehicle-vehicle distance and vehicle-obstacle clearance over a run."""

    def __init__(self, names: Sequence[str], obstacles: Sequence[Obstacle]) -> None:
        self.names = tuple(names)
        self.obstacles = tuple(obstacles)
        self.reset()

    def reset(self) -> None:
        self.vehicles: Separation | None = None
        self.obstacle: Separation | None = None

    def update(self, t_s: float, positions_ned_m: np.ndarray) -> None:
        """Record the closest pair and the closest obstacle at ``t_s`` (positions: (N, 3) NED, m)."""
        p = np.asarray(positions_ned_m, dtype=float)
        n = len(self.names)
        if n >= 2:
            d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=2)
            d[np.diag_indices(n)] = math.inf
            i, j = np.unravel_index(int(np.argmin(d)), d.shape)
            if self.vehicles is None or d[i, j] < self.vehicles.distance_m:
                a, b = sorted((int(i), int(j)))
                self.vehicles = Separation(float(d[i, j]), t_s, (self.names[a], self.names[b]))
        for o in self.obstacles:
            on, oe = o.position_ne_m(t_s)
            c = np.hypot(p[:, 0] - on, p[:, 1] - oe) - o.radius_m
            k = int(np.argmin(c))
            if self.obstacle is None or c[k] < self.obstacle.distance_m:
                self.obstacle = Separation(float(c[k]), t_s, (self.names[k], o.name))


class CompiledSeparationMonitor(SeparationMonitor):
    """:class:`SeparationMonitor`'s records found by compiled kernels (:mod:`uvpilot.kernels.fleet_separation`):
    the same numbers and names, without the (N, N, 3) temporaries of the numpy version."""

    def update(self, t_s: float, positions_ned_m: np.ndarray) -> None:
        # here, not at the top: every SITL imports this module (world_peer), and one that steps no compiled
        # kernel (a quadrotor's) should not pay for numba's import
        from uvpilot.kernels.fleet_separation import closest_pair, closest_to_obstacle

        p = np.ascontiguousarray(positions_ned_m, dtype=np.float64)
        if len(self.names) >= 2:
            d, i, j = closest_pair(p)
            if self.vehicles is None or d < self.vehicles.distance_m:
                self.vehicles = Separation(float(d), t_s, (self.names[i], self.names[j]))
        for o in self.obstacles:
            on, oe = o.position_ne_m(t_s)
            c, k = closest_to_obstacle(p, float(on), float(oe), float(o.radius_m))
            if self.obstacle is None or c < self.obstacle.distance_m:
                self.obstacle = Separation(float(c), t_s, (self.names[k], o.name))


class World:
    """The plants of ``names`` and the obstacles, stepped together; every plant has the same period.

    ``compiled_separations`` keeps the closest approaches with :class:`CompiledSeparationMonitor`.
    A batch (:meth:`add_batch`) advances its plants itself, inside :meth:`step`.
    """

    def __init__(self, names: Sequence[str], plants: Sequence[Any], obstacles: Sequence[Obstacle] = (), *,
                 compiled_separations: bool = False) -> None:
        if len(names) != len(plants) or not plants:
            raise ValueError("a world needs one name per plant and at least one plant")
        periods = {p.dt_ms for p in plants}
        if len(periods) != 1:
            raise ValueError(f"every vehicle of a world steps with one period; got {sorted(periods)} ms")
        self.names = tuple(names)
        self.plants = tuple(plants)
        self.obstacles = tuple(obstacles)
        self.dt_s = self.plants[0].dt_s
        # the world's clock: every plant's t_s is its step index times the one period
        self.step_index = int(self.plants[0].step_index)
        self._dt_ms = self.plants[0].dt_ms
        self.batches: list[Any] = []
        self._alone = list(range(len(self.plants)))  # the plants this world steps itself
        self._positions = np.array([p.position_ned_m() for p in self.plants], dtype=float)
        monitor = CompiledSeparationMonitor if compiled_separations else SeparationMonitor
        self.separations = monitor(self.names, self.obstacles)
        self.separations.update(self.t_s, self._positions)

    @property
    def t_s(self) -> float:
        return self.step_index * self._dt_ms / 1000.0

    def positions_ned_m(self) -> np.ndarray:
        return self._positions.copy()

    def obstacle_positions_ne_m(self) -> list[tuple[float, float]]:
        return [o.position_ne_m(self.t_s) for o in self.obstacles]

    def add_batch(self, batch: Any) -> None:
        """Plants that ``batch`` advances (its ``slots``: their places in this world), GNC and all, each period:
        its ``step(positions_ned_m)`` writes their positions and returns what it reports."""
        self.batches.append(batch)
        taken = {int(i) for i in batch.slots}
        self._alone = [i for i in self._alone if i not in taken]

    def step(self, commands: Sequence[Any]) -> list[Any]:
        """Advance every plant one period under its command (a batch's plants: the batch, whatever their
        command), then note the separations. Returns each batch's report of the period."""
        if len(commands) != len(self.plants):
            raise ValueError(f"a world of {len(self.plants)} plants needs as many commands, got {len(commands)}")
        for i in self._alone:
            plant = self.plants[i]
            plant.step(commands[i])
            self._positions[i] = plant.position_ned_m()
        reports = [batch.step(self._positions) for batch in self.batches]
        self.step_index += 1
        self.separations.update(self.t_s, self._positions)
        return reports


@dataclass
class FleetRun:
    """Each vehicle's run (in the fleet's order) and the closest approaches of the world."""

    runs: dict[str, SimRun]
    vehicles: Separation | None
    obstacle: Separation | None
    collision_distance_m: float | None
    sim_time_s: float
    wall_time_s: float
    failures: list[str] = field(default_factory=list)
    formation: dict[str, FormationRecord] = field(default_factory=dict)
    formation_settle_s: float = 0.0
    #: the vehicles stepped in a compiled batch, and why each other one took the per-vehicle path
    batched: tuple[str, ...] = ()
    per_vehicle: dict[str, str] = field(default_factory=dict)
    #: the wall time of each world period, s (the loop's; setup and summaries outside it)
    tick_wall_s: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def completed(self) -> bool:
        return not self.failures and all(r.summary.completed for r in self.runs.values())

    def as_dict(self) -> dict[str, Any]:
        return {
            "completed": self.completed,
            "failures": list(self.failures),
            "sim_time_s": self.sim_time_s,
            "wall_time_s": self.wall_time_s,
            "vehicles": {name: r.summary.as_dict() for name, r in self.runs.items()},
            "min_separation": None if self.vehicles is None else self.vehicles.as_dict(),
            "min_obstacle_clearance": None if self.obstacle is None else self.obstacle.as_dict(),
            "collision_distance_m": self.collision_distance_m,
            "formation": {name: rec.summary(self.formation_settle_s) for name, rec in self.formation.items()},
            "stepping": {"batched": len(self.batched), "per_vehicle": dict(self.per_vehicle)},
        }

    def describe_stepping(self, names_shown: int = 5) -> str:
        """How the world stepped its vehicles: how many in a batch, and the others by their reason
        (at most ``names_shown`` names a reason)."""
        n = len(self.batched) + len(self.per_vehicle)
        text = f"{len(self.batched)} of {n} vehicles stepped in one compiled batch"
        reasons: dict[str, list[str]] = {}
        for name, why in self.per_vehicle.items():
            reasons.setdefault(why, []).append(name)
        parts = []
        for why, names in reasons.items():
            more = len(names) - names_shown
            parts.append(", ".join(names[:names_shown]) + (f" and {more} more" if more > 0 else "") + f" ({why})")
        return text + ("; per vehicle: " + "; ".join(parts) if parts else "")


def _formation(fleet: Fleet, kinds: list[Any], params: list[Any]) -> FormationLinks | None:
    """The followers' outer loops and the links between every vehicle, or None for a fleet without a formation."""
    spec = fleet.formation
    if spec is None:
        return None
    names = [m.name for m in fleet.members]
    members = {}
    for i, m in enumerate(fleet.members):
        if spec.place(m.name) is None:
            continue  # the leader, or a vehicle outside the formation: it flies its own mission
        if spec.kind == "consensus":
            assert spec.reference is not None
            speed = spec.reference[0]
        elif spec.leader_motion is not None:
            speed = spec.leader_motion[0]
        else:
            leader = spec.leader_of(m.name)
            speed = fleet.members[names.index(leader)].mission.speed_mps
        members[i] = FormationMember(spec, m.name, kinds[i].follow_limits(params[i], m.mission), speed)
    home = fleet.members[0].mission.home
    return FormationLinks(spec, names, [m.system_id for m in fleet.members], members, home.lat_deg, home.lon_deg,
                          {x.vehicle: x.at_s for x in fleet.losses})


def _lost_action(fleet: Fleet, i: int, pipe: Any, nav: Any) -> None:
    """A follower that lost its formation: loiter (the pipeline's hold) or return to its launch point."""
    spec = fleet.formation
    assert spec is not None
    mission = fleet.members[i].mission
    if spec.lost_action == "return":
        pipe.start(Route(np.array([mission.launch_ne()], dtype=float), (mission.speed_mps,), (None,), (0,), (), True),
                   nav)
    else:
        pipe.stop()


def _batches(world: World, kinds: list[Any], pipes: list[Any], plants: list[Any], exclude: dict[int, str],
             capacity: int) -> tuple[list[tuple[Any, list[int]]], dict[int, str]]:
    """Each kind's batch of the vehicles it can step together (with their world places), and why each other
    vehicle flies the per-vehicle path."""
    why = dict(exclude)
    groups: dict[int, list[int]] = {}
    for i, kind in enumerate(kinds):
        if i in why:
            continue
        if getattr(kind, "fleet_batch", None) is None:
            why[i] = "its kind has no batched step"
            continue
        groups.setdefault(id(kind), []).append(i)
    batches = []
    for members in groups.values():
        kind = kinds[members[0]]
        batch, refused = kind.fleet_batch([pipes[i] for i in members], [plants[i] for i in members], members,
                                          capacity)
        why.update(refused)
        if batch is not None:
            world.add_batch(batch)
            batches.append((batch, [int(k) for k in batch.slots]))
    return batches, why


def run_fleet(fleet: Fleet, *, seed: int | None = None, cache_dir: Any = None, batch: bool = True) -> FleetRun:
    """Fly every vehicle of ``fleet`` together until all have completed or the world's time is up.

    ``seed`` replaces every member's sim seed. A separation below the fleet's
    ``collision_distance_m`` (between vehicles, or a vehicle's clearance from an obstacle
    below 0) fails the run, which still flies to its end so that the report is whole.

    With a formation, each follower flies its formation law's references instead of its own
    route (:mod:`uvpilot.sitl.formation_links`): a leader-follower follower has completed when
    its leader has and it was never lost; a consensus member when the world's time is up and
    it was never lost. A leader given ``leader_motion`` flies that speed and turn rate instead
    of its route and, like its followers, has completed when the world's time is up (it, never
    crashed; they, never lost).

    ``batch`` steps the vehicles a kind can step together in one compiled call per period (see the
    module docstring); False steps every vehicle alone (the same numbers, for comparison).
    """
    kinds, plants, pipes, routes, params = [], [], [], [], []
    loaded: dict[tuple[int, str], Any] = {}  # each parameter file read once a run (the parameters are frozen)
    for m in fleet.members:
        mission = m.mission
        kind = mission.kind
        assert mission.sim is not None
        sim = mission.sim if seed is None else replace(mission.sim, seed=seed)
        key = (id(kind), kind.params_name(mission))
        if key not in loaded:
            loaded[key] = kind.load_params(key[1])
        p = loaded[key]
        plant = kind.plant(p, sim)
        kinds.append(kind)
        params.append(p)
        plants.append(plant)
        pipes.append(kind.pipeline(p, mission, cache_dir))
        routes.append(kind.mission_route(mission))
    links = _formation(fleet, kinds, params)
    followers = set() if links is None else set(links.members)
    spec = fleet.formation
    names = [m.name for m in fleet.members]
    moving_leader = (names.index(spec.leader) if spec is not None and spec.leader_motion is not None else None)
    # who has completed when the world's time is up (not at a route's end): see the docstring
    timed = set()
    if spec is not None and (spec.kind == "consensus" or moving_leader is not None):
        timed = followers | ({moving_leader} if moving_leader is not None else set())
    world = World([m.name for m in fleet.members], plants, fleet.obstacles, compiled_separations=batch)
    n_steps = int(math.floor(fleet.duration_s * 1000.0 / plants[0].dt_ms + 1e-9))
    every = fleet.trace_every_steps
    reached: list[list[tuple[int, float]]] = [[] for _ in plants]
    done_at: list[float | None] = [None] * len(plants)
    crashed = [False] * len(plants)
    lost = [False] * len(plants)
    wall0 = time.perf_counter()
    navs = [p.nav() for p in plants]
    for i, (pipe, route, nav) in enumerate(zip(pipes, routes, navs)):
        if i in followers or i == moving_leader:
            pipe.start_follow(nav)
        else:
            pipe.start(route, nav)
    batches: list[tuple[Any, list[int]]] = []
    why: dict[int, str] = {}
    if batch:
        exclude = {i: "a formation follower, flying its formation law's references" for i in followers}
        if moving_leader is not None:
            exclude[moving_leader] = "a formation leader flying leader_motion"
        # thinned traces: each boat writes blocks of TRACE_BLOCK_ROWS rows, moved into its ThinnedTrace as they fill
        batches, why = _batches(world, kinds, pipes, plants, exclude,
                                n_steps + 1 if every == 1 else min(n_steps + 1, TRACE_BLOCK_ROWS))
    in_batch = {i for _, slots in batches for i in slots}
    alone = [i for i in range(len(plants)) if i not in in_batch]
    traces: list[Any] = [_new_trace(every, n_steps, kinds[i].trace_columns()) if every > 1 or i in alone else None
                         for i in range(len(plants))]
    tick_wall = np.zeros(n_steps)
    commands: list[Any] = [None] * len(plants)
    n_ticks = 0
    for _ in range(n_steps):
        tick0 = time.perf_counter()
        t_s = world.t_s
        if links is not None:
            for b_obj, slots in batches:
                for b, i in enumerate(slots):
                    navs[i] = b_obj.nav(b)
            links.exchange(t_s, navs)
            avoid = [AvoidObstacle(*o.position_ne_m(t_s), o.radius_m) for o in fleet.obstacles]
        for i in alone:
            kind, plant, pipe = kinds[i], plants[i], pipes[i]
            if crashed[i] or not pipe.active:
                commands[i] = plant.idle_command()
                continue
            if i in followers and not lost[i]:
                assert links is not None
                ref = links.step(i, t_s, plant.dt_s, navs[i], avoid)
                if ref.command is None:
                    lost[i] = True
                    _lost_action(fleet, i, pipe, navs[i])
                    if not pipe.active:
                        commands[i] = plant.idle_command()
                        continue
                    out = pipe.step(navs[i], plant.dt_s)
                else:
                    out = pipe.follow(navs[i], plant.dt_s, ref.command.speed_mps, ref.command.turn_rate_rad_s)
            elif i == moving_leader:
                assert spec is not None and spec.leader_motion is not None
                out = pipe.follow(navs[i], plant.dt_s, *spec.leader_motion)
            else:
                out = pipe.step(navs[i], plant.dt_s)
            g = out.guidance
            if g is not None and i not in followers:
                reached[i].extend((k, navs[i].t_s) for k in g.reached)
                if g.finished and done_at[i] is None:
                    done_at[i] = navs[i].t_s
            traces[i].append(kind.trace_row(plant, out))
            commands[i] = out.command
        reports = world.step(commands)
        for (_, slots), events in zip(batches, reports):
            for b, k, t_event in events:
                reached[slots[b]].append((k, t_event))
        for i in alone:
            if not crashed[i] and kinds[i].crashed(plants[i]):
                crashed[i] = True
                traces[i].append(plants[i].truth().columns())
            navs[i] = plants[i].nav()
        n_ticks += 1
        if every > 1:
            _take_batch_rows(batches, traces, n_ticks % TRACE_BLOCK_ROWS)
        if links is not None and spec is not None and spec.kind == "leader_follower":
            done = _done_at(done_at, batches)
            for i in followers:
                j = names.index(spec.leader_of(fleet.members[i].name))
                if done[j] is not None and done_at[i] is None and not lost[i]:
                    done_at[i] = done[j]
        finished = all(done_at[i] is not None or crashed[i] for i in alone)
        finished = finished and not any(np.isnan(b_obj.done_t).any() for b_obj, _ in batches)
        tick_wall[n_ticks - 1] = time.perf_counter() - tick0
        if finished:
            break
    wall = time.perf_counter() - wall0
    done_at = _done_at(done_at, batches)
    if every > 1:
        _take_batch_rows(batches, traces)
    for b_obj, slots in batches:
        b_obj.release()
        if every == 1:
            for b, i in enumerate(slots):
                traces[i] = Trace.over(b_obj.trace_rows(b), int(b_obj.n_rows[b]), kinds[i].trace_columns())
    runs: dict[str, SimRun] = {}
    for i, m in enumerate(fleet.members):
        completed = done_at[i] is not None
        if i in timed:
            completed = not lost[i] and not crashed[i]
        total = 0 if i in followers or i == moving_leader else len(routes[i])
        summary = kinds[i].summarise(traces[i], plants[i], completed=completed and not lost[i],
                                     reached=len(reached[i]), total=total, wall_time_s=wall)
        runs[m.name] = SimRun(summary=summary, trace=traces[i], reached_at_s=reached[i])
    sep = world.separations
    failures = []
    limit = fleet.collision_distance_m
    if limit is not None and sep.vehicles is not None and sep.vehicles.distance_m < limit:
        a, b = sep.vehicles.between
        failures.append(f"{a} and {b} came within {sep.vehicles.distance_m:.2f} m (< {limit:g} m) "
                        f"at t = {sep.vehicles.t_s:.2f} s")
    if sep.obstacle is not None and sep.obstacle.distance_m < 0.0:
        a, b = sep.obstacle.between
        failures.append(f"{a} hit {b} at t = {sep.obstacle.t_s:.2f} s")
    settle = 0.0
    if fleet.formation is not None and links is not None:
        # errors are reported after the formation has had five time constants of its gain rule to form
        if links.members:
            settle = 5.0 / min(fm.natural_frequency_rad_s for fm in links.members.values())
    if not batch:
        why = {i: "batched stepping off" for i in range(len(plants))}
    return FleetRun(runs=runs, vehicles=sep.vehicles, obstacle=sep.obstacle, collision_distance_m=limit,
                    sim_time_s=world.t_s, wall_time_s=wall, failures=failures,
                    formation={} if links is None else links.records, formation_settle_s=settle,
                    batched=tuple(names[i] for i in sorted(in_batch)),
                    per_vehicle={names[i]: why[i] for i in sorted(why)}, tick_wall_s=tick_wall[:n_ticks])


#: rows a batched boat writes between two moves into its ThinnedTrace (a fleet with trace_every_s)
TRACE_BLOCK_ROWS = 512


def _new_trace(every: int, n_steps: int, columns: tuple[tuple[str, str], ...]) -> Trace:
    """A vehicle's trace: every row, or one row in ``every`` (a ThinnedTrace); room for the whole run's (and a
    crash's row), and a vehicle stepped alone reduces its rows TRACE_BLOCK_ROWS at a time."""
    if every == 1:
        return Trace(n_steps + 1, columns)
    return ThinnedTrace(every, columns, block_rows=min(n_steps + 2, TRACE_BLOCK_ROWS), capacity=n_steps // every + 2)


def _take_batch_rows(batches: list[tuple[Any, list[int]]], traces: list[Any], phase: int | None = None) -> None:
    """Move the rows batched boats wrote since their last move into their ThinnedTraces, and empty their blocks:
    every boat's (``phase`` None), or those of the boats whose place in their batch is ``phase`` modulo
    :data:`TRACE_BLOCK_ROWS`. Called with each tick's count modulo it, a boat's rows move every
    TRACE_BLOCK_ROWS ticks (it writes at most one a tick: its block never overflows, and
    UsvFleetBatch.step refuses to step a boat whose block is full), a few boats a tick instead of the
    whole fleet's in one long tick."""
    for b_obj, slots in batches:
        places = range(len(slots)) if phase is None else range(phase, len(slots), TRACE_BLOCK_ROWS)
        for b in places:
            traces[slots[b]].append_rows(b_obj.trace_rows(b)[:int(b_obj.n_rows[b])])
            b_obj.n_rows[b] = 0


def _done_at(done_at: list[float | None], batches: list[tuple[Any, list[int]]]) -> list[float | None]:
    """When each vehicle completed its route (None: not yet), the batches' boats included."""
    done = list(done_at)
    for b_obj, slots in batches:
        for b, t_done in enumerate(b_obj.done_t.tolist()):
            done[slots[b]] = None if math.isnan(t_done) else t_done
    return done
