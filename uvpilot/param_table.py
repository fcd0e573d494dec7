"""A running vehicle's tunables as MAVLink parameters: names, types, ranges and units, from the schema.

Every parameter is one :class:`uvpilot.schema_fields.Field` of a record already declared for the
YAML (``guidance.alos``, ``control.heading``, ``failsafe``, ...): its unit, bounds and doc come from
there, and its value lives in the vehicle's :class:`uvpilot.config.ServiceConfig`. The names, at most
16 characters in ArduPilot's style, are declared once, in :data:`PARAM_NAMES`, by (record, key);
``tests/test_params_table.py`` checks that it covers every field of :data:`TUNABLE_RECORDS`, holds no
duplicate and no name over 16 characters.

Values are in the YAML's units (degrees for ``_deg`` keys, as the YAML and ArduPilot's ``_DEG``
parameters have them). Types:

- ``REAL32`` (MAV_PARAM_TYPE_REAL32) for a number. An integral time ``Ti`` of ``.inf`` (no integral
  action) is the value 0, as an I gain of 0 is in ArduPilot;
- ``INT32`` (MAV_PARAM_TYPE_INT32) for a choice, an integer enum: the index of the choice in its
  field's ``choices`` (``GUID_LAW``: 0 los, 1 ilos, 2 alos), and for a failsafe action the
  :class:`uvpilot.vehicles.failsafe_actions.Action` number (0 continue, 1 return, 2 hold, 3 land,
  4 stop-thrust). :meth:`ParamSpec.enum_text` gives the mapping.

A parameter is *live* (it takes effect while the vehicle runs, see
:mod:`uvpilot.supervisor.param_ramp`) or fixed at start, with the reason: a choice that builds a
different law (a guidance or control law, the lookahead kind, the switching kind) and a value that a
law is synthesised from (``SF_DESIGN_SPD``: the Serret-Frenet gains come from an LMI/Riccati design at
configuration time). A fixed parameter set to its present value is accepted, so a saved parameter file
loads back; set to another it is refused with that reason and nothing changes.

Pure: no file, no socket, no clock.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

from uvpilot.config import FAILSAFE, FENCE, ServiceConfig
from uvpilot.control.quad_laws import QUAD_CONTROL_LAWS
from uvpilot.control.params import SF_CONTROL_LAWS
from uvpilot.param_sections import (
    ALOS, CONTROL_LAW, GUIDANCE_LAW, HEADING, ILOS, LOOKAHEAD_CONSTANT, LOOKAHEAD_VARYING, MIN_SPEED,
    QUAD_GUIDANCE, SF, SPEED, SWITCHING,
)
from uvpilot.schema_fields import Field, Record
from uvpilot.vehicles.failsafe_actions import Action, Cause

__all__ = ["REAL32", "INT32", "NAME_MAX", "PARAM_NAMES", "TUNABLE_RECORDS", "TUNABLE_FIELDS", "GROUPS",
           "ParamSpec", "ParamTable", "ParamRefused", "ACTION_OF_CAUSE", "WP_SPEED"]

REAL32 = 9  # MAV_PARAM_TYPE_REAL32
INT32 = 6  # MAV_PARAM_TYPE_INT32
NAME_MAX = 16  # PARAM_VALUE.param_id: char[16], no terminator when full

#: the schema's records whose every field is a parameter
TUNABLE_RECORDS: tuple[Record, ...] = (ALOS, ILOS, LOOKAHEAD_CONSTANT, LOOKAHEAD_VARYING, SWITCHING, HEADING,
                                       SPEED, SF, QUAD_GUIDANCE, FAILSAFE, FENCE)
#: the single fields (outside those records) that are parameters, by the record name they sit in
_QUAD_LAW = Field("law", type="choice", choices=QUAD_CONTROL_LAWS, doc="the quadrotor's inner controller")
_FW_LAW_NAME = "fixedwing.control"
WP_SPEED = Field("speed_mps", unit="m/s", gt=0, doc="speed of a route whose items give none (and of GUIDED)")
# a follower's place in its leader's frame; bounded as a DO_REPOSITION target is (the flat-earth map is local)
_FORM_FORWARD = Field("forward_m", unit="m", gt=-100_000.0, lt=100_000.0,
                      doc="this follower's place ahead of its leader (behind: < 0)")
_FORM_RIGHT = Field("right_m", unit="m", gt=-100_000.0, lt=100_000.0,
                    doc="this follower's place to its leader's right (left: < 0)")
TUNABLE_FIELDS: tuple[tuple[str, Field], ...] = (
    ("guidance", GUIDANCE_LAW), ("guidance", MIN_SPEED), ("control", CONTROL_LAW), ("quad.control", _QUAD_LAW),
    ("", WP_SPEED), ("formation", _FORM_FORWARD), ("formation", _FORM_RIGHT),
)

#: the MAVLink name of each tunable, by (record name, YAML key); failsafe actions by cause follow
PARAM_NAMES: Mapping[tuple[str, str], str] = {
    ("guidance", "law"): "GUID_LAW",
    ("guidance", "min_speed_mps"): "GUID_MIN_SPD",
    ("guidance.alos", "k_o"): "ALOS_K_O",
    ("guidance.alos", "kappa"): "ALOS_KAPPA",
    ("guidance.alos", "beta_max_deg"): "ALOS_BETA_MAX",
    ("guidance.alos", "beta_min_deg"): "ALOS_BETA_MIN",
    ("guidance.ilos", "sigma"): "ILOS_SIGMA",
    ("guidance.lookahead", "delta_m"): "LA_DELTA_M",
    ("guidance.lookahead", "min_m"): "LA_MIN_M",
    ("guidance.lookahead", "max_m"): "LA_MAX_M",
    ("guidance.lookahead", "k_e1"): "LA_K_E1",
    ("guidance.lookahead", "k_e2"): "LA_K_E2",
    ("guidance.switching", "kind"): "SW_KIND",
    ("guidance.switching", "switch_distance_m"): "SW_DIST_M",
    ("guidance.switching", "acceptance_radius_m"): "SW_ACC_RAD_M",
    ("control", "law"): "CTRL_LAW",
    ("control.heading", "omega_n_rad_s"): "HDG_OMEGA_N",
    ("control.heading", "zeta"): "HDG_ZETA",
    ("control.heading", "integral_time_s"): "HDG_TI_S",
    ("control.heading", "yaw_rate_filter_s"): "HDG_YR_FILT_S",
    ("control.heading", "max_yaw_rate_deg_s"): "HDG_MAX_YR",
    ("control.speed", "bandwidth_rad_s"): "SPD_BW",
    ("control.speed", "integral_time_s"): "SPD_TI_S",
    ("control.sf", "design_speed_mps"): "SF_DESIGN_SPD",
    ("guidance", "lookahead_m"): "Q_LOOKAHEAD_M",
    ("guidance", "acceptance_radius_m"): "Q_ACC_RAD_M",
    ("guidance", "vertical_speed_mps"): "Q_VERT_SPD",
    ("guidance", "max_speed_mps"): "Q_MAX_SPD",
    ("guidance", "land_target_m"): "Q_LAND_TGT_M",
    ("guidance", "landed_altitude_m"): "Q_LANDED_ALT_M",
    ("guidance", "landed_s"): "Q_LANDED_S",
    ("quad.control", "law"): "Q_LAW",
    ("", "speed_mps"): "WP_SPEED",
    ("failsafe", "gcs_timeout_s"): "FS_GCS_TIMEOUT",
    ("failsafe", "autopilot_timeout_s"): "FS_AP_TIMEOUT",
    ("failsafe", "nav_stale_s"): "FS_NAV_STALE",
    ("failsafe", "clear_after_s"): "FS_CLEAR_S",
    ("failsafe", "battery_low_fraction"): "FS_BATT_LOW",
    ("failsafe", "battery_clear_fraction"): "FS_BATT_CLEAR",
    ("failsafe", "actuator_min_effectiveness"): "FS_ACT_MIN_EFF",
    ("failsafe", "actuator_max_fault_fraction"): "FS_ACT_MAX_FAULT",
    ("failsafe", "actuator_persist_s"): "FS_ACT_PERSIST",
    ("failsafe.fence", "margin_m"): "FENCE_MARGIN",
    ("failsafe.fence", "clear_m"): "FENCE_CLEAR",
    ("formation", "forward_m"): "FORM_FWD_M",
    ("formation", "right_m"): "FORM_RIGHT_M",
}
#: the failsafe action of each cause (``failsafe.actions.<cause>``)
ACTION_OF_CAUSE: Mapping[Cause, str] = {
    Cause.GCS_LOST: "FS_GCS_ACTION", Cause.AUTOPILOT_LOST: "FS_AP_ACTION", Cause.NAV_STALE: "FS_NAV_ACTION",
    Cause.GEOFENCE: "FS_FENCE_ACTION", Cause.BATTERY_LOW: "FS_BATT_ACTION", Cause.ACTUATOR_FAULT: "FS_ACT_ACTION",
}

_STRUCTURAL = "it chooses which law is built; set it in the config and restart"


class ParamRefused(ValueError):
    """A value a parameter cannot take; the text says why (for a STATUSTEXT)."""

    def __init__(self, text: str, error: int) -> None:
        super().__init__(text)
        self.error = error  # MAV_PARAM_ERROR_*


# MAV_PARAM_ERROR values (common.xml), kept here so the table does not import the dialect
ERR_DOES_NOT_EXIST, ERR_OUT_OF_RANGE, ERR_READ_ONLY = 1, 2, 5


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: its name, the schema field it is, where its value lives in a ServiceConfig.

    ``path`` is the attribute chain from the config (``("guidance", "alos", "k_o")``);
    ``choices`` the enum's names by number (INT32), empty for REAL32; ``fixed`` the reason it
    cannot change while running ("" when live); ``pipeline`` whether the GNC pipeline uses it
    (it then reaches the pipeline through the ramp of :mod:`uvpilot.supervisor.param_ramp`).
    """

    name: str
    record: str
    field: Field
    path: tuple[str, ...]
    choices: tuple[str, ...] = ()
    enum_values: tuple[int, ...] = ()
    fixed: str = ""
    pipeline: bool = False
    zero_is_inf: bool = False  # an integral time: 0 stands for .inf (no integral action)
    upper: float | None = None  # a bound the vehicle sets (WP_SPEED: its top speed)
    lower: float | None = None  # another, inclusive (WP_SPEED: a fixed-wing's slowest speed of its band)
    # the control laws whose LMI design this number enters: a new value is solved for off the loop while the
    # present design flies (uvpilot.service.design_worker); () for a number no design takes
    redesign: tuple[str, ...] = ()

    @property
    def mav_type(self) -> int:
        return INT32 if self.choices else REAL32

    @property
    def unit(self) -> str:
        return self.field.unit

    @property
    def doc(self) -> str:
        return self.field.doc

    def enum_text(self) -> str:
        """``0 los, 1 ilos, 2 alos`` for an enum, ``""`` otherwise."""
        return ", ".join(f"{v} {c}" for v, c in zip(self.enum_values, self.choices))

    def range_text(self) -> str:
        """The accepted values, in the parameter's units."""
        if self.choices:
            return self.enum_text()
        text = self.field.bounds
        if self.lower is not None:
            text = f">= {self.lower:g}"  # it is above the field's own bound (WP_SPEED: > 0)
        if self.upper is not None:
            text = (text + " and " if text else "") + f"<= {self.upper:g}"
        if self.zero_is_inf:
            text += " (0: none)"
        return text

    # ------------------------------------------------------------ value <-> config
    def internal_of(self, cfg: ServiceConfig) -> Any:
        obj: Any = cfg
        for attr in self.path:
            obj = obj[Cause(attr)] if isinstance(obj, Mapping) else getattr(obj, attr)
        return obj

    def value_of(self, cfg: ServiceConfig) -> float:
        """The parameter's value (its units; an enum's number) of the configuration."""
        v = self.internal_of(cfg)
        if self.choices:
            return float(self.enum_values[self.choices.index(_NAME_OF_ACTION[v] if isinstance(v, Action) else v)])
        if self.zero_is_inf and math.isinf(v):
            return 0.0
        return float(self.field.to_yaml(v))

    def internal(self, value: float) -> Any:
        """The configuration's value of a parameter value, checked (ParamRefused says why not)."""
        if not math.isfinite(value):
            raise ParamRefused(f"{self.name}: {value} is not a number", ERR_OUT_OF_RANGE)
        if self.choices:
            if value != int(value) or int(value) not in self.enum_values:
                raise ParamRefused(f"{self.name}: expected {self.enum_text()}, got {value:g}", ERR_OUT_OF_RANGE)
            name = self.choices[self.enum_values.index(int(value))]
            return ACTION_BY_NAME[name] if self.record == "failsafe.actions" else name
        if self.zero_is_inf and value == 0.0:
            return math.inf
        f = self.field
        ok = ((f.gt is None or value > f.gt) and (f.ge is None or value >= f.ge)
              and (f.lt is None or value < f.lt) and (f.le is None or value <= f.le)
              and (self.upper is None or value <= self.upper) and (self.lower is None or value >= self.lower))
        if not ok:
            raise ParamRefused(f"{self.name}: expected {self.range_text()}, got {value:g}", ERR_OUT_OF_RANGE)
        return value if f.convert is None else f.convert.to_internal(value)


