"""A fixed-wing mission's YAML (``vehicle: fixedwing``) -> :class:`uvpilot.mission.Mission`.

Schema (degrees in YAML become radians)::

    vehicle: fixedwing
    airframe: thesis-5.3          # required: a shipped fixed-wing airframe
                                  #   (uvpilot/vehicles/fixedwing/airframes/), or a path to one
    frame: local                  # local: waypoints [north_m, east_m]; global: [lat_deg, lon_deg]
    home: {lat_deg: 45.5, lon_deg: -73.6, alt_m: 0}
    speed_mps: 139                # required: airspeed, within the airframe's speed band
    altitude_m: 300               # required, > 0: the constant altitude of every waypoint (5.1.1)
    guidance:                     # the LOS guidance of uvpilot.param_sections (law, lookahead, switching)
      law: los
      lookahead: 3000
      switching: {kind: circle, acceptance_radius_m: 600}
    control: {law: fw-lqr}        # the inner loop (uvpilot.control.fixedwing_lqr.FIXEDWING_LAWS)
    waypoints: [[0, 20000], ...]  # at least one, each within 100 km of home
    return_to_launch: false
    sim:
      start: {north_m: 0, east_m: 0, heading_deg: 90}   # trimmed, wings level, at altitude_m
      duration_s: 700             # required, > 0
      seed: 0
      dt_s: 0.02                  # > 0, <= 0.05, a whole number of milliseconds
      faults:                     # (234), each from start_s (until end_s, default .inf)
        - {surface: aileron, kind: stuck, value_deg: 20, start_s: 60}
        # surface elevator | throttle | aileron | rudder; kind stuck (value_deg, or where it is),
        # floating, outage (no value), loe (value: the fraction lost, in [0, 1])

Where ``guidance`` gives no law, lookahead or switching, the aircraft's defaults are used
(proportional LOS, a lookahead of 3 km, a circle of acceptance of 600 m: at 139 m/s a 30 deg bank turns on a
radius of 3.4 km, so a boat's metres would never converge).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uvpilot.control.fixedwing_lqr import DEFAULT_FIXEDWING_LAW, FIXEDWING_LAWS
from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError, MissionError
from uvpilot.guidance.params import GuidanceParams, LookaheadParams, SwitchingParams
from uvpilot.models.fixedwing import SURFACE_FAULT_KINDS, SURFACE_NAMES, SurfaceFault
from uvpilot.yaml_source import Item, Section, YamlMap, describe

__all__ = ["FixedWingSettings", "FixedWingSimStart", "FixedWingSimSpec", "read_fixedwing_mission",
           "DEFAULT_GUIDANCE"]

_SIM_KEYS = ("start", "duration_s", "seed", "dt_s", "faults")
_FAULT_KEYS = ("surface", "kind", "value", "value_deg", "start_s", "end_s")
#: an aircraft's guidance when the mission gives none (see the module docstring)
DEFAULT_GUIDANCE = GuidanceParams(law="los", path="straight", lookahead=LookaheadParams(delta_m=3000.0),
                                  switching=SwitchingParams(kind="circle", acceptance_radius_m=600.0))


@dataclass(frozen=True)
class FixedWingSettings:
    """What a fixed-wing mission adds to :class:`Mission` (its ``kind_settings``)."""

    altitude_m: float
    law: str = DEFAULT_FIXEDWING_LAW


@dataclass(frozen=True)
class FixedWingSimStart:
    north_m: float = 0.0
    east_m: float = 0.0
    heading_rad: float = 0.0


@dataclass(frozen=True)
class FixedWingSimSpec:
    """The simulated world of a fixed-wing mission: start, duration, seed, step and surface faults."""

    start: FixedWingSimStart
    duration_s: float
    altitude_m: float
    seed: int = 0
    dt_s: float = 0.02
    faults: tuple[SurfaceFault, ...] = ()


def _read_fault(it: Item, duration_s: float) -> SurfaceFault:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a surface fault {{surface, kind, ...}}, got {describe(it.value)}")
    sec = it.section(_FAULT_KEYS)
    surface = sec.choice("surface", SURFACE_NAMES)
    kind = sec.choice("kind", SURFACE_FAULT_KINDS)
    start_s = sec.number("start_s", ge=0)
    if start_s >= duration_s:
        sec.fail_key("start_s", f"expected a start before the end of the run (sim.duration_s = {duration_s:g}), "
                                f"got {start_s:g}")
    end_s = sec.number("end_s", math.inf, gt=start_s, allow_inf=True)
    value: float | None = None
    if kind == "loe":
        if sec.has("value_deg"):
            sec.fail_key("value_deg", "a loe fault takes value (the fraction lost), not value_deg")
        value = sec.number("value", ge=0, le=1)
    elif kind == "stuck":
        if sec.has("value"):
            sec.fail_key("value", "a stuck fault takes value_deg (the deflection it is stuck at)")
        deg = sec.number("value_deg", None, ge=-90, le=90)
        value = None if deg is None else math.radians(deg)
    else:
        for key in ("value", "value_deg"):
            if sec.has(key):
                sec.fail_key(key, f"a {kind} fault takes no value (the surface gives no deflection about trim)")
    return sec.build(SurfaceFault, surface=surface, kind=kind, start_s=start_s, end_s=end_s, value=value)


def _read_sim(root: Section, altitude_m: float) -> FixedWingSimSpec | None:
    sim = root.section("sim", _SIM_KEYS)
    if sim is None:
        return None
    st = sim.section("start", ("north_m", "east_m", "heading_deg"))
    start = FixedWingSimStart() if st is None else FixedWingSimStart(
        north_m=st.number("north_m", 0.0), east_m=st.number("east_m", 0.0),
        heading_rad=math.radians(st.number("heading_deg", 0.0)))
    duration_s = sim.number("duration_s", gt=0)
    dt_s = sim.number("dt_s", 0.02, gt=0, le=0.05)
    if abs(dt_s * 1000.0 - round(dt_s * 1000.0)) > 1e-9:
        sim.fail_key("dt_s", f"expected a whole number of milliseconds, got {dt_s:g}")
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_fault(f, duration_s) for f in faults_it.items())
    return FixedWingSimSpec(start=start, duration_s=duration_s, altitude_m=altitude_m,
                            seed=sim.integer("seed", 0, ge=0), dt_s=dt_s, faults=faults)


def _read_airframe(root: Section, base_dir: Path | None) -> tuple[str, Any]:
    from uvpilot.loading.catalogue import load_fixedwing_airframe

    name = root.string("airframe")
    path = Path(name)
    is_path = path.suffix in (".yaml", ".yml") or "/" in name
    if is_path and not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    try:
        params = load_fixedwing_airframe(str(path) if is_path else name)  # it must load: nothing half-valid
    except ConfigError as exc:
        if "not found" in str(exc):
            root.fail_key("airframe", str(exc))
        raise
    return (str(path.resolve()) if is_path else name), params


def read_fixedwing_guidance(root: Section) -> GuidanceParams:
    """``guidance`` as the boats write it, with an aircraft's lookahead and switching where it gives none."""
    from uvpilot.param_sections import read_guidance

    if root.optional("guidance") is None:
        return DEFAULT_GUIDANCE
    g = read_guidance(root, "straight")
    sec = root.section("guidance", ("law", "lookahead", "switching", "alos", "ilos", "min_speed_mps"))
    assert sec is not None
    return replace(g, law=g.law if sec.has("law") else DEFAULT_GUIDANCE.law,
                   lookahead=g.lookahead if sec.has("lookahead") else DEFAULT_GUIDANCE.lookahead,
                   switching=g.switching if sec.has("switching") else DEFAULT_GUIDANCE.switching)


