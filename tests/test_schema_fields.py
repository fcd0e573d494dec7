"""Every declared mission and config record: written, read back equal, every field on both sides, errors.

The records come from the declarations themselves (each schema module's ``RECORDS``), so a
record or a field added to a declaration is tested here without a line of test added. For
each record a sample is built with every field away from its default; the writer's flow
mapping of it must read back equal, must name every declared key, and the reader must
notice each key's removal. Errors are checked for FILE:LINE and the dotted field.
"""

from __future__ import annotations

import importlib
import importlib.util
import math
from dataclasses import replace
from typing import Any

import pytest

from uvpilot import config, mission, param_sections
from uvpilot.errors import MissionError
from uvpilot.loading.missions import parse_mission
from uvpilot.mission_formats import yaml_writer
from uvpilot.models.disturbance import DisturbanceSpec
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import ForceDisturbance
from uvpilot.schema_fields import DEGREES, Field, Record, degrees_of, format_degrees
from uvpilot.vehicles.quadrotor import schema as quad
from uvpilot.vehicles.usv import schema as usv
from uvpilot.vehicles.registry import KIND_NAMES
from uvpilot.yaml_source import MISSING, Item, Section, load_yaml

#: each kind's own records, from ``uvpilot/vehicles/<kind>/schema.py`` (a kind added to the registry joins here)
KIND_SCHEMAS = {name: importlib.import_module(f"uvpilot.vehicles.{name}.schema") for name in KIND_NAMES
                if importlib.util.find_spec(f"uvpilot.vehicles.{name}.schema") is not None}
RECORDS = (mission.RECORDS + param_sections.RECORDS + config.RECORDS
           + tuple(r for m in KIND_SCHEMAS.values() for r in m.RECORDS))
#: all but the records in which several keys fill one attribute (the key names the case, as the
#: disturbance's accel_mps2 / amplitude_rad_s2): only their own reader reads those, tested below
GENERIC = [r for r in RECORDS if len({f.attr for f in r.fields}) == len(r.fields)]

#: numbers exact in float32, in degE7 and in 1e-4 m, so every wire rounding keeps them (0.04 s: a step)
_NUMBERS = (2.5, 0.375, 0.75, 1.625, 7.0, 12.25, -0.5, 45.5, 0.04)
_INTEGERS = (3, 2, 5, 7, 1000, 1200, 1800)
#: samples a record's own checks need (min <= speed <= max, beta_min < beta_max ...), in YAML units
_SAMPLE_OVERRIDES: dict[str, dict[str, Any]] = {
    "sim.current": {"kind": "gauss_markov", "speed_mps": 2.5, "min_mps": 0.375, "max_mps": 7.0},
    "guidance.alos": {"beta_max_deg": 45.5, "beta_min_deg": -0.5},
    "guidance.lookahead": {"min_m": 0.75, "max_m": 7.0},
    "sim.battery": {"start_s": 0.375, "end_s": 2.5},
    "autopilot.rc": {"pwm_min": 1000, "pwm_trim": 1200, "pwm_max": 1800},
    "failsafe": {"battery_low_fraction": 0.375, "battery_clear_fraction": 0.75},
    "sim.faults[]": {"kind": "loe", "value": 0.375, "start_s": 0.75, "end_s": 7.0},
    "log": {"max_bytes": 1048576},  # above its 64 KiB floor
    "control.resynthesis": {"band": 0.375, "rearm_change": 0.75},  # rearm_change > band
}


def _fits(f: Field, v: float) -> bool:
    ok = ((f.gt is None or v > f.gt) and (f.ge is None or v >= f.ge)
          and (f.lt is None or v < f.lt) and (f.le is None or v <= f.le))
    return ok and (f.wire is None or f.wire(v) == v)


def sample_yaml_value(record: Record, f: Field) -> Any:
    """A YAML value of ``f`` within its bounds and away from its default."""
    override = _SAMPLE_OVERRIDES.get(record.name, {})
    if f.key in override:
        return override[f.key]
    default = record.default_of(f)
    if f.type == "number":
        return next(v for v in _NUMBERS if _fits(f, v) and f.to_yaml(default) != v)
    if f.type == "integer":
        return next(v for v in _INTEGERS if _fits(f, v) and v != default)
    if f.type == "choice":
        return next(c for c in f.choices if c != default)
    if f.type == "boolean":
        return not default
    return "sample-name"


def internal(f: Field, v: Any) -> Any:
    return f.convert.to_internal(v) if f.convert is not None and f.type == "number" else v


