"""Mission and config fields declared once: the reader, the writer and the description come from it.

A :class:`Field` is one YAML key: its dataclass attribute, unit, bounds, default
(or required), the MAVLink rounding it gets at load time, the YAML <-> internal
conversion (degrees in YAML, radians inside), and for an enumeration its choices.
A :class:`Record` is the tuple of fields of one YAML mapping, read into one frozen
dataclass. From a record come

- its reader over a :class:`uvpilot.yaml_source.Section` (``Record.read`` or, when a
  cross-field rule builds the object, ``Record.read_values``): unknown keys, types and
  bounds are refused with ``FILE:LINE: dotted.field: expected ...``, the messages of
  ``Section.number``/``integer``/``choice``;
- its writer, the flow mapping ``{key: value, ...}`` (``Record.flow``): floats in
  ``repr`` (the shortest digits that read back to the same double), radians as the
  degrees whose ``math.radians`` gives them back exactly;
- its description (``Record.describe``): key, unit, bounds, default, for documentation
  and parameter tables.

A rule that ties several fields together (a key that depends on another's value, one
bound set by another field) is not part of the declaration: it is a small function next
to the record that reads with ``Record.read_values`` and checks what it needs.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from uvpilot.yaml_source import MISSING, Item, Section, bounds_text

__all__ = ["Field", "Record", "FieldDescription", "Conversion", "DEGREES", "format_number", "format_degrees",
           "degrees_of", "flow"]

_DEG_SEARCH_STEPS = 8  # ulps either side of degrees(x) searched for an exact radians() pre-image


def format_number(v: float) -> str:
    """A float as YAML: ``repr`` digits, ``.inf``/``-.inf``; NaN is refused (no file holds one)."""
    x = float(v)
    if math.isnan(x):
        raise ValueError("a mission holds no NaN")
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)


def degrees_of(rad: float) -> float:
    """Degrees whose math.radians() is exactly ``rad``: of those within a few ulps of
    degrees(rad), the one with the fewest digits (so radians(60) is written 60.0)."""
    d = math.degrees(rad)
    candidates = [d]
    up = down = d
    for _ in range(_DEG_SEARCH_STEPS):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = [c for c in candidates if math.radians(c) == rad]
    return min(exact, key=lambda c: len(repr(c))) if exact else d  # else: the nearest degrees value


def format_degrees(rad: float) -> str:
    """Radians written as degrees that read back (``math.radians``) to exactly ``rad``."""
    return format_number(degrees_of(rad))


def flow(pairs: Sequence[tuple[str, str]]) -> str:
    """``{k: v, ...}`` of already formatted values."""
    return "{" + ", ".join(f"{k}: {v}" for k, v in pairs) + "}"


@dataclass(frozen=True)
class Conversion:
    """YAML value <-> internal value, and how the internal value is written."""

    to_internal: Callable[[float], float]
    write: Callable[[float], str]
    to_yaml: Callable[[float], float]


#: degrees in YAML, radians inside (keys ending in ``_deg``, ``_deg_s``)
DEGREES = Conversion(math.radians, format_degrees, degrees_of)


@dataclass(frozen=True)
class FieldDescription:
    """What documentation (and a parameter table) says of one field."""

    key: str
    unit: str
    bounds: str
    default: str
    doc: str


@dataclass(frozen=True)
class Field:
    """One YAML key of a record.

    Parameters
    ----------
    key:
        The YAML key (units in the name: ``speed_mps``, ``heading_deg``).
    attr:
        The dataclass attribute it fills (default: ``key``), e.g. ``heading_rad``.
    type:
        ``number`` (a float; ``allow_inf`` lets ``.inf`` through), ``integer``, ``choice``
        (one of ``choices``), ``boolean`` or ``string``.
    unit:
        The unit of the YAML value (``m``, ``deg``, ``m/s``, ``s``; ``""`` for none).
    gt, ge, lt, le:
        Bounds, checked in YAML units on the value and again after ``wire``.
    default:
        The internal value when the key is absent; MISSING: the record's dataclass default,
        and required when that has none. ``required=True`` makes the key required whatever
        the dataclass says.
    wire:
        Rounding to what a MAVLink field carries (float32, degE7), applied at load time.
    convert:
        YAML <-> internal conversion (:data:`DEGREES`), applied after the bounds.
    optional:
        None is a value: absent reads as None (a null in the file is still refused) and
        None is not written.
    doc:
        One line saying what the field is.
    """

    key: str
    attr: str = ""
    type: str = "number"
    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    allow_inf: bool = False
    default: Any = MISSING
    required: bool = False
    wire: Callable[[float], float] | None = None
    convert: Conversion | None = None
    optional: bool = False
    choices: tuple[str, ...] = ()
    doc: str = ""

    def __post_init__(self) -> None:
        if not self.attr:
            object.__setattr__(self, "attr", self.key)
        if self.type not in ("number", "integer", "choice", "boolean", "string"):
            raise ValueError(f"field {self.key}: unknown type {self.type!r}")
        if (self.type == "choice") != bool(self.choices):
            raise ValueError(f"field {self.key}: choices go with type choice")

    @property
    def bounds(self) -> str:
        """``> 0 and <= 1`` (YAML units), ``""`` when unbounded."""
        return bounds_text(self.gt, self.ge, self.lt, self.le)

    def read(self, sec: Section, default: Any = MISSING) -> Any:
        """This field of ``sec``: ``default`` (internal units) when absent, required when MISSING."""
        if self.required:
            default = MISSING
        if default is not MISSING and not sec.has(self.key):
            return default
        if self.type == "number":
            return self.read_item(sec.item(self.key))
        if self.type == "integer":
            return sec.integer(self.key, ge=_int_bound(self.ge), le=_int_bound(self.le))
        if self.type == "choice":
            return sec.choice(self.key, self.choices)
        if self.type == "boolean":
            return sec.boolean(self.key)
        return sec.string(self.key)

    def read_item(self, it: Item) -> Any:
        """A number field's value from one YAML item (a list entry, or a mapping's value)."""
        if self.type != "number":
            raise TypeError(f"field {self.key}: read_item reads numbers")
        v = it.number(gt=self.gt, ge=self.ge, lt=self.lt, le=self.le, allow_inf=self.allow_inf, wire=self.wire)
        return v if self.convert is None else self.convert.to_internal(v)

    def write(self, value: Any) -> str:
        """The YAML text of an internal value."""
        if self.type == "number":
            return format_number(value) if self.convert is None else self.convert.write(value)
        if self.type == "integer":
            return str(int(value))
        if self.type == "boolean":
            return "true" if value else "false"
        if self.type == "string":
            return json.dumps(value)  # a JSON string is a valid double-quoted YAML scalar
        return str(value)

    def to_yaml(self, value: Any) -> Any:
        """An internal value in YAML units (degrees for radians)."""
        return value if self.convert is None or value is None else self.convert.to_yaml(value)


def _int_bound(b: float | None) -> int | None:
    return None if b is None else int(b)


@dataclass(frozen=True)
class Record:
    """The fields of one YAML mapping, read into ``cls`` (a frozen dataclass, or None: values only).

    ``sparse``: the writer leaves out a field whose value is its default (a waypoint's
    options); otherwise every field is written, so a file says exactly what flies.
    """

    name: str
    cls: type | None
    fields: tuple[Field, ...]
    sparse: bool = False
    doc: str = ""

    def __post_init__(self) -> None:
        keys = [f.key for f in self.fields]
        if len(set(keys)) != len(keys):
            raise ValueError(f"record {self.name}: a key is declared twice")

    @property
    def keys(self) -> tuple[str, ...]:
        """The YAML keys, in declaration (and writing) order."""
        return tuple(f.key for f in self.fields)

    def field(self, key: str) -> Field:
        for f in self.fields:
            if f.key == key:
                return f
        raise KeyError(key)

    def default_of(self, f: Field) -> Any:
        """The internal value of ``f`` when absent; MISSING when it is required."""
        if f.required:
            return MISSING
        if f.default is not MISSING:
            return f.default
        if f.optional:
            return None
        if self.cls is not None and dataclasses.is_dataclass(self.cls):
            for df in dataclasses.fields(self.cls):
                if df.name == f.attr:
                    if df.default is not dataclasses.MISSING:
                        return df.default
                    if df.default_factory is not dataclasses.MISSING:
                        return df.default_factory()
        return MISSING

    # ---------------------------------------------------------------- reading

    def section(self, parent: Section, key: str, *, required: bool = False) -> Section | None:
        """``parent[key]`` as a mapping of this record's keys (None when absent or null)."""
        return parent.section(key, self.keys, required=required)

    def read_values(self, sec: Section, *, omit: Sequence[str] = (),
                    defaults: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """``{attr: value}`` of every field but the keys in ``omit``; ``defaults`` (by key) override."""
        out: dict[str, Any] = {}
        for f in self.fields:
            if f.key in omit:
                continue
            default = defaults[f.key] if defaults is not None and f.key in defaults else self.default_of(f)
            out[f.attr] = f.read(sec, default)
        return out

    def read(self, sec: Section, *, defaults: Mapping[str, Any] | None = None, **extra: Any) -> Any:
        """``cls(**values, **extra)``; a ValueError of its checks is reported at the mapping."""
        if self.cls is None:
            raise TypeError(f"record {self.name} has no class; use read_values")
        return sec.build(self.cls, **self.read_values(sec, defaults=defaults), **extra)

    def read_or_default(self, parent: Section, key: str, **extra: Any) -> Any:
        """``parent[key]`` read, or ``cls(**extra)`` (its defaults) when absent or null."""
        sec = self.section(parent, key)
        if sec is None:
            return self.default(**extra)
        return self.read(sec, **extra)

    def default(self, **extra: Any) -> Any:
        """``cls`` built from the declared defaults (every field must have one) and ``extra``."""
        values = {f.attr: self.default_of(f) for f in self.fields}
        missing = [f.key for f in self.fields if values[f.attr] is MISSING]
        if missing:
            raise TypeError(f"record {self.name}: {', '.join(missing)} have no default")
        return self.cls(**values, **extra)  # type: ignore[misc]

    # ---------------------------------------------------------------- writing

    def values_of(self, obj: Any) -> dict[str, Any]:
        """``{attr: value}`` of ``obj``'s declared attributes."""
        return {f.attr: getattr(obj, f.attr) for f in self.fields}

    def pairs(self, values: Mapping[str, Any] | Any, *, omit: Sequence[str] = ()) -> list[tuple[str, str]]:
        """``(key, text)`` of each field to write; ``values`` by attribute, or an object holding them.

        None (of an optional field) is not written, nor, in a sparse record, a default.
        """
        if not isinstance(values, Mapping):
            values = self.values_of(values)
        out = []
        for f in self.fields:
            if f.key in omit:
                continue
            v = values[f.attr]
            if v is None:
                continue
            if self.sparse and _same(v, self.default_of(f)):
                continue
            out.append((f.key, f.write(v)))
        return out

    def flow(self, values: Mapping[str, Any] | Any, *, omit: Sequence[str] = ()) -> str:
        """The flow mapping ``{key: value, ...}`` that this record's reader reads back equal."""
        return flow(self.pairs(values, omit=omit))

    def lines(self, values: Mapping[str, Any] | Any, *, indent: str = "") -> list[str]:
        """The fields as block-mapping lines ``key: value`` (for keys that sit beside sub-sections)."""
        return [f"{indent}{k}: {v}" for k, v in self.pairs(values)]

    # ---------------------------------------------------------------- documentation

    def describe(self) -> tuple[FieldDescription, ...]:
        """Key, unit, bounds and default (in YAML units) of every field."""
        out = []
        for f in self.fields:
            d = self.default_of(f)
            if d is MISSING:
                default = "required"
            elif d is None:
                default = "absent"
            elif f.type == "number":
                default = format_number(f.to_yaml(d))
            else:
                default = f.write(d)
            bounds = f.bounds
            if f.choices:
                bounds = " | ".join(f.choices)
            if f.allow_inf:
                bounds = (bounds + " or .inf").strip()
            out.append(FieldDescription(f.key, f.unit, bounds, default, f.doc))
        return tuple(out)


def _same(a: Any, b: Any) -> bool:
    return a is not MISSING and b is not MISSING and type(a) is type(b) and a == b
