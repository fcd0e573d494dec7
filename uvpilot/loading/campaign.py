"""Campaign spec files -> :class:`uvpilot.campaign.spec.CampaignSpec`, and a results directory's journal.

A spec is YAML (the shipped ones are ``uvpilot/shipped/campaigns/<name>.yaml``)::

    mission: thesis/aftc-scenario1   # the base mission: a path (from this file's folder) or a shipped name
    duration_s: 400                  # optional: replaces the mission's sim.duration_s
    laws: [adaptive-ftc, los-heading]
    seeds: [1, 2]                    # optional: sim.seed of each case (the noise); absent: the mission's
    base_disturbances: drop          # keep (default) | drop the mission's sim.disturbances
    faults:                          # optional: each entry a grid of one fault kind (absent: fault-free)
      - kind: loe                    # the kind's fault kinds (uvpilot/models/faults.py): loe, bias, stuck, outage
        actuator: rudder             # the kind's key and choices of sim.faults[] (a quadrotor: motor); or a list
        value: {from: 0, to: 0.9, count: 4}
        start_s: [20, 110, 200]
        end_s: .inf                  # optional, one number
    current: {speed_mps: [0, 0.5], direction_deg: 30}   # a kind with a sea current
    waves: [null, {gain: ..., ...}]  # a kind with waves: the alternatives (null: calm water)
    start: [{north_m: 0, ...}]       # the alternatives of the kind's sim.start
    sample: {count: 3, seed: 7}      # needed by a random axis: draws per grid point, the generator's seed

An axis is one number, a list of numbers, ``{from, to, count}`` (evenly spaced, both ends
in) or ``{min, max}`` (drawn uniformly for each sample). A load returns a complete spec or
raises :class:`uvpilot.errors.MissionError` with the file, the line and the dotted field:
an unknown fault kind or law, a size out of its kind's range, an empty list, an onset
after the run's end, an axis the vehicle does not have. Nothing runs then.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import replace
from decimal import Decimal
from pathlib import Path
from typing import Any

from uvpilot import shipped
from uvpilot.campaign.spec import Axis, CampaignSpec, FaultAxes, Grid, Uniform
from uvpilot.errors import MissionError
from uvpilot.loading.files import read_text
from uvpilot.loading.missions import load_mission
from uvpilot.models.faults import FAULT_KINDS
from uvpilot.schema_fields import Field
from uvpilot.vehicles.campaign_axes import campaign_axes
from uvpilot.vehicles.campaign_case import CampaignAxes
from uvpilot.yaml_source import Item, Section, YamlMap, YamlSeq, describe, load_yaml

__all__ = ["ROOT_KEYS", "FAULT_KEYS", "load_campaign", "parse_campaign", "campaign_path", "read_journal",
           "read_marker"]

ROOT_KEYS = ("mission", "duration_s", "laws", "seeds", "base_disturbances", "faults", "current", "waves", "start",
             "sample")
#: a faults[] entry's keys beside the kind's target key (actuator, motor)
FAULT_KEYS = ("kind", "value", "start_s", "end_s")
_GRID_KEYS = ("from", "to", "count")
_RANDOM_KEYS = ("min", "max")

_DURATION = Field("duration_s", unit="s", gt=0)
_START_S = Field("start_s", unit="s", ge=0)
_END_S = Field("end_s", unit="s", gt=0, allow_inf=True)


def campaign_path(text: str) -> str:
    """A command-line spec: ``text`` when that file exists, else the shipped campaign of that name."""
    found = shipped.campaign_file(text) if not Path(text).exists() else None
    return text if found is None else str(found)


def load_campaign(path: str | Path) -> CampaignSpec:
    """Read and check the campaign spec ``path`` (see the module docstring)."""
    source = str(path)
    return parse_campaign(read_text(path, MissionError), source)


def parse_campaign(text: str, source: str) -> CampaignSpec:
    """The campaign in YAML ``text``; ``source`` names it in errors, and a relative mission is found from its folder."""
    value = load_yaml(text, source)
    root = Section.root(value, source=source, error=MissionError, allowed=ROOT_KEYS)
    mission, mission_text = _read_mission(root, Path(source).parent)
    axes = campaign_axes(mission.kind)
    if axes is None:
        root.fail_key("mission", f"vehicle {mission.kind.name} has no campaign axes (its faults, laws and world "
                                 f"are not described for a campaign)")
    duration_s = None if not root.has("duration_s") else _DURATION.read(root)
    run_s = mission.sim.duration_s if duration_s is None else duration_s
    laws = tuple(_read_laws(root, axes, mission))
    seeds = _read_seeds(root)
    faults_it = root.optional("faults")
    faults = () if faults_it is None else tuple(_read_fault(it, axes, mission, run_s)
                                                for it in _nonempty(faults_it, "fault entries").items())
    speed = direction = None
    cur = root.optional("current")
    if cur is not None:
        if axes.current is None:
            root.fail_key("current", f"vehicle {mission.kind.name} has no sea current to vary")
        sec = cur.section(("speed_mps", "direction_deg"))
        # the kind's own current fields, their bounds and the degrees they are written in
        speed = _read_axis(sec, axes.current.field("speed_mps"))
        direction = _read_axis(sec, axes.current.field("direction_deg"))
    waves = _read_alternatives(root, "waves", axes.waves, mission, nullable=True)
    starts = _read_alternatives(root, "start", axes.start, mission, nullable=False)
    samples, sample_seed = _read_sample(root, faults, speed, direction)
    drop = root.choice("base_disturbances", ("keep", "drop"), "keep") == "drop"
    fingerprint = hashlib.sha256(json.dumps([text, mission_text]).encode()).hexdigest()
    return CampaignSpec(source=source, name=Path(source).stem, mission=mission, laws=laws, faults=faults,
                        seeds=seeds, current_speed_mps=speed, current_direction_rad=direction, waves=waves,
                        starts=starts, samples=samples, sample_seed=sample_seed, duration_s=duration_s,
                        drop_disturbances=drop, fingerprint=fingerprint)


def _nonempty(it: Item, what: str) -> Item:
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of {what}, got {describe(it.value)}")
    if not it.value:
        it.fail(f"expected at least one of the {what}, got an empty list (an empty grid has no case)")
    return it


def _read_mission(root: Section, base_dir: Path) -> tuple[Any, str]:
    name = root.string("mission")
    p = Path(name)
    path = p if p.is_absolute() else base_dir / p
    if not path.is_file():
        found = shipped.mission_file(name)
        if found is None:
            root.fail_key("mission", f"no mission file {path} and no shipped mission {name!r}")
        path = found
    mission = load_mission(path)
    if mission.sim is None:
        root.fail_key("mission", f"mission {name} has no sim: world for the cases to fly in")
    return mission, read_text(path, MissionError)


def _read_laws(root: Section, axes: CampaignAxes, mission: Any) -> list[str]:
    out = []
    for it in _nonempty(root.item("laws"), "control laws").items():
        if not isinstance(it.value, str):
            it.fail(f"expected a control law's name, got {describe(it.value)}")
        why = axes.law_problem(mission, it.value)
        if why is not None:
            it.fail(why)
        if it.value in out:
            it.fail(f"law {it.value} is listed twice")
        out.append(it.value)
    return out


def _read_seeds(root: Section) -> tuple[int, ...] | None:
    it = root.optional("seeds")
    if it is None:
        return None
    out = []
    for s in _nonempty(it, "seeds").items():
        if not isinstance(s.value, int) or isinstance(s.value, bool) or s.value < 0:
            s.fail(f"expected an integer >= 0, got {describe(s.value)}")
        out.append(int(s.value))
    return tuple(out)


def _read_axis(sec: Section, f: Field, *, required: bool = False) -> Axis | None:
    """``sec[f.key]`` as an axis (module docstring), each number within ``f``'s bounds."""
    if not sec.has(f.key):
        if required:
            sec.item(f.key)  # the missing-key error
        return None
    it = sec.item(f.key)
    v = it.value
    if isinstance(v, YamlSeq):
        _nonempty(it, f"{f.key} values")
        return Grid(tuple(f.read_item(x) for x in it.items()))
    if isinstance(v, YamlMap):
        if any(k in v for k in _RANDOM_KEYS):
            rs = it.section(_RANDOM_KEYS)
            lo = _bound(rs, f, "min")
            hi = _bound(rs, f, "max")
            if not lo <= hi:
                rs.fail_key("max", f"expected max >= min = {_yaml(f, lo):g}, got {_yaml(f, hi):g}")
            return Uniform(lo, hi)
        gs = it.section(_GRID_KEYS)
        raw = replace(f, convert=None)  # spaced in the file's units (degrees), converted after
        a, b = _bound(gs, raw, "from"), _bound(gs, raw, "to")
        n = gs.integer("count", ge=1)
        if n == 1 and a != b:
            gs.fail_key("count", "count 1 takes one value: expected from == to, or count >= 2")
        return Grid(tuple(_internal(f, x) for x in _spaced(a, b, n)))
    return Grid((f.read_item(it),))