def sample_values(record: Record) -> dict[str, Any]:
    """``{attr: internal value}``, every field away from its default."""
    return {f.attr: internal(f, sample_yaml_value(record, f)) for f in record.fields}


def section_of(text: str, path: str, allowed: tuple[str, ...], source: str = "x.yaml") -> Section:
    """The mapping ``text`` read as the section at ``path`` (its lines are the text's)."""
    value = load_yaml(text, source)
    return Section(value, path=path, line=value.line, source=source, error=MissionError, allowed=allowed)


def read_back(record: Record, text: str) -> Any:
    sec = section_of(text, "x", record.keys)
    return record.read_values(sec) if record.cls is None else record.read(sec)


def expected_of(record: Record, values: dict[str, Any]) -> Any:
    if record.cls is None:
        return values
    return record.cls(**values)


def _block(pairs: list[tuple[str, str]]) -> str:
    return "".join(f"{k}: {v}\n" for k, v in pairs)


def test_the_kinds_schemas_are_found_in_their_folders():
    assert KIND_SCHEMAS["usv"] is usv and KIND_SCHEMAS["quadrotor"] is quad


def test_every_record_has_a_class_or_is_read_as_values():
    assert {r.name for r in RECORDS if r.cls is None} == {"sim", "takeoff", "sim.faults[]", "sim.disturbances[]",
                                                          "control.lpv", "loop", "formation"}
    # the records of the kinds and of the shared schema, at least one per leaf section the brief names
    names = {r.name for r in RECORDS}
    for name in ("home", "sim.start", "sim.current", "sim.waves", "sim.faults[]", "sim.disturbances[]",
                 "sim.payload[]", "sim.battery", "sim.noise", "guidance.alos", "guidance.ilos", "guidance.lookahead",
                 "guidance.switching", "control.heading", "control.speed", "control.sf", "guidance", "link", "loop",
                 "failsafe", "failsafe.fence", "autopilot", "autopilot.rc"):
        assert name in names


@pytest.mark.parametrize("record", GENERIC, ids=lambda r: r.name)
def test_a_record_with_every_field_changed_reads_back_equal(record):
    values = sample_values(record)
    expected = expected_of(record, values)
    for f in record.fields:
        default = record.default_of(f)
        assert default is MISSING or values[f.attr] != default, f"{f.key}: the sample must differ from the default"
    text = record.flow(values)
    assert text.startswith("{") and text.endswith("}")
    assert read_back(record, text) == expected


@pytest.mark.parametrize("record", GENERIC, ids=lambda r: r.name)
def test_every_declared_field_is_written_and_read(record):
    """The writer names every key; the reader, given the file without one key, reads something else or refuses."""
    values = sample_values(record)
    expected = expected_of(record, values)
    pairs = record.pairs(values)
    assert [k for k, _ in pairs] == list(record.keys)
    for key in record.keys:
        rest = _block([(k, v) for k, v in pairs if k != key])
        try:
            got = read_back(record, rest or "{}\n")
        except MissionError as exc:
            # the full sample reads; without the key it is refused: missing, or the default breaks a check
            if record.default_of(record.field(key)) is MISSING:
                assert f"missing required key {key!r}" in str(exc)
            continue
        assert got != expected, f"the reader does not read {key}"


def test_degrees_are_written_as_the_degrees_that_give_the_radians_back():
    for deg in (60.0, -20.0, 45.0, 0.1, 359.9, 1e-3):
        rad = math.radians(deg)
        assert math.radians(float(format_degrees(rad))) == rad
    assert format_degrees(math.radians(60.0)) == "60.0"
    assert degrees_of(math.radians(-20.0)) == -20.0
    assert DEGREES.to_internal(180.0) == math.pi


# ---------------------------------------------------------------- the records read by a rule of their own

def _item(text: str, path: str = "sim.faults[0]") -> Item:
    value = load_yaml(text, "x.yaml")
    return Item(value, value.line, path, "x.yaml", MissionError)


@pytest.mark.parametrize("spec", [
    DisturbanceSpec("surge", "constant", -0.375, start_s=2.5, end_s=7.0),
    DisturbanceSpec("sway", "sine", 0.75, start_s=0.0, end_s=math.inf, omega_rad_s=0.375),
    DisturbanceSpec("yaw", "constant", 0.125, start_s=1.625, end_s=12.25),
    DisturbanceSpec("yaw", "sine", -0.25, start_s=0.375, end_s=45.5, omega_rad_s=2.5),
])
def test_a_disturbance_reads_back_under_the_key_its_axis_and_kind_name(spec):
    text = yaml_writer._disturbance(spec)
    key = usv.disturbance_key(spec.axis, spec.kind)
    assert f"{key}: " in text
    assert ("omega_rad_s" in text) == (spec.kind == "sine")
    assert usv._read_disturbance(_item(text), 100.0) == spec