def read_fixedwing_mission(root: Section, source: str, base_dir: Path | None, kind: Any) -> Any:
    """A fixed-wing mission (see the module docstring) as a :class:`uvpilot.mission.Mission`."""
    from uvpilot.mission import FRAMES, Mission, _read_home, _read_waypoints, _wire_f32

    for key in ("vessel", "path", "takeoff", "land"):
        if root.has(key):
            root.fail_key(key, f"a fixed-wing mission has no {key}")
    airframe, params = _read_airframe(root, base_dir)
    frame = root.choice("frame", FRAMES, "local")
    home = _read_home(root, frame)
    lo, hi = params.speed_min_mps, params.speed_max_mps
    speed = root.number("speed_mps", ge=lo, le=hi, wire=_wire_f32)
    altitude = root.number("altitude_m", gt=0, wire=_wire_f32)
    guidance = read_fixedwing_guidance(root)
    ctl = root.section("control", ("law",))
    law = DEFAULT_FIXEDWING_LAW if ctl is None else ctl.choice("law", tuple(FIXEDWING_LAWS), DEFAULT_FIXEDWING_LAW)
    waypoints = tuple(replace(w, up_m=altitude) for w in _read_waypoints(root, frame, home))
    for i, w in enumerate(waypoints):
        if w.speed_mps is not None and not lo <= w.speed_mps <= hi:
            raise MissionError(f"expected a speed within the airframe's band [{lo:g}, {hi:g}] m/s, got "
                               f"{w.speed_mps:g}", file=source, line=w.line, field=f"waypoints[{i}].speed_mps")
    rtl = root.boolean("return_to_launch", False)
    sim = _read_sim(root, altitude)
    return Mission(source=source, kind=kind, vessel=airframe, frame=frame, home=home, speed_mps=speed,
                   guidance=guidance, control=ControlParams(), waypoints=waypoints, sim=sim,
                   return_to_launch=rtl, airframe=airframe, kind_settings=FixedWingSettings(altitude, law))