def _spaced(a: float, b: float, n: int) -> list[float]:
    """``n`` evenly spaced numbers from ``a`` to ``b``, both ends in, spaced in decimal as written (from 0 to
    0.4 by 4 steps gives 0.3, not the 0.30000000000000004 of 0.4 * 3 / 4 in binary)."""
    if n == 1:
        return [a]
    da, db = Decimal(repr(a)), Decimal(repr(b))
    return [float(da + (db - da) * i / (n - 1)) for i in range(n)]


def _internal(f: Field, v: float) -> float:
    return v if f.convert is None else f.convert.to_internal(v)


def _bound(sec: Section, f: Field, key: str) -> float:
    return f.read_item(sec.item(key))


def _yaml(f: Field, v: float) -> float:
    return f.to_yaml(v)


def _read_fault(it: Item, axes: CampaignAxes, mission: Any, run_s: float) -> FaultAxes:
    target_key = axes.fault_target_key
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a fault entry {{kind, {target_key}, value, start_s}}, got {describe(it.value)}")
    sec = it.section(("kind", target_key, "value", "start_s", "end_s"))
    kind = sec.choice("kind", FAULT_KINDS)
    targets = _read_targets(sec, target_key, axes.fault_targets)
    value: Axis | None = None
    if kind == "loe":
        value = _read_axis(sec, Field("value", ge=0, le=1), required=True)
    elif kind == "bias":
        value = _read_axis(sec, Field("value"), required=True)
    elif kind == "stuck":
        bounds = [axes.stuck_bounds(mission, t) for t in targets]
        lo = max((b[0] for b in bounds if b[0] is not None), default=None)
        hi = min((b[1] for b in bounds if b[1] is not None), default=None)
        value = _read_axis(sec, Field("value", ge=lo, le=hi))
    elif sec.has("value"):
        sec.fail_key("value", "an outage takes no value (the actuator's output is 0)")
    start = _read_axis(sec, replace(_START_S, lt=run_s), required=True)
    end_s = _END_S.read(sec, math.inf)
    highest = max(start.values) if isinstance(start, Grid) else start.high  # type: ignore[union-attr]
    if end_s <= highest:
        sec.fail_key("end_s", f"expected end_s after every onset (> {highest:g} s), got {end_s:g}")
    return FaultAxes(kind=kind, targets=targets, value=value, start_s=start, end_s=end_s)