def test_the_disturbance_writer_together_names_every_declared_key():
    specs = [DisturbanceSpec(a, k, 0.5, omega_rad_s=1.0 if k == "sine" else 0.0)
             for a in ("surge", "yaw") for k in ("constant", "sine")]
    written = {k.split(":")[0].strip(" {") for s in specs for k in yaml_writer._disturbance(s).split(", ")}
    assert written == set(usv.DISTURBANCE.keys)


@pytest.mark.parametrize("spec", [
    FaultSpec("rudder", "loe", 2.5, 7.0, 0.375),
    FaultSpec("thrust", "bias", 0.0, math.inf, -0.75),
    FaultSpec("rudder", "stuck", 1.625, 12.25, None),
    FaultSpec("rudder", "stuck", 1.625, 12.25, -0.5),
    FaultSpec("thrust", "outage", 0.375, 2.5, None),
])
def test_a_boat_fault_reads_back_equal(spec):
    text = usv.FAULT.flow(spec)
    assert usv._read_fault(_item(text), 100.0) == spec


@pytest.mark.parametrize("fault", [
    quad.MotorFault("rear", FaultSpec("thrust", "loe", 2.5, 7.0, 0.375)),
    quad.MotorFault("front", FaultSpec("thrust", "stuck", 0.0, math.inf, 0.75)),
    quad.MotorFault("left", FaultSpec("thrust", "outage", 1.625, 12.25, None)),
])
def test_a_motor_fault_reads_back_equal(fault):
    assert quad._read_motor_fault(_item(yaml_writer._motor_fault(fault)), 100.0) == fault


@pytest.mark.parametrize("axis, vector", [("north", (2.5, 0.0, 0.0)), ("east", (0.0, -2.5, 0.0)),
                                          ("up", (0.0, 0.0, 2.5))])
def test_a_force_reads_back_along_its_axis(axis, vector):
    d = ForceDisturbance(start_s=0.375, end_s=7.0, force_n=vector)
    text = yaml_writer._force(d)
    assert text == f"{{axis: {axis}, force_n: 2.5, start_s: 0.375, end_s: 7.0}}"
    assert quad._read_force(_item(text, "sim.disturbances[0]"), 100.0) == d


def test_a_constant_current_writes_no_gauss_markov_key_and_refuses_one():
    sim = section_of("current: {kind: constant, speed_mps: 0.375, direction_deg: 30.0}\n", "sim", usv.SIM_KEYS)
    c = usv._read_current(sim)
    assert (c.kind, c.speed_mps, c.direction_rad) == ("constant", 0.375, math.radians(30.0))
    assert "mu0_per_s" not in yaml_writer._sim(usv.SimSpec(usv.SimStart(0.0, 0.0, 0.0), c, None, 10.0, 0, ()))[2]
    sim = section_of("current: {kind: constant,\n  sigma: 0.5}\n", "sim", usv.SIM_KEYS)
    with pytest.raises(MissionError) as exc:
        usv._read_current(sim)
    assert str(exc.value) == ("x.yaml:2: sim.current.sigma: sigma only applies to kind: gauss_markov "
                              "(this current is constant)")


# ---------------------------------------------------------------- error text

def _numbers(record: Record) -> list[Field]:
    return [f for f in record.fields if f.type == "number"]


ERROR_CASES = [(r, f) for r in GENERIC for f in _numbers(r)]


def _path(record: Record) -> str:
    return record.name.replace("[]", "[0]")


def _text_with(record: Record, key: str, raw: str) -> tuple[str, int]:
    """The sample as a block mapping with ``key`` set to ``raw``; and the line of ``key``."""
    pairs = [(k, raw if k == key else v) for k, v in record.pairs(sample_values(record))]
    return _block(pairs), [k for k, _ in pairs].index(key) + 1


@pytest.mark.parametrize("record, f", ERROR_CASES, ids=lambda x: getattr(x, "name", getattr(x, "key", "")))
def test_a_wrong_type_names_the_file_line_and_dotted_field(record, f):
    text, line = _text_with(record, f.key, "fast")
    with pytest.raises(MissionError) as exc:
        record.read_values(section_of(text, _path(record), record.keys))
    bounds = f" {f.bounds}" if f.bounds else ""
    inf = " or .inf" if f.allow_inf else ""
    assert str(exc.value) == f"x.yaml:{line}: {_path(record)}.{f.key}: expected a number{bounds}{inf}, got 'fast'"


