"""Fleet YAML -> a validated, frozen :class:`Fleet`: several vehicles, each with its own mission, in one world.

A fleet file lists vehicles; each has a name, a MAVLink system id and a mission, given
inline (the same keys as a mission file) or as a path to a mission file (relative to the
fleet file). The system id (1..255) may be left out where no vehicle is on a link: a world
flown in one process (``uvpilot sim``) without a formation, which may then hold more than
255 vehicles; a fleet served over MAVLink (``uvpilot sitl --world``), or with a formation,
needs every vehicle's. The world may hold obstacles, static or moving at a constant velocity::

    name: three boats on crossing lanes        # optional
    collision_distance_m: 3.0                  # optional: a separation below it fails the run
    trace_every_s: 1.0                         # optional: keep one trace row a second (default: every step)
    vehicles:
      - name: alpha
        system_id: 1
        mission: fleet/alpha.yaml              # a mission file
      - name: bravo
        system_id: 2
        mission:                               # or inline
          vehicle: usv
          vessel: thesis-3.1
          ...
      - grid: {name: boat, count: 100, spacing_m: 80, mission: fleet/square.yaml}   # or many (fleet_grid)
    obstacles:
      - {name: buoy, north_m: 60, east_m: 40, radius_m: 2}
      - {name: ferry, north_m: 150, east_m: -50, radius_m: 8, velocity: {north_mps: 0, east_mps: 0.5}}
    formation: {...}                           # optional: see uvpilot.loading.formation
    losses:                                    # optional: a vehicle's radio falls silent (both ways)
      - {vehicle: charlie, at_s: 120}

Every vehicle lives in one local frame, so all missions must share one ``home``, and
the world steps them together, so all their ``sim.dt_s`` must be equal. The world runs
until every vehicle has completed its mission or the longest ``sim.duration_s`` has
passed. ``trace_every_s`` (a whole number of periods) thins every vehicle's trace to one row per
that many seconds, for a long run of a large fleet: the summaries still cover every step
(:class:`uvpilot.sitl.trace.ThinnedTrace`). Errors name the file, the line and the field (``fleet.yaml:14:
vehicles[1].mission.speed_mps: ...``); nothing half-loaded runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from uvpilot.errors import MissionError
from uvpilot.formation.spec import FormationSpec
from uvpilot.loading.fleet_grid import GRID_KEYS, grid_places, read_grid
from uvpilot.loading.formation import read_formation
from uvpilot.loading.files import read_mission_text
from uvpilot.loading.missions import load_mission, mission_from_item
from uvpilot.mission import Mission
from uvpilot.wording import counted
from uvpilot.yaml_source import Item, Section, YamlMap, load_yaml

__all__ = ["Obstacle", "FleetMember", "LinkLoss", "Fleet", "is_fleet_text", "parse_fleet", "load_fleet", "describe_fleet"]

_TOP_KEYS = ("name", "vehicles", "obstacles", "collision_distance_m", "trace_every_s", "formation", "losses")
_MEMBER_KEYS = ("name", "system_id", "mission")
_OBSTACLE_KEYS = ("name", "north_m", "east_m", "radius_m", "velocity")


@dataclass(frozen=True)
class Obstacle:
    """A disc in the local frame (about the fleet's home), moving at a constant velocity from t = 0."""

    name: str
    north_m: float
    east_m: float
    radius_m: float
    north_mps: float = 0.0
    east_mps: float = 0.0

    def position_ne_m(self, t_s: float) -> tuple[float, float]:
        return (self.north_m + self.north_mps * t_s, self.east_m + self.east_mps * t_s)


@dataclass(frozen=True)
class FleetMember:
    name: str
    #: its MAVLink system id; None: none given (a vehicle of an in-process world only)
    system_id: int | None
    mission: Mission


@dataclass(frozen=True)
class LinkLoss:
    """From ``at_s`` on, ``vehicle`` neither hears nor is heard by the others (a lost member)."""

    vehicle: str
    at_s: float


@dataclass(frozen=True)
class Fleet:
    """A loaded fleet; see the module docstring for the YAML."""

    source: str
    name: str
    members: tuple[FleetMember, ...]
    obstacles: tuple[Obstacle, ...]
    collision_distance_m: float | None
    formation: FormationSpec | None = None
    losses: tuple[LinkLoss, ...] = ()
    #: one trace row kept per this many seconds (a whole number of the members' sim.dt_s); None: every step
    trace_every_s: float | None = None

    @property
    def trace_every_steps(self) -> int:
        """How many steps apart the kept trace rows are (1: every step)."""
        if self.trace_every_s is None:
            return 1
        sim = self.members[0].mission.sim
        assert sim is not None
        return int(round(self.trace_every_s / sim.dt_s))

    @property
    def duration_s(self) -> float:
        """The world's end: the longest of the members' ``sim.duration_s``."""
        return max(m.mission.sim.duration_s for m in self.members if m.mission.sim is not None)

    @property
    def dt_s(self) -> float:
        sim = self.members[0].mission.sim
        assert sim is not None
        return sim.dt_s


def is_fleet_text(text: str) -> bool:
    """Whether YAML text is a fleet file (a top-level ``vehicles:`` list) rather than one mission."""
    try:
        value = load_yaml(text, "<probe>")
    except MissionError:
        return False
    return isinstance(value, YamlMap) and "vehicles" in value and "vehicle" not in value


def _read_obstacle(it: Item) -> Obstacle:
    sec = it.section(_OBSTACLE_KEYS)
    radius = sec.number("radius_m", gt=0)
    vel = sec.section("velocity", ("north_mps", "east_mps"))
    vn = 0.0 if vel is None else vel.number("north_mps", 0.0)
    ve = 0.0 if vel is None else vel.number("east_mps", 0.0)
    return Obstacle(name=sec.string("name"), north_m=sec.number("north_m"), east_m=sec.number("east_m"),
                    radius_m=radius, north_mps=vn, east_mps=ve)


def _read_mission(m_item: Item, base_dir: Path) -> Mission:
    """A member's (or a grid's) ``mission:``: a file relative to the fleet file, or inline; it must have a sim."""
    if isinstance(m_item.value, str):
        path = Path(m_item.value).expanduser()
        path = path if path.is_absolute() else base_dir / path
        if not path.is_file():
            m_item.fail(f"expected a mission file or an inline mission; no file {path}")
        mission = load_mission(path)
    else:
        mission = mission_from_item(m_item, base_dir)
    if mission.sim is None:
        m_item.fail("a fleet member's mission needs a sim: section (its start, environment and faults)")
    return mission


@dataclass(frozen=True)
class _Entry:
    """Where a vehicle was written, for errors about it: its entry's mapping and the key of its system id."""

    sec: Section
    id_key: str


def _read_members(it: Item, base_dir: Path) -> list[tuple[FleetMember, _Entry]]:
    """One entry of ``vehicles:``: a vehicle, or a grid of them (:mod:`uvpilot.loading.fleet_grid`)."""
    if isinstance(it.value, YamlMap) and "grid" in it.value:
        sec = it.section(("grid",)).section("grid", GRID_KEYS, required=True)
        assert sec is not None
        spec = read_grid(sec)
        m_item = sec.item("mission")
        mission = _read_mission(m_item, base_dir)
        assert mission.sim is not None
        out = []
        for place in grid_places(spec):
            try:
                moved = mission.moved(place.north_m, place.east_m, seed=mission.sim.seed + place.index)
            except ValueError as exc:
                m_item.fail(f"{place.name}: {exc}")
            out.append((FleetMember(name=place.name, system_id=place.system_id, mission=moved),
                        _Entry(sec, "system_ids_from")))
        return out
    sec = it.section(_MEMBER_KEYS)
    name = sec.string("name")
    sid = sec.integer("system_id", ge=1, le=255) if sec.has("system_id") else None
    mission = _read_mission(sec.item("mission"), base_dir)
    return [(FleetMember(name=name, system_id=sid, mission=mission), _Entry(sec, "system_id"))]


def parse_fleet(text: str, source: str, *, base_dir: str | Path | None = None,
                need_system_ids: bool = False) -> Fleet:
    """Parse a fleet from YAML text; MissionError (file, line, field) on anything wrong.

    ``need_system_ids``: the fleet is to be served over MAVLink, so every vehicle must have its system id.
    """
    if base_dir is None:
        base_dir = Path(source).parent if Path(source).is_file() else Path.cwd()
    value = load_yaml(text, source)
    root = Section.root(value, source=source, error=MissionError, allowed=_TOP_KEYS)
    items = list(root.item("vehicles").items())
    if not items:
        root.fail_key("vehicles", "expected at least one vehicle")
    members: list[FleetMember] = []
    entries: list[_Entry] = []
    names: dict[str, FleetMember] = {}
    ids: dict[int, FleetMember] = {}
    for m, entry in (pair for it in items for pair in _read_members(it, Path(base_dir))):
        sec = entry.sec
        if m.name in names:
            sec.fail_key("name", f"expected a name no other vehicle has; {m.name!r} is taken")
        if m.system_id is not None and m.system_id in ids:
            sec.fail_key(entry.id_key, f"expected a system id no other vehicle has; {m.system_id} is "
                                       f"{ids[m.system_id].name}'s")
        names[m.name] = m
        if m.system_id is not None:
            ids[m.system_id] = m
        if members:
            first = members[0].mission
            if m.mission.home != first.home:
                sec.fail_key("mission", f"expected the same home as {members[0].name} (one local frame for the "
                                        f"world): {first.home}, got {m.mission.home}")
            assert first.sim is not None and m.mission.sim is not None
            if m.mission.sim.dt_s != first.sim.dt_s:
                sec.fail_key("mission", f"expected sim.dt_s {first.sim.dt_s:g} s as {members[0].name}'s (the world "
                                        f"steps every vehicle together), got {m.mission.sim.dt_s:g}")
        members.append(m)
        entries.append(entry)
    obstacles: list[Obstacle] = []
    obs = root.optional("obstacles")
    if obs is not None:
        for it in obs.items():
            o = _read_obstacle(it)
            if any(p.name == o.name for p in obstacles) or any(m.name == o.name for m in members):
                it.section(_OBSTACLE_KEYS).fail_key("name", f"expected a name nothing else has; {o.name!r} is taken")
            obstacles.append(o)
    collision = None
    if root.has("collision_distance_m"):
        collision = root.number("collision_distance_m", gt=0)
    trace_every = None
    if root.has("trace_every_s"):
        trace_every = root.number("trace_every_s", gt=0)
        dt_s = members[0].mission.sim.dt_s if members and members[0].mission.sim is not None else None
        if dt_s is not None:
            k = round(trace_every / dt_s)
            if k < 1 or abs(k * dt_s - trace_every) > 1e-9 * max(1.0, trace_every):
                root.fail_key("trace_every_s", f"expected a whole number of the vehicles' sim.dt_s ({dt_s:g} s), "
                                               f"got {trace_every:g}")
    name = root.string("name", Path(source).stem)
    formation = read_formation(root, {m.name: m.mission.kind for m in members})
    if formation is not None or need_system_ids:
        why = ("a fleet with a formation needs each vehicle's (its neighbours hear it by it)" if formation is not None
               else "a vehicle served over MAVLink needs its own, 1..255")
        for m, entry in zip(members, entries):
            if m.system_id is None:
                entry.sec.fail(f"missing required key {entry.id_key!r}: {why}")
    losses: list[LinkLoss] = []
    lost_items = root.optional("losses")
    if lost_items is not None:
        names = [m.name for m in members]
        for it in lost_items.items():
            sec = it.section(("vehicle", "at_s"))
            who = sec.string("vehicle")
            if who not in names:
                sec.fail_key("vehicle", f"expected a vehicle of the fleet ({', '.join(names)}), got {who!r}")
            if any(x.vehicle == who for x in losses):
                sec.fail_key("vehicle", f"expected one loss per vehicle; {who!r} is already lost")
            losses.append(LinkLoss(who, sec.number("at_s", ge=0)))
    return Fleet(source=source, name=name, members=tuple(members), obstacles=tuple(obstacles),
                 collision_distance_m=collision, formation=formation, losses=tuple(losses), trace_every_s=trace_every)


def load_fleet(path: str | Path, *, need_system_ids: bool = False) -> Fleet:
    """Read and validate a fleet file (``need_system_ids``: see :func:`parse_fleet`)."""
    return parse_fleet(read_mission_text(path), str(path), need_system_ids=need_system_ids)


#: a fleet of more vehicles than this is described by its first three and a count of the others
_NAMED_IN_DESCRIPTION = 8


def describe_fleet(fleet: Fleet) -> str:
    """The line ``uvpilot mission validate`` prints for a valid fleet."""
    shown = fleet.members if len(fleet.members) <= _NAMED_IN_DESCRIPTION else fleet.members[:3]
    kinds = ", ".join(f"{m.name} ({m.mission.vehicle}" + (f", system {m.system_id})" if m.system_id else ")")
                      for m in shown)
    if len(shown) < len(fleet.members):
        kinds += f" and {len(fleet.members) - len(shown)} more"
    return (f"{fleet.source}: ok: fleet {fleet.name!r}, {len(fleet.members)} vehicles: {kinds}; "
            f"{counted(len(fleet.obstacles), 'obstacle')}, sim {fleet.duration_s:g} s"
            + (f", a trace row every {fleet.trace_every_s:g} s" if fleet.trace_every_s is not None else ""))