ACTION_BY_NAME = {"continue": Action.CONTINUE, "return": Action.RETURN, "hold": Action.HOLD, "land": Action.LAND,
                  "stop-thrust": Action.STOP_THRUST}
_NAME_OF_ACTION = {a: n for n, a in ACTION_BY_NAME.items()}


def _with(obj: Any, path: Sequence[str], value: Any) -> Any:
    """``obj`` with the attribute at ``path`` replaced, every dataclass on the way rebuilt (and so checked).

    An attribute that is not a field but a property with a ``with_<name>`` method beside it (a formation
    member's ``own_place``) is written through that method, which checks it."""
    head, rest = path[0], path[1:]
    if isinstance(obj, Mapping):
        new = dict(obj)
        new[Cause(head)] = value if not rest else _with(obj[Cause(head)], rest, value)
        return new
    new_value = value if not rest else _with(getattr(obj, head), rest, value)
    if head not in {f.name for f in fields(obj)}:
        return getattr(obj, f"with_{head}")(new_value)
    return replace(obj, **{head: new_value})


def _spec(record: Record | str, key: str, path: tuple[str, ...], **kw: Any) -> ParamSpec:
    rname = record if isinstance(record, str) else record.name
    f = kw.pop("field", None) or (record.field(key) if isinstance(record, Record) else None)
    assert f is not None
    choices = f.choices
    return ParamSpec(PARAM_NAMES[(rname, key)], rname, f, path, choices=choices,
                     enum_values=tuple(range(len(choices))), **kw)