BOUNDED = [(r, f) for r, f in ERROR_CASES if f.gt is not None or f.ge is not None or f.le is not None]


@pytest.mark.parametrize("record, f", BOUNDED, ids=lambda x: getattr(x, "name", getattr(x, "key", "")))
def test_an_out_of_range_number_names_the_file_line_and_dotted_field(record, f):
    low = f.gt if f.gt is not None else f.ge
    bad = low - 1000.0 if low is not None else f.le + 1000.0
    text, line = _text_with(record, f.key, repr(bad))
    with pytest.raises(MissionError) as exc:
        record.read_values(section_of(text, _path(record), record.keys))
    inf = " or .inf" if f.allow_inf else ""
    assert str(exc.value) == f"x.yaml:{line}: {_path(record)}.{f.key}: expected a number {f.bounds}{inf}, got {bad:g}"


@pytest.mark.parametrize("record", GENERIC, ids=lambda r: r.name)
def test_an_unknown_key_names_the_file_line_and_lists_the_declared_keys(record):
    pairs = record.pairs(sample_values(record)) + [("zz_unknown", "1")]
    with pytest.raises(MissionError) as exc:
        record.read_values(section_of(_block(pairs), _path(record), record.keys))
    assert str(exc.value).startswith(f"x.yaml:{len(pairs)}: {_path(record)}.zz_unknown: unknown key 'zz_unknown'")
    assert str(exc.value).endswith(f"allowed keys: {', '.join(record.keys)}")


def test_errors_in_a_whole_mission_name_the_line_of_the_declared_field():
    base = ("vehicle: usv\nvessel: thesis-3.1\nspeed_mps: 1.5\nwaypoints: [[10, 0]]\n"
            "sim:\n  duration_s: 10\n")
    cases = {
        "  waves: {gain: 1, zeta: -0.1}\n": "m.yaml:7: sim.waves.zeta: expected a number > 0, got -0.1",
        "  start: {heading_deg: north}\n": "m.yaml:7: sim.start.heading_deg: expected a number, got 'north'",
        "  current:\n    speed_mps: fast\n": "m.yaml:8: sim.current.speed_mps: expected a number >= 0, got 'fast'",
        "  waves:\n    gian: 1\n": ("m.yaml:8: sim.waves.gian: unknown key 'gian' (did you mean 'gain'?); "
                                  "allowed keys: gain, omega0_rad_s, zeta, noise_std, surge_n, sway_n, yaw_nm"),
        "  faults: [{actuator: rudder, kind: loe, value: 1.5, start_s: 1}]\n":
            "m.yaml:7: sim.faults[0].value: expected a number >= 0 and <= 1, got 1.5",
    }
    for extra, message in cases.items():
        with pytest.raises(MissionError) as exc:
            parse_mission(base + extra, "m.yaml")
        assert str(exc.value) == message


# ---------------------------------------------------------------- description

def test_the_description_gives_key_unit_bounds_and_default_in_yaml_units():
    by_key = {d.key: d for d in param_sections.HEADING.describe()}
    d = by_key["max_yaw_rate_deg_s"]
    assert (d.unit, d.bounds, d.default) == ("deg/s", "> 0", "45.0")
    assert by_key["integral_time_s"].bounds == "> 0 or .inf"
    assert by_key["integral_time_s"].default == ".inf"
    home = {d.key: d for d in mission.HOME.describe()}
    assert (home["lat_deg"].bounds, home["lat_deg"].default) == (">= -90 and <= 90", "required")
    noise = {d.key: d for d in quad.NOISE.describe()}
    assert noise["seed"].default == "absent"
    current = {d.key: d for d in usv.CURRENT.describe()}
    assert current["kind"].bounds == "constant | gauss_markov"
    for record in RECORDS:
        for d in record.describe():
            assert d.doc, f"{record.name}.{d.key} has no doc line"


def test_a_declaration_refuses_a_key_twice_and_choices_without_type():
    with pytest.raises(ValueError):
        Record("r", None, (Field("a"), Field("a")))
    with pytest.raises(ValueError):
        Field("a", choices=("x",))
    assert replace(Field("a_deg", attr="a_rad", convert=DEGREES), ge=0).attr == "a_rad"
