"""The catalogue of vehicle parameter files: vessels, airframes and LPV tables, by name or path.

Shipped files are package data (:mod:`uvpilot.shipped` finds them); a path names any other
file. Every problem is a :class:`uvpilot.errors.ConfigError` (or ``MissionError`` for an
LPV table) with the file, the line and the field; an unknown name lists the names there are.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from pathlib import Path

from uvpilot import shipped
from uvpilot.errors import ConfigError, MissionError
from uvpilot.loading.files import read_config_text, read_mission_text
from uvpilot.models.fixedwing import FixedWingParams
from uvpilot.models.lpv_usv import LpvUsvParams
from uvpilot.models.ground_contact import GroundContactParams
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.models.vessel import (DYNAMICS_KINDS, ActuatorParams, PropulsionParams, SteeringParams, VesselDynamics,
                                   VesselParams)
from uvpilot.yaml_source import Section, load_yaml

__all__ = ["VESSEL_DIR", "available_vessels", "looks_like_path", "resolve_vessel", "parse_vessel",
           "load_vessel", "load_vessel_dynamics", "load_vessel_and_dynamics", "load_airframe",
           "load_fixedwing_airframe", "load_lpv_params"]

#: the shipped vessel files (package data, :mod:`uvpilot.shipped`)
VESSEL_DIR = shipped.VESSELS
_VESSEL_KEYS = ("name", "length_m", "m11", "m22", "m33", "d11", "d22", "d33", "steering", "propulsion",
                "dynamics", "lpv")
_LPV_KEYS = ("params", "mass_kg")
#: relative mismatch allowed between a vessel's coefficients and its LPV model's at the start mass
_LPV_MATCH_REL = 1e-3
_LAG_KEYS = ("a_per_s", "b_per_s")
_STEERING_KEYS = {
    "rudder": ("kind", "moment_per_rad_nm", "limit_deg", "rate_limit_deg_s") + _LAG_KEYS,
    "differential_thrust": ("kind", "arm_m", "limit_n", "rate_limit_n_s") + _LAG_KEYS,
}
_PROPULSION_KEYS = ("max_n", "min_n", "rate_limit_n_s") + _LAG_KEYS

_AIRFRAME_KEYS = ("name", "mass_kg", "gravity_mps2", "ix_kgm2", "iy_kgm2", "iz_kgm2", "arm_m",
                  "thrust_to_moment_m", "motor_gain_n", "motor_bandwidth_rad_s", "drag_translational_ns_m",
                  "drag_rotational_nms_rad", "pwm_min", "pwm_max", "pwm_rate_limit_per_s",
                  "thrust_limit_n", "thrust_rate_limit_n_s", "ground")
_GROUND_KEYS = ("static_friction", "kinetic_friction", "crash_speed_mps")




# ---------------------------------------------------------------- vessels

def available_vessels() -> tuple[str, ...]:
    """Names of the shipped vessel files."""
    return shipped.vessel_names()


def looks_like_path(name_or_path: str) -> bool:
    return "/" in name_or_path or os.sep in name_or_path or name_or_path.endswith((".yaml", ".yml"))


def resolve_vessel(name_or_path: str, base_dir: Path | None = None) -> Path:
    """The vessel file for a name (a shipped vessel, :func:`uvpilot.shipped.vessel_file`) or a path.

    A relative path is taken from ``base_dir`` (the directory of the file
    that names the vessel), else from the working directory.

    Raises
    ------
    LookupError
        No such file; the message lists the available vessel names.
    """
    if looks_like_path(name_or_path):
        p = Path(name_or_path).expanduser()
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if p.is_file():
            return p.resolve()
        raise LookupError(f"vessel file {name_or_path!r} not found (looked for {p})")
    p = shipped.vessel_file(name_or_path)
    if p.is_file():
        return p
    names = ", ".join(available_vessels()) or "(none)"
    raise LookupError(f"unknown vessel {name_or_path!r}; available vessels: {names} "
                      f"(in {VESSEL_DIR}), or give a path to a vessel file")


def _read_actuator(sec: Section, kind: str) -> tuple[ActuatorParams, float]:
    """The actuator of a steering or propulsion section and its moment per unit (steering)."""
    a = sec.number("a_per_s", gt=0)
    b = sec.number("b_per_s", gt=0)
    if kind == "rudder":
        moment = sec.number("moment_per_rad_nm", gt=0)
        limit = math.radians(sec.number("limit_deg", gt=0, le=90))
        rate = math.radians(sec.number("rate_limit_deg_s", gt=0))
        return sec.build(ActuatorParams, limit=limit, rate_limit=rate, a_per_s=a, b_per_s=b, unit="rad"), moment
    if kind == "differential_thrust":
        moment = sec.number("arm_m", gt=0)
        limit = sec.number("limit_n", gt=0)
        rate = sec.number("rate_limit_n_s", gt=0)
        return sec.build(ActuatorParams, limit=limit, rate_limit=rate, a_per_s=a, b_per_s=b, unit="N"), moment
    max_n = sec.number("max_n", gt=0)
    min_n = sec.number("min_n", le=0)
    rate = sec.number("rate_limit_n_s", gt=0)
    act = sec.build(ActuatorParams, limit=max(max_n, -min_n), rate_limit=rate, a_per_s=a, b_per_s=b,
                    unit="N", lower=min_n, upper=max_n)
    return act, 1.0


def parse_vessel(text: str, source: str) -> VesselParams:
    return _vessel_of(_vessel_root(text, source))


def _vessel_root(text: str, source: str) -> Section:
    return Section.root(load_yaml(text, source, error=ConfigError), source=source, error=ConfigError,
                        allowed=_VESSEL_KEYS)


def _vessel_of(root: Section) -> VesselParams:
    """A vessel file's parameters (its top-level mapping ``root``)."""
    st_item = root.item("steering")
    kind_sec = st_item.section(tuple(dict.fromkeys(k for keys in _STEERING_KEYS.values() for k in keys)))
    kind = kind_sec.choice("kind", tuple(_STEERING_KEYS))
    st = st_item.section(_STEERING_KEYS[kind])
    st_act, moment = _read_actuator(st, kind)
    steering = st.build(SteeringParams, kind=kind, moment_per_unit=moment, actuator=st_act)
    pr = root.item("propulsion").section(_PROPULSION_KEYS)
    pr_act, _ = _read_actuator(pr, "propulsion")
    mass = {k: root.number(k, gt=0) for k in ("m11", "m22", "m33", "d11", "d22", "d33")}
    return root.build(
        VesselParams,
        name=root.string("name"),
        steering=steering,
        propulsion=PropulsionParams(pr_act),
        length_m=root.number("length_m", None, gt=0),
        **mass,
    )


