"""The quadrotor's own part of the mission and service-config schema: airframe, take-off, landing, sim world.

A quadrotor's mission names an ``airframe`` (a shipped airframe or a path), flies
waypoints with ``up_m``, may take off (``takeoff``) and ``land``, reads the quadrotor's
``guidance`` and ``control`` (:mod:`uvpilot.param_sections`), and its ``sim`` world holds
``start``, motor ``faults``, ``battery``, ``payload``, force ``disturbances`` and sensor
``noise`` (the YAML is in :mod:`uvpilot.mission`). Each leaf mapping is a
:class:`uvpilot.schema_fields.Record`; a rule between fields (a fault's value by its
kind, the battery's end defaulting to its start) is a small function beside it.
:class:`uvpilot.vehicles.quadrotor.kind.QuadrotorKind` calls :func:`read_quad_mission`
and :func:`read_quad_config`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from uvpilot.config import ServiceConfig, read_service
from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError
from uvpilot.guidance.params import GuidanceParams
from uvpilot.loading.catalogue import load_airframe
from uvpilot.mission import (
    END_S, FAULT_VALUE, FRAMES, START_S, Mission, PayloadChange, read_fault_value, read_home, read_payload,
    read_waypoint_list, read_window, waypoint_record, wire_f32,
)
from uvpilot.models.faults import FAULT_KINDS, FaultSpec
from uvpilot.models.quadrotor import MOTOR_NAMES, BatteryDrain, ForceDisturbance
from uvpilot.param_sections import read_quad_control, read_quad_guidance, read_quad_resynthesis, read_quad_schedule
from uvpilot.schema_fields import DEGREES, Field, Record
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.yaml_source import Item, Section, YamlMap, describe
from uvpilot.vehicles.engine import ENGINES

__all__ = [
    "QuadSimStart", "MotorFault", "NoiseSpec", "QuadSimSpec", "QUAD_DISTURBANCE_AXES", "QUAD_SIM_KEYS", "QUAD_ENGINES",
    "SIM", "SIM_START", "TAKEOFF", "UP_M", "WAYPOINT", "MOTOR_FAULT", "BATTERY", "FORCE", "NOISE", "RECORDS",
    "force_vector", "force_of", "read_quad_mission", "read_quad_config",
]

QUAD_SIM_KEYS = ("start", "duration_s", "seed", "dt_s", "engine", "faults", "battery", "payload", "disturbances",
                 "noise")
#: ``sim.engine``: compiled kernels where they cover the world and the law, or the Python reference
QUAD_ENGINES = ENGINES  # every kind names the same two (uvpilot.vehicles.engine)
#: axes of a quadrotor force disturbance (NED north, east; up)
QUAD_DISTURBANCE_AXES = ("north", "east", "up")


@dataclass(frozen=True)
class QuadSimStart:
    """Where a simulated quadrotor starts, hovering: NED north/east, altitude up, heading."""

    north_m: float = 0.0
    east_m: float = 0.0
    up_m: float = 0.0
    heading_rad: float = 0.0


@dataclass(frozen=True)
class MotorFault:
    """A fault (11) of one motor; ``spec.actuator`` is ``thrust``."""

    motor: str
    spec: FaultSpec

    def __post_init__(self) -> None:
        if self.motor not in MOTOR_NAMES:
            raise ValueError(f"motor must be one of {', '.join(MOTOR_NAMES)}, got {self.motor!r}")


@dataclass(frozen=True)
class NoiseSpec:
    """Gaussian sensor noise on every measured state (:class:`uvpilot.models.quadrotor.SensorNoise`).

    ``seed`` None: the sim's seed.
    """

    variance: float = 1e-4
    sample_s: float = 0.01
    seed: int | None = None


@dataclass(frozen=True)
class QuadSimSpec:
    """A quadrotor's simulated world.

    ``payload`` holds total-mass changes (as the boat's); ``disturbances`` are
    forces in the model's earth frame (z up, y west: :mod:`uvpilot.models.quadrotor`).
    ``engine`` (one of :data:`QUAD_ENGINES`) asks for the compiled plant and inner law, which
    fall back to the reference (and say so) where they lack a part.
    """

    start: QuadSimStart
    duration_s: float
    seed: int = 0
    dt_s: float = 0.01
    faults: tuple[MotorFault, ...] = ()
    battery: BatteryDrain | None = None
    payload: tuple[PayloadChange, ...] = ()
    disturbances: tuple[ForceDisturbance, ...] = ()
    noise: NoiseSpec | None = None
    engine: str = "compiled"

    def __post_init__(self) -> None:
        if self.engine not in QUAD_ENGINES:
            raise ValueError(f"engine must be one of {QUAD_ENGINES}, got {self.engine!r}")


# ---------------------------------------------------------------- declarations

SIM = Record("sim", None, (
    Field("duration_s", unit="s", gt=0, required=True, doc="length of the run"),
    Field("seed", type="integer", ge=0, default=0, doc="seed of every random process"),
    Field("dt_s", unit="s", gt=0, le=0.05, default=0.01, doc="control and physics period (whole milliseconds)"),
    Field("engine", type="choice", choices=QUAD_ENGINES, default="compiled",
          doc="compiled kernels, or the Python reference (the same trajectory)"),
), doc="the run's own keys (beside start, faults, ...)")

SIM_START = Record("sim.start", QuadSimStart, (
    Field("north_m", unit="m", doc="north of home"),
    Field("east_m", unit="m", doc="east of home"),
    Field("up_m", unit="m", ge=0, doc="altitude above home"),
    Field("heading_deg", attr="heading_rad", unit="deg", convert=DEGREES, doc="heading from north"),
), doc="where the quadrotor starts, hovering")

TAKEOFF = Record("takeoff", None, (
    Field("altitude_m", unit="m", gt=0, wire=wire_f32, required=True, doc="climb vertically to this altitude"),
), doc="a vertical climb before the route")

#: a quadrotor waypoint's third coordinate (the z of MISSION_ITEM_INT, float32)
UP_M = Field("up_m", unit="m", ge=0, wire=wire_f32, required=True, doc="altitude above home")

#: a quadrotor's waypoint mapping, by frame: the frame's two keys, up_m, the options
WAYPOINT = {frame: waypoint_record(frame, UP_M) for frame in FRAMES}

MOTOR_FAULT = Record("sim.faults[]", None, (
    Field("motor", type="choice", choices=MOTOR_NAMES, doc="the faulty motor"),
    Field("kind", type="choice", choices=FAULT_KINDS, doc="fault model (11)"),
    FAULT_VALUE,
    START_S,
    END_S,
), doc="a motor fault (11) on [start_s, end_s)")

BATTERY = Record("sim.battery", BatteryDrain, (
    Field("start_v", unit="V", gt=0, doc="voltage at start_s"),
    Field("end_v", unit="V", gt=0, doc="voltage from end_s on"),
    Field("start_s", unit="s", ge=0, doc="start of the drain"),
    Field("end_s", unit="s", ge=0, doc="end of the drain (absent: start_s, a step)"),
), doc="a linear battery drain, seen as thrust effectiveness (4.4.5)")

FORCE = Record("sim.disturbances[]", None, (
    Field("axis", type="choice", choices=QUAD_DISTURBANCE_AXES, doc="NED north, east, or up"),
    Field("force_n", unit="N", required=True, doc="the force along the axis"),
    replace(START_S, default=0.0),
    END_S,
), doc="an external force on [start_s, end_s)")

NOISE = Record("sim.noise", NoiseSpec, (
    Field("variance", ge=0, doc="variance of the noise on every measured state"),
    Field("sample_s", unit="s", gt=0, doc="noise sample period"),
    Field("seed", type="integer", ge=0, optional=True, doc="its random seed (absent: the sim's)"),
), doc="Gaussian sensor noise")

RECORDS = (SIM, SIM_START, TAKEOFF, *WAYPOINT.values(), MOTOR_FAULT, BATTERY, FORCE, NOISE)


def force_vector(axis: str, force_n: float) -> tuple[float, float, float]:
    """The model's earth-frame vector (north, west, up) of a force along a NED axis or up."""
    return {"north": (force_n, 0.0, 0.0), "east": (0.0, -force_n, 0.0), "up": (0.0, 0.0, force_n)}[axis]


def force_of(d: ForceDisturbance) -> tuple[str, float]:
    """(axis, force_n) of a disturbance along one axis (the inverse of :func:`force_vector`)."""
    x, y, z = (float(v) for v in d.force_n)
    nonzero = [i for i, v in enumerate((x, y, z)) if v != 0.0]
    if len(nonzero) > 1:
        raise ValueError(f"a force disturbance acts on one axis in a mission; got {d.force_n!r}")
    axis = "north" if not nonzero else QUAD_DISTURBANCE_AXES[nonzero[0]]
    return axis, {"north": x, "east": -y, "up": z}[axis]


# ---------------------------------------------------------------- readers

def _read_motor_fault(it: Item, duration_s: float) -> MotorFault:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a motor fault {{motor, kind, ...}}, got {describe(it.value)}")
    sec = it.section(MOTOR_FAULT.keys)
    values = MOTOR_FAULT.read_values(sec, omit=("value", "start_s", "end_s"))
    start_s, end_s = read_window(sec, duration_s)
    value = read_fault_value(sec, values["kind"], stuck_ge=0, outage="the motor's thrust is 0")
    spec = sec.build(FaultSpec, actuator="thrust", kind=values["kind"], start_s=start_s, end_s=end_s, value=value)
    return MotorFault(values["motor"], spec)


def _read_force(it: Item, duration_s: float) -> ForceDisturbance:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a force disturbance {{axis, force_n, start_s, end_s}}, got {describe(it.value)}")
    sec = it.section(FORCE.keys)
    values = FORCE.read_values(sec, omit=("start_s", "end_s"))
    start_s, end_s = read_window(sec, duration_s, 0.0)
    return sec.build(ForceDisturbance, start_s=start_s, end_s=end_s,
                     force_n=force_vector(values["axis"], values["force_n"]))


def _read_battery(sim: Section) -> BatteryDrain | None:
    sec = BATTERY.section(sim, "battery")
    if sec is None:
        return None
    start_s = BATTERY.field("start_s").read(sec, BatteryDrain.start_s)
    end_s = BATTERY.field("end_s").read(sec, start_s)  # absent: a step at start_s
    if end_s < start_s:
        sec.fail_key("end_s", f"expected end_s >= start_s = {start_s:g}, got {end_s:g}")
    return BATTERY.read(sec, defaults={"start_s": start_s, "end_s": end_s})


def _read_quad_sim(root: Section) -> QuadSimSpec | None:
    sim = root.section("sim", QUAD_SIM_KEYS)
    if sim is None:
        return None
    start = SIM_START.read_or_default(sim, "start")
    run = SIM.read_values(sim)
    duration_s, dt_s = run["duration_s"], run["dt_s"]
    if abs(dt_s * 1000.0 - round(dt_s * 1000.0)) > 1e-9:
        sim.fail_key("dt_s", f"expected a whole number of milliseconds, got {dt_s:g}")
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_motor_fault(f, duration_s) for f in faults_it.items())
    dist_it = sim.optional("disturbances")
    dist = () if dist_it is None else tuple(_read_force(d, duration_s) for d in dist_it.items())
    payload = read_payload(sim, duration_s)
    noise = None if (n := NOISE.section(sim, "noise")) is None else NOISE.read(n)
    return QuadSimSpec(start=start, faults=faults, battery=_read_battery(sim), payload=payload, disturbances=dist,
                       noise=noise, **run)