def _read_targets(sec: Section, key: str, choices: tuple[str, ...]) -> tuple[str, ...]:
    it = sec.item(key)
    items = list(_nonempty(it, f"{key}s").items()) if isinstance(it.value, YamlSeq) else [it]
    out = []
    for t in items:
        if not isinstance(t.value, str) or t.value not in choices:
            t.fail(f"expected one of {', '.join(choices)}; got {describe(t.value)}")
        out.append(t.value)
    return tuple(out)


def _read_alternatives(root: Section, key: str, record: Any, mission: Any, *, nullable: bool) -> tuple[Any, ...] | None:
    it = root.optional(key)
    if it is None:
        return None
    if record is None:
        root.fail_key(key, f"vehicle {mission.kind.name} has no {key} to vary")
    out = []
    for alt in _nonempty(it, f"{key} alternatives").items():
        if alt.value is None and nullable:
            out.append(None)
            continue
        out.append(record.read(alt.section(record.keys)))
    return tuple(out)


def _is_random(axis: Axis | None) -> bool:
    return isinstance(axis, Uniform)


def _read_sample(root: Section, faults: tuple[FaultAxes, ...], speed: Axis | None,
                 direction: Axis | None) -> tuple[int, int]:
    random = any(_is_random(a) for f in faults for a in (f.value, f.start_s)) or _is_random(speed) \
        or _is_random(direction)
    sec = root.section("sample", ("count", "seed"))
    if sec is None:
        if random:
            root.fail("a random axis ({min, max}) needs sample: {count: N, seed: S}, the draws per grid point "
                      "and the seed of their generator")
        return 1, 0
    if not random:
        sec.fail("sample: draws random axes, and this campaign has none (give an axis as {min: ..., max: ...})")
    return sec.integer("count", ge=1), sec.integer("seed", ge=0)


# ---------------------------------------------------------------- the results directory

def read_marker(path: Path) -> dict[str, Any] | None:
    """The campaign marker of a results directory (its spec's fingerprint), None when absent."""
    if not path.exists():
        return None
    try:
        value = json.loads(read_text(path, MissionError))
    except json.JSONDecodeError as exc:
        raise MissionError(f"not a campaign marker ({exc.msg})", file=str(path), line=exc.lineno) from None
    if not isinstance(value, dict) or not isinstance(value.get("fingerprint"), str):
        raise MissionError("not a campaign marker (expected a JSON object with a fingerprint)", file=str(path))
    return value


def read_journal(path: Path) -> dict[str, dict[str, Any]]:
    """The finished cases of a journal (one JSON row a line), by case id.

    A last line cut short (the run was stopped while writing it) is dropped: that case runs again.
    """
    if not path.exists():
        return {}
    out: dict[str, dict[str, Any]] = {}
    lines = read_text(path, MissionError, max_bytes=None).splitlines()
    for i, line in enumerate(lines, start=1):
        try:
            row = json.loads(line)
        except json.JSONDecodeError as exc:
            if i == len(lines):
                break
            raise MissionError(f"a journal row is not JSON ({exc.msg})", file=str(path), line=i) from None
        if not isinstance(row, dict) or "case_id" not in row:
            raise MissionError("a journal row without a case_id", file=str(path), line=i)
        out[row["case_id"]] = row
    return out