def _guidance_specs() -> list[ParamSpec]:
    g = ("guidance",)
    live = {"pipeline": True}
    out = [_spec("guidance", "law", g + ("law",), field=GUIDANCE_LAW, fixed=_STRUCTURAL),
           _spec("guidance", "min_speed_mps", g + ("min_speed_mps",), field=MIN_SPEED, **live)]
    out += [_spec(ALOS, f.key, g + ("alos", f.attr), **live) for f in ALOS.fields]
    out += [_spec(ILOS, f.key, g + ("ilos", f.attr), **live) for f in ILOS.fields]
    out += [_spec(LOOKAHEAD_CONSTANT, "delta_m", g + ("lookahead", "delta_m"), **live)]
    out += [_spec(LOOKAHEAD_VARYING, f.key, g + ("lookahead", f.attr), **live) for f in LOOKAHEAD_VARYING.fields]
    out += [_spec(SWITCHING, "kind", g + ("switching", "kind"), fixed=_STRUCTURAL)]
    out += [_spec(SWITCHING, f.key, g + ("switching", f.attr), **live) for f in SWITCHING.fields if f.key != "kind"]
    return out


def _boat_control_specs() -> list[ParamSpec]:
    c = ("control",)
    out = [_spec("control", "law", c + ("law",), field=CONTROL_LAW, fixed=_STRUCTURAL)]
    out += [_spec(HEADING, f.key, c + ("heading", f.attr), pipeline=True, zero_is_inf=f.allow_inf)
            for f in HEADING.fields]
    out += [_spec(SPEED, f.key, c + ("speed", f.attr), pipeline=True, zero_is_inf=f.allow_inf) for f in SPEED.fields]
    out += [_spec(SF, "design_speed_mps", c + ("sf", "design_speed_mps"), redesign=SF_CONTROL_LAWS)]
    return out