def _read_dynamics(root: Section, vessel: VesselParams, base_dir: Path) -> VesselDynamics:
    kind = root.choice("dynamics", DYNAMICS_KINDS, "3dof")
    sec = root.section("lpv", _LPV_KEYS)
    if kind == "3dof":
        if sec is not None:
            root.fail_key("lpv", "lpv: only applies to dynamics: lpv-178 (this vessel is dynamics: 3dof)")
        return VesselDynamics()
    if vessel.steering.kind != "rudder":
        root.fail_key("dynamics", f"dynamics lpv-178 steers with a rudder (model (178)); this vessel steers "
                                  f"with {vessel.steering.kind}")
    name = "thesis-table-4.3" if sec is None else sec.string("params", "thesis-table-4.3")
    lpv_path = Path(name).expanduser() if looks_like_path(name) else shipped.lpv_table_file(name)
    if not lpv_path.is_absolute():
        lpv_path = base_dir / lpv_path
    if not lpv_path.is_file():
        where = (sec.fail_key, "params") if sec is not None else (root.fail_key, "dynamics")
        where[0](where[1], f"no LPV parameter file {name!r} (looked for {lpv_path})")
    lpv = load_lpv_params(str(lpv_path))
    mass = lpv.mass_min_kg if sec is None else sec.number("mass_kg", lpv.mass_min_kg, gt=0)
    m11 = mass + lpv.m11_offset_kg
    expected = {"m11": m11, "m33": lpv.m33_kg, "d11": lpv.d11, "d33": lpv.d33_0 + lpv.d33_per_kg * mass}
    for key, want in expected.items():
        got = getattr(vessel, key)
        if abs(got - want) > _LPV_MATCH_REL * abs(want):
            root.fail_key(key, f"dynamics lpv-178 at mass_kg = {mass:g}: expected the LPV model's {key} = "
                               f"{want:.6g}, got {got:g}")
    want = lpv.rudder_moment_per_rad_nm
    if abs(vessel.steering.moment_per_unit - want) > _LPV_MATCH_REL * want:
        root.fail_key("steering", f"dynamics lpv-178: expected the LPV model's rudder moment "
                                  f"moment_per_rad_nm = {want:.6g}, got {vessel.steering.moment_per_unit:g}")
    return root.build(VesselDynamics, kind=kind, lpv=lpv, mass_kg=mass)


