"""The fixed-wing's own part of the mission and service-config schema (``vehicle: fixedwing``).

A mission becomes a :class:`uvpilot.mission.Mission` (its own part in ``kind_settings`` and
``sim``), a configuration a :class:`uvpilot.config.ServiceConfig`. Each leaf mapping of its own
is a :class:`uvpilot.schema_fields.Record` listed in :data:`RECORDS`. A mission (degrees in YAML
become radians)::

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
      engine: compiled            # compiled (default: kernels where they cover the run) | reference
      faults:                     # (234), each from start_s (until end_s, default .inf)
        - {surface: aileron, kind: stuck, value_deg: 20, start_s: 60}
        # surface elevator | throttle | aileron | rudder; kind stuck (value_deg, or where it is),
        # floating, outage (no value), loe (value: the fraction lost, in [0, 1])
      noise: {speed_std_mps: 0.05, bank_std_deg: 0.05, sample_s: 0.01}   # optional: Gaussian noise on
        # the measured airspeed and bank (5.3.1's scenario 3), redrawn every sample_s; seed: the sim's

Where ``guidance`` gives no law, lookahead or switching, the aircraft's defaults are used
(proportional LOS, a lookahead of 3 km, a circle of acceptance of 600 m: at 139 m/s a 30 deg
bank turns on a radius of 3.4 km, so a boat's metres would never converge).

A configuration names ``airframe``, ``speed_mps`` (the airspeed of a mission without
DO_CHANGE_SPEED, within the airframe's band), ``guidance`` and ``control`` as a mission does,
beside the shared sections (ids, links, loop, logs, state, failsafe); the loop rate defaults
to the kind's 50 Hz, and in lockstep must be the SITL's step (1 / sim.dt_s).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from uvpilot.control.fixedwing_lqr import DEFAULT_FIXEDWING_LAW, FIXEDWING_LAWS
from uvpilot.config import ServiceConfig, read_service
from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError, MissionError
from uvpilot.guidance.params import GuidanceParams, LookaheadParams, SwitchingParams
from uvpilot.mission import END_S, FRAMES, START_S, Mission, read_home, read_waypoint_list, read_window, wire_f32
from uvpilot.models.fixedwing import SURFACE_FAULT_KINDS, SURFACE_NAMES, SurfaceFault
from uvpilot.param_sections import GUIDANCE_KEYS, read_guidance
from uvpilot.schema_fields import DEGREES, Field, Record
from uvpilot.vehicles.usv.schema import ENGINES
from uvpilot.yaml_source import Item, Section, YamlMap, describe

__all__ = ["FixedWingSettings", "FixedWingSimStart", "FixedWingNoise", "FixedWingSimSpec", "read_fixedwing_mission",
           "read_fixedwing_config", "read_fixedwing_guidance", "DEFAULT_GUIDANCE", "ENGINES", "SIM", "SIM_START",
           "SURFACE_FAULT", "NOISE", "ALTITUDE", "LAW", "RECORDS"]

_SIM_KEYS = ("start", "duration_s", "seed", "dt_s", "engine", "faults", "noise")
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
class FixedWingNoise:
    """Gaussian noise on the measured airspeed (m/s) and bank (rad), redrawn every ``sample_s``.

    ``seed`` None: the sim's seed.
    """

    speed_std_mps: float = 0.0
    bank_std_rad: float = 0.0
    sample_s: float = 0.01
    seed: int | None = None


@dataclass(frozen=True)
class FixedWingSimSpec:
    """The simulated world of a fixed-wing mission: start, duration, seed, step, surface faults and noise."""

    start: FixedWingSimStart
    duration_s: float
    altitude_m: float
    seed: int = 0
    dt_s: float = 0.02
    faults: tuple[SurfaceFault, ...] = ()
    noise: FixedWingNoise | None = None
    engine: str = "compiled"

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {self.engine!r}")


# ---------------------------------------------------------------- declarations

#: the one altitude of every waypoint (the z of MISSION_ITEM_INT, float32)
ALTITUDE = Field("altitude_m", unit="m", gt=0, wire=wire_f32, required=True, doc="the altitude of every waypoint")

#: ``control.law``: the inner loop (fw-lqr, or the adaptive FTC of 5.2.2: fw-mrac, fw-mrac-classic)
LAW = Field("law", type="choice", choices=tuple(FIXEDWING_LAWS), default=DEFAULT_FIXEDWING_LAW,
            doc="the inner loop (uvpilot.control.fixedwing_lqr)")

SIM = Record("sim", None, (
    Field("duration_s", unit="s", gt=0, required=True, doc="length of the run"),
    Field("seed", type="integer", ge=0, default=0, doc="seed of every random process"),
    Field("dt_s", unit="s", gt=0, le=0.05, default=0.02, doc="control and physics period (whole milliseconds)"),
    Field("engine", type="choice", choices=ENGINES, default="compiled",
          doc="compiled kernels, or the Python reference (the same trajectory)"),
), doc="the run's own keys (beside start and faults)")

SIM_START = Record("sim.start", FixedWingSimStart, (
    Field("north_m", unit="m", doc="north of home"),
    Field("east_m", unit="m", doc="east of home"),
    Field("heading_deg", attr="heading_rad", unit="deg", convert=DEGREES, doc="heading (and course) from north"),
), doc="where the aircraft starts: trimmed, wings level, at altitude_m")

SURFACE_FAULT = Record("sim.faults[]", None, (
    Field("surface", type="choice", choices=SURFACE_NAMES, doc="the faulty input of (232)"),
    Field("kind", type="choice", choices=SURFACE_FAULT_KINDS, doc="fault of (234)"),
    Field("value", ge=0, le=1, optional=True, doc="loe: the fraction of effectiveness lost"),
    Field("value_deg", attr="value_rad", unit="deg", ge=-90, le=90, optional=True, convert=DEGREES,
          doc="stuck: the deflection about trim (absent: where the surface is)"),
    START_S,
    END_S,
), doc="a surface fault (234) on [start_s, end_s)")

NOISE = Record("sim.noise", FixedWingNoise, (
    Field("speed_std_mps", unit="m/s", ge=0, doc="standard deviation of the airspeed's noise"),
    Field("bank_std_deg", attr="bank_std_rad", unit="deg", ge=0, le=90, convert=DEGREES,
          doc="standard deviation of the bank angle's noise"),
    Field("sample_s", unit="s", gt=0, doc="noise sample period"),
    Field("seed", type="integer", ge=0, optional=True, doc="its random seed (absent: the sim's)"),
), doc="Gaussian noise on the measured airspeed and bank")

RECORDS = (SIM, SIM_START, SURFACE_FAULT, NOISE)


# ---------------------------------------------------------------- readers

def _read_fault(it: Item, duration_s: float) -> SurfaceFault:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a surface fault {{surface, kind, ...}}, got {describe(it.value)}")
    sec = it.section(SURFACE_FAULT.keys)
    values = SURFACE_FAULT.read_values(sec, omit=("value", "value_deg", "start_s", "end_s"))
    kind = values["kind"]
    start_s, end_s = read_window(sec, duration_s)
    value: float | None = None
    if kind == "loe":
        if sec.has("value_deg"):
            sec.fail_key("value_deg", "a loe fault takes value (the fraction lost), not value_deg")
        value = replace(SURFACE_FAULT.field("value"), required=True, optional=False).read(sec)
    elif kind == "stuck":
        if sec.has("value"):
            sec.fail_key("value", "a stuck fault takes value_deg (the deflection it is stuck at)")
        value = SURFACE_FAULT.field("value_deg").read(sec, None)
    else:
        for key in ("value", "value_deg"):
            if sec.has(key):
                sec.fail_key(key, f"a {kind} fault takes no value (the surface gives no deflection about trim)")
    return sec.build(SurfaceFault, surface=values["surface"], kind=kind, start_s=start_s, end_s=end_s, value=value)


def _read_sim(root: Section, altitude_m: float) -> FixedWingSimSpec | None:
    sim = root.section("sim", _SIM_KEYS)
    if sim is None:
        return None
    start = SIM_START.read_or_default(sim, "start")
    run = SIM.read_values(sim)
    if abs(run["dt_s"] * 1000.0 - round(run["dt_s"] * 1000.0)) > 1e-9:
        sim.fail_key("dt_s", f"expected a whole number of milliseconds, got {run['dt_s']:g}")
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_fault(f, run["duration_s"]) for f in faults_it.items())
    noise = None if (n := NOISE.section(sim, "noise")) is None else NOISE.read(n)
    return FixedWingSimSpec(start=start, altitude_m=altitude_m, faults=faults, noise=noise, **run)


def _read_law(root: Section) -> str:
    """``control.law``, the inner loop (default ``fw-lqr``)."""
    ctl = root.section("control", (LAW.key,))
    return DEFAULT_FIXEDWING_LAW if ctl is None else LAW.read(ctl, DEFAULT_FIXEDWING_LAW)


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
    if root.optional("guidance") is None:
        return DEFAULT_GUIDANCE
    g = read_guidance(root, "straight")
    sec = root.section("guidance", GUIDANCE_KEYS)
    assert sec is not None
    return replace(g, law=g.law if sec.has("law") else DEFAULT_GUIDANCE.law,
                   lookahead=g.lookahead if sec.has("lookahead") else DEFAULT_GUIDANCE.lookahead,
                   switching=g.switching if sec.has("switching") else DEFAULT_GUIDANCE.switching)


def read_fixedwing_mission(root: Section, source: str, base_dir: Path | None, kind: Any) -> Any:
    """A fixed-wing mission (see the module docstring) as a :class:`uvpilot.mission.Mission`."""
    for key in ("vessel", "path", "takeoff", "land"):
        if root.has(key):
            root.fail_key(key, f"a fixed-wing mission has no {key}")
    airframe, params = _read_airframe(root, base_dir)
    frame = root.choice("frame", FRAMES, "local")
    home = read_home(root, frame)
    lo, hi = params.speed_min_mps, params.speed_max_mps
    speed = root.number("speed_mps", ge=lo, le=hi, wire=wire_f32)
    altitude = ALTITUDE.read(root)
    guidance = read_fixedwing_guidance(root)
    law = _read_law(root)
    waypoints = tuple(replace(w, up_m=altitude) for w in read_waypoint_list(root, frame, home,
                                                                                what="a fixed-wing waypoint"))
    for i, w in enumerate(waypoints):
        if w.speed_mps is not None and not lo <= w.speed_mps <= hi:
            raise MissionError(f"expected a speed within the airframe's band [{lo:g}, {hi:g}] m/s, got "
                               f"{w.speed_mps:g}", file=source, line=w.line, field=f"waypoints[{i}].speed_mps")
    rtl = root.boolean("return_to_launch", False)
    sim = _read_sim(root, altitude)
    return Mission(source=source, kind=kind, vessel=airframe, frame=frame, home=home, speed_mps=speed,
                   guidance=guidance, control=ControlParams(), waypoints=waypoints, sim=sim,
                   return_to_launch=rtl, airframe=airframe, kind_settings=FixedWingSettings(altitude, law))


def read_fixedwing_config(root: Section, source: str, base: Path | None, kind: Any) -> ServiceConfig:
    """A fixed-wing's service configuration (see the module docstring): airframe, speed, guidance, inner law."""
    for key in ("vessel", "path"):
        if root.has(key):
            root.fail_key(key, f"a fixed-wing configuration has no {key}; it names an airframe")
    airframe, params = _read_airframe(root, base)
    common = read_service(root, base, kind)
    speed = root.number("speed_mps", ge=params.speed_min_mps, le=params.speed_max_mps)
    guidance = read_fixedwing_guidance(root)
    law = _read_law(root)
    return ServiceConfig(source=source, kind=kind, vessel="", guidance=guidance, control=ControlParams(),
                         default_speed_mps=speed, airframe=airframe,
                         kind_settings=FixedWingSettings(altitude_m=0.0, law=law), **common)