def _quad_specs() -> list[ParamSpec]:
    out = [_spec(QUAD_GUIDANCE, f.key, ("reference", f.attr), pipeline=True) for f in QUAD_GUIDANCE.fields]
    out.append(_spec("quad.control", "law", ("quad_law",), field=_QUAD_LAW, fixed=_STRUCTURAL))
    return out


def _failsafe_specs(can_land: bool) -> list[ParamSpec]:
    out = [_spec(FAILSAFE, f.key, ("failsafe", f.attr)) for f in FAILSAFE.fields]
    out += [_spec(FENCE, f.key, ("failsafe", f.attr)) for f in FENCE.fields]
    names = tuple(n for n in ACTION_BY_NAME if can_land or n != "land")
    for cause, pname in ACTION_OF_CAUSE.items():
        f = Field(cause.name.lower(), type="choice", choices=names, doc=f"failsafe action on {cause.value}")
        out.append(ParamSpec(pname, "failsafe.actions", f, ("failsafe", "actions", cause.value), choices=names,
                             enum_values=tuple(int(ACTION_BY_NAME[n]) for n in names)))
    return out


#: the groups a kind's ``param_groups`` may name, each the specs it brings
def _formation_place_specs() -> list[ParamSpec]:
    """A leader-follower follower's place: moved along a line over the parameter ramp (FormationMember.move_place)."""
    path = ("formation", "own_place")
    return [_spec("formation", "forward_m", path + ("forward_m",), field=_FORM_FORWARD),
            _spec("formation", "right_m", path + ("right_m",), field=_FORM_RIGHT)]