def _read_vessel_file(name_or_path: str, source: str | None) -> tuple[VesselParams, VesselDynamics]:
    base = Path(source).parent if source else None
    try:
        path = resolve_vessel(name_or_path, base)
    except LookupError as exc:
        raise ConfigError(str(exc), file=source, field="vessel") from None
    root = _vessel_root(read_config_text(path), str(path))
    vessel = _vessel_of(root)
    dynamics = _read_dynamics(root, vessel, path.parent)
    return replace(vessel, lpv=dynamics.lpv), dynamics


def load_vessel_dynamics(name_or_path: str, source: str | None = None) -> VesselDynamics:
    """The SITL model of a vessel file (its ``dynamics`` and ``lpv`` keys), as :func:`load_vessel` finds it."""
    return _read_vessel_file(name_or_path, source)[1]


def load_vessel_and_dynamics(name_or_path: str, source: str | None = None) -> tuple[VesselParams, VesselDynamics]:
    """:func:`load_vessel` and :func:`load_vessel_dynamics` of one vessel file, read once."""
    return _read_vessel_file(name_or_path, source)


def load_vessel(name_or_path: str, source: str | None = None) -> VesselParams:
    """Read a vessel file by name (a shipped vessel) or path, with its LPV model when it has one.

    Parameters
    ----------
    name_or_path:
        A vessel name or a path to a vessel YAML.
    source:
        The file that names the vessel, if any: relative paths are taken from
        its directory, and a missing vessel is reported against it.
    """
    return _read_vessel_file(name_or_path, source)[0]


# ---------------------------------------------------------------- airframes and LPV tables

def load_airframe(name_or_path: str) -> QuadrotorParams:
    """Read a shipped airframe (``uvpilot/vehicles/quadrotor/airframes/<name>.yaml``) or a path into
    :class:`QuadrotorParams`.

    Raises
    ------
    ConfigError
        Missing file, unknown or missing key, or a value out of range (file, line, field).
    """
    p = Path(name_or_path)
    if not (p.suffix in (".yaml", ".yml") or "/" in name_or_path):
        p = shipped.airframe_file(name_or_path)
    if not p.is_file():
        names = ", ".join(shipped.airframe_names()) or "(none)"
        raise ConfigError(f"airframe {name_or_path!r} not found (looked for {p}); available: {names}")
    source = str(p)
    root = Section.root(load_yaml(read_config_text(p), source, error=ConfigError),
                        source=source, error=ConfigError, allowed=_AIRFRAME_KEYS)

    def triple(key: str) -> tuple[float, float, float]:
        items = list(root.item(key).items())
        if len(items) != 3:
            root.fail_key(key, f"expected a list of 3 numbers, got {len(items)}")
        return tuple(it.number(ge=0) for it in items)  # type: ignore[return-value]

    gsec = root.section("ground", _GROUND_KEYS)
    ground = GroundContactParams() if gsec is None else gsec.build(
        GroundContactParams, **{k: gsec.number(k, getattr(GroundContactParams, k), gt=0) for k in _GROUND_KEYS})
    pos = {k: root.number(k, gt=0) for k in ("mass_kg", "gravity_mps2", "ix_kgm2", "iy_kgm2", "iz_kgm2", "arm_m",
                                             "thrust_to_moment_m", "motor_gain_n", "motor_bandwidth_rad_s",
                                             "thrust_limit_n", "thrust_rate_limit_n_s", "pwm_max")}
    return root.build(
        QuadrotorParams,
        name=root.string("name"),
        drag_translational_ns_m=triple("drag_translational_ns_m"),
        drag_rotational_nms_rad=triple("drag_rotational_nms_rad"),
        pwm_min=root.number("pwm_min", 0.0, ge=0),
        pwm_rate_limit_per_s=root.number("pwm_rate_limit_per_s", math.inf, gt=0, allow_inf=True),
        ground=ground,
        **pos,
    )


_FIXEDWING_KEYS = ("name", "trim_speed_mps", "gravity_mps2", "speed_min_mps", "speed_max_mps", "a_long", "b_long",
                   "a_lat", "b_lat", "limit_deg", "throttle_limit", "rate_limit_deg_s")