def _load_airframe(root: Section, name: str) -> None:
    """The airframe must load: nothing half-valid runs (a missing one is reported at ``airframe``)."""
    try:
        load_airframe(name)
    except ConfigError as exc:
        if "not found" in str(exc):
            root.fail_key("airframe", str(exc))
        raise


def read_quad_mission(root: Section, source: str, base_dir: Path | None, kind: VehicleKind) -> Mission:
    """A quadrotor's mission (airframe, take-off, waypoints with altitude, landing, its sim world)."""
    for key in ("vessel", "path"):
        if root.has(key):
            root.fail_key(key, f"a quadrotor mission has no {key}; it names an airframe "
                               f"(a shipped airframe name or a path to an airframe file)")
    if root.has("altitude_m"):
        root.fail_key("altitude_m", "altitude_m belongs to a fixed-wing mission; a quadrotor's waypoints carry up_m")
    name = root.string("airframe")
    path = Path(name)
    is_path = path.suffix in (".yaml", ".yml")
    if is_path and not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    _load_airframe(root, str(path) if is_path else name)
    airframe = str(path.resolve()) if is_path else name
    frame = root.choice("frame", FRAMES, "local")
    home = read_home(root, frame)
    speed = root.number("speed_mps", gt=0, wire=wire_f32)
    reference = read_quad_guidance(root)
    law = read_quad_control(root, allow_schedule=True)
    schedule = read_quad_schedule(root)
    control = ControlParams(resynthesis=read_quad_resynthesis(root))  # a boat's law keys stay their defaults
    to = TAKEOFF.section(root, "takeoff")
    takeoff = None if to is None else TAKEOFF.read_values(to)["altitude_m"]
    waypoints = read_waypoint_list(root, frame, home, altitude=UP_M, what="a quadrotor waypoint")
    rtl = root.boolean("return_to_launch", False)
    land = root.boolean("land", False)
    if land and rtl:
        root.fail_key("land", "a mission ends with either return_to_launch or land (MAVLink allows no item "
                              "after NAV_RETURN_TO_LAUNCH)")
    sim = _read_quad_sim(root)
    return Mission(source=source, kind=kind, vessel=airframe, frame=frame, home=home, speed_mps=speed,
                   guidance=GuidanceParams(), control=control, waypoints=waypoints, sim=sim,
                   return_to_launch=rtl, airframe=airframe, takeoff_alt_m=takeoff, reference=reference,
                   quad_law=law, land=land, quad_schedule=schedule)


def read_quad_config(root: Section, source: str, base: Path | None, kind: VehicleKind) -> ServiceConfig:
    """A quadrotor's configuration (airframe, the quadrotor's guidance and control)."""
    for key in ("vessel", "path"):
        if root.has(key):
            root.fail_key(key, f"a quadrotor configuration has no {key}; it names an airframe")
    name = root.string("airframe")
    p = Path(name)
    if p.suffix in (".yaml", ".yml") and not p.is_absolute() and base is not None:
        name = str((base / p).resolve())
    _load_airframe(root, name)
    common = read_service(root, base, kind)
    return ServiceConfig(
        source=source, kind=kind, vessel="",
        guidance=GuidanceParams(), control=ControlParams(resynthesis=read_quad_resynthesis(root)),
        default_speed_mps=root.number("speed_mps", gt=0),
        airframe=name, reference=read_quad_guidance(root),
        quad_law=read_quad_control(root, allow_schedule=True), quad_schedule=read_quad_schedule(root),
        **common,
    )
