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
from uvpilot.sitl.trace import Trace

__all__ = ["Separation", "SeparationMonitor", "World", "FleetRun", "run_fleet"]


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


class World:
    """The plants of ``names`` and the obstacles, stepped together; every plant has the same period."""

    def __init__(self, names: Sequence[str], plants: Sequence[Any], obstacles: Sequence[Obstacle] = ()) -> None:
        if len(names) != len(plants) or not plants:
            raise ValueError("a world needs one name per plant and at least one plant")
        periods = {p.dt_ms for p in plants}
        if len(periods) != 1:
            raise ValueError(f"every vehicle of a world steps with one period; got {sorted(periods)} ms")
        self.names = tuple(names)
        self.plants = tuple(plants)
        self.obstacles = tuple(obstacles)
        self.dt_s = self.plants[0].dt_s
        self.separations = SeparationMonitor(self.names, self.obstacles)
        self.separations.update(self.t_s, self.positions_ned_m())

    @property
    def t_s(self) -> float:
        return float(self.plants[0].t_s)

    def positions_ned_m(self) -> np.ndarray:
        return np.array([p.position_ned_m() for p in self.plants], dtype=float)

    def obstacle_positions_ne_m(self) -> list[tuple[float, float]]:
        return [o.position_ne_m(self.t_s) for o in self.obstacles]

    def step(self, commands: Sequence[Any]) -> None:
        """Advance every plant one period under its command, then note the separations."""
        for plant, cmd in zip(self.plants, commands, strict=True):
            plant.step(cmd)
        self.separations.update(self.t_s, self.positions_ned_m())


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
        }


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


def run_fleet(fleet: Fleet, *, seed: int | None = None, cache_dir: Any = None) -> FleetRun:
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
    """
    kinds, plants, pipes, routes, params = [], [], [], [], []
    for m in fleet.members:
        mission = m.mission
        kind = mission.kind
        assert mission.sim is not None
        sim = mission.sim if seed is None else replace(mission.sim, seed=seed)
        p = kind.load_params(kind.params_name(mission))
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
    world = World([m.name for m in fleet.members], plants, fleet.obstacles)
    n_steps = int(math.floor(fleet.duration_s * 1000.0 / plants[0].dt_ms + 1e-9))
    traces = [Trace(n_steps + 1, k.trace_columns()) for k in kinds]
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
    for _ in range(n_steps):
        t_s = world.t_s
        if links is not None:
            links.exchange(t_s, navs)
            avoid = [AvoidObstacle(*o.position_ne_m(t_s), o.radius_m) for o in fleet.obstacles]
        commands = []
        for i, (kind, plant, pipe) in enumerate(zip(kinds, plants, pipes)):
            if crashed[i] or not pipe.active:
                commands.append(plant.idle_command())
                continue
            if i in followers and not lost[i]:
                assert links is not None
                ref = links.step(i, t_s, plant.dt_s, navs[i], avoid)
                if ref.command is None:
                    lost[i] = True
                    _lost_action(fleet, i, pipe, navs[i])
                    if not pipe.active:
                        commands.append(plant.idle_command())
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
            commands.append(out.command)
        world.step(commands)
        for i, (kind, plant) in enumerate(zip(kinds, plants)):
            if not crashed[i] and kind.crashed(plant):
                crashed[i] = True
                traces[i].append(plant.truth().columns())
        navs = [p.nav() for p in plants]
        if links is not None and spec is not None and spec.kind == "leader_follower":
            for i in followers:
                j = names.index(spec.leader_of(fleet.members[i].name))
                if done_at[j] is not None and done_at[i] is None and not lost[i]:
                    done_at[i] = done_at[j]
        if all(d is not None or c for d, c in zip(done_at, crashed)):
            break
    wall = time.perf_counter() - wall0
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
    return FleetRun(runs=runs, vehicles=sep.vehicles, obstacle=sep.obstacle, collision_distance_m=limit,
                    sim_time_s=world.t_s, wall_time_s=wall, failures=failures,
                    formation={} if links is None else links.records, formation_settle_s=settle)