GROUPS: Mapping[str, Callable[[], list[ParamSpec]]] = {
    "los-guidance": _guidance_specs,
    "boat-control": _boat_control_specs,
    "quad-guidance": _quad_specs,
}


class ParamTable:
    """The parameters of one vehicle, in index order (their PARAM_VALUE ``param_index``).

    Built by :meth:`for_vehicle` from the groups its kind flies, ``WP_SPEED`` (bounded by the
    vehicle's ``speed_band_mps``), the failsafe thresholds, fence margins and actions.
    """

    def __init__(self, specs: Sequence[ParamSpec]) -> None:
        self.specs = tuple(specs)
        self._by_name = {s.name: i for i, s in enumerate(self.specs)}
        if len(self._by_name) != len(self.specs):
            raise ValueError("a parameter name is declared twice")
        long = [s.name for s in self.specs if len(s.name) > NAME_MAX]
        if long:
            raise ValueError(f"parameter names longer than {NAME_MAX} characters: {', '.join(long)}")

    @classmethod
    def for_vehicle(cls, groups: Sequence[str], can_land: bool,
                    speed_band_mps: tuple[float, float] | None = None, *,
                    formation_place: bool = False) -> "ParamTable":
        """``speed_band_mps``: the kind's (slowest, fastest) route speed; a slowest of 0 adds nothing to > 0.
        ``formation_place``: the vehicle follows a leader at a place of its own (FORM_FWD_M, FORM_RIGHT_M)."""
        specs: list[ParamSpec] = []
        for g in groups:
            specs += GROUPS[g]()
        lower, upper = speed_band_mps if speed_band_mps is not None else (0.0, None)
        specs.append(_spec("", "speed_mps", ("default_speed_mps",), field=WP_SPEED, upper=upper,
                           lower=lower if lower > 0 else None))
        specs += _failsafe_specs(can_land)
        if formation_place:
            specs += _formation_place_specs()
        return cls(specs)

    def __len__(self) -> int:
        return len(self.specs)

    def index(self, name: str) -> int | None:
        return self._by_name.get(name)

    def spec(self, name: str) -> ParamSpec:
        i = self._by_name.get(name)
        if i is None:
            raise ParamRefused(f"no parameter {name}", ERR_DOES_NOT_EXIST)
        return self.specs[i]

    def values(self, cfg: ServiceConfig) -> dict[str, float]:
        """Every parameter's value of ``cfg``, in index order."""
        return {s.name: s.value_of(cfg) for s in self.specs}

    def with_value(self, cfg: ServiceConfig, name: str, value: float, *, running: bool = True) -> ServiceConfig:
        """``cfg`` with parameter ``name`` set to ``value`` (ParamRefused, and ``cfg`` unchanged, when it cannot be).

        ``running``: a fixed parameter may only be "set" to the value it has (a restore at start
        takes any valid value).
        """
        s = self.spec(name)
        new_internal = s.internal(value)
        if running and s.fixed and new_internal != s.internal_of(cfg):
            raise ParamRefused(f"{name} cannot change while running: {s.fixed}", ERR_READ_ONLY)
        try:
            return _with(cfg, s.path, new_internal)
        except ValueError as exc:  # a rule between fields (min_m <= max_m, beta_min < beta_max, ...)
            raise ParamRefused(f"{name}: {exc}", ERR_OUT_OF_RANGE) from None

    def with_internal(self, cfg: ServiceConfig, changes: Mapping[str, Any]) -> ServiceConfig:
        """``cfg`` with internal values (the ramp's intermediate ones), unchecked beyond the dataclasses'."""
        for name, v in changes.items():
            cfg = _with(cfg, self.spec(name).path, v)
        return cfg