def load_fixedwing_airframe(name_or_path: str) -> FixedWingParams:
    """Read a shipped fixed-wing airframe (``uvpilot/vehicles/fixedwing/airframes/<name>.yaml``) or a path into
    :class:`FixedWingParams`: the matrices A_f, B_f, A_l, B_l of (232) as lists of rows.

    Raises
    ------
    ConfigError
        Missing file, unknown or missing key, a matrix of the wrong shape, or a value out of range.
    """
    p = Path(name_or_path)
    if not (p.suffix in (".yaml", ".yml") or "/" in name_or_path):
        p = shipped.fixedwing_airframe_file(name_or_path)
    if not p.is_file():
        names = ", ".join(shipped.fixedwing_airframe_names()) or "(none)"
        raise ConfigError(f"fixed-wing airframe {name_or_path!r} not found (looked for {p}); available: {names}")
    source = str(p)
    root = Section.root(load_yaml(read_config_text(p), source, error=ConfigError),
                        source=source, error=ConfigError, allowed=_FIXEDWING_KEYS)

    def matrix(key: str, cols: int) -> list[list[float]]:
        rows = list(root.item(key).items())
        if len(rows) != 4:
            root.fail_key(key, f"expected 4 rows, got {len(rows)}")
        out = []
        for row in rows:
            cells = list(row.items())
            if len(cells) != cols:
                row.fail(f"expected a row of {cols} numbers, got {len(cells)}")
            out.append([c.number() for c in cells])
        return out

    def rate_limits() -> tuple[float, ...]:
        sec = root.section("rate_limit_deg_s", ("elevator", "throttle", "aileron", "rudder"), required=True)
        assert sec is not None
        return tuple(math.radians(sec.number(k, gt=0)) for k in ("elevator", "throttle", "aileron", "rudder"))

    trim = root.number("trim_speed_mps", gt=0)
    lo = root.number("speed_min_mps", 0.0, ge=0, lt=trim)
    hi = root.number("speed_max_mps", math.inf, gt=trim, allow_inf=True)
    return root.build(
        FixedWingParams,
        name=root.string("name"),
        trim_speed_mps=trim,
        gravity_mps2=root.number("gravity_mps2", gt=0),
        a_long=matrix("a_long", 4), b_long=matrix("b_long", 2), a_lat=matrix("a_lat", 4), b_lat=matrix("b_lat", 2),
        limit_rad=math.radians(root.number("limit_deg", gt=0, lt=90)),
        throttle_limit=root.number("throttle_limit", None, gt=0),
        rate_limit_rad_s=rate_limits(),
        speed_min_mps=lo, speed_max_mps=hi,
    )


# --------------------------------------------------------------------------- mixer (5)


def load_lpv_params(name_or_path: str = "thesis-table-4.3") -> LpvUsvParams:
    """Read an LPV vessel file by name (shipped: ``uvpilot/vehicles/usv/lpv/<name>.yaml``) or path.

    Raises
    ------
    MissionError
        Naming the file, line and field of a missing, unknown or out-of-range key.
    """
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = shipped.lpv_table_file(name_or_path)
    if not path.is_file():
        raise MissionError(f"no LPV vessel file {str(path)!r}", file=str(name_or_path))
    src = str(path)
    keys = ("name", "m11_offset_kg", "m33_kg", "d11", "d33_0", "d33_per_kg", "rudder_moment_per_deg_nm",
            "mass_min_kg", "mass_max_kg", "effectiveness_min", "thrust_limit_n", "rudder_limit_deg")
    sec = Section.root(load_yaml(read_mission_text(path), src), source=src, error=MissionError,
                       allowed=keys)
    sec.string("name")
    return sec.build(
        LpvUsvParams,
        m11_offset_kg=sec.number("m11_offset_kg", ge=0),
        m33_kg=sec.number("m33_kg", gt=0),
        d11=sec.number("d11", gt=0),
        d33_0=sec.number("d33_0", ge=0),
        d33_per_kg=sec.number("d33_per_kg", ge=0),
        rudder_moment_per_rad_nm=math.degrees(sec.number("rudder_moment_per_deg_nm", gt=0)),
        mass_min_kg=sec.number("mass_min_kg", gt=0),
        mass_max_kg=sec.number("mass_max_kg", gt=0),
        effectiveness_min=sec.number("effectiveness_min", gt=0, lt=1),
        thrust_limit_n=sec.number("thrust_limit_n", gt=0),
        rudder_limit_rad=math.radians(sec.number("rudder_limit_deg", gt=0, lt=90)),
    )
