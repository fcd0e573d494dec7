"""The USV's own part of the mission and service-config schema: its vessel and its sea world.

A boat's mission names a ``vessel`` (a shipped vessel or a path), may choose the
``path`` kind, and its ``sim`` world holds ``start``, ``current``, ``waves``, actuator
``faults``, body-axis ``disturbances`` and (for a mass-dependent vessel) ``payload``
(the YAML is in :mod:`uvpilot.mission`). The shared parts (home, waypoints, payload,
the guidance and control sections, the service config's links, loop and failsafes) are
read by the readers of :mod:`uvpilot.mission`, :mod:`uvpilot.param_sections` and
:mod:`uvpilot.config`; each leaf mapping here is a :class:`uvpilot.schema_fields.Record`,
and a rule between its fields (the current's kind, the disturbance's key naming) is a
small function beside it. :class:`uvpilot.vehicles.usv.kind.UsvKind` calls
:func:`read_usv_mission` and :func:`read_usv_config`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from uvpilot.config import ServiceConfig, read_service
from uvpilot.loading.catalogue import load_vessel, load_vessel_and_dynamics, looks_like_path, resolve_vessel
from uvpilot.guidance.params import PATH_KINDS
from uvpilot.mission import (
    END_S, FAULT_VALUE, FRAMES, START_S, Mission, PayloadChange, read_fault_value, read_home, read_payload,
    read_waypoint_list, read_window, wire_f32,
)
from uvpilot.models.current import CurrentParams
from uvpilot.models.disturbance import DISTURBANCE_AXES, DISTURBANCE_KINDS, DisturbanceSpec
from uvpilot.models.faults import ACTUATOR_NAMES, FAULT_KINDS, FaultSpec
from uvpilot.models.vessel import VesselDynamics, VesselParams
from uvpilot.models.waves import WaveParams
from uvpilot.param_sections import read_guidance, read_vessel_control
from uvpilot.schema_fields import DEGREES, Field, Record
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.yaml_source import Item, Section, YamlMap, describe
from uvpilot.vehicles.engine import ENGINES as VEHICLE_ENGINES

__all__ = [
    "SimStart", "SimSpec", "SIM", "SIM_START", "CURRENT", "CURRENT_GAUSS_MARKOV_KEYS", "WAVES", "FAULT", "DISTURBANCE",
    "SIM_KEYS", "ENGINES", "RECORDS", "disturbance_key", "read_usv_mission", "read_usv_config",
]

SIM_KEYS = ("start", "current", "waves", "duration_s", "seed", "dt_s", "engine", "faults", "disturbances", "payload")
#: how a run is computed: compiled kernels (:mod:`uvpilot.kernels`) or the Python reference; the same trajectory
ENGINES = VEHICLE_ENGINES


@dataclass(frozen=True)
class SimStart:
    """Initial vessel state of a simulation: position in NED about home, heading, surge speed."""

    north_m: float
    east_m: float
    heading_rad: float
    speed_mps: float = 0.0


@dataclass(frozen=True)
class SimSpec:
    """The simulated world: start state, environment, faults, duration, seed, step and disturbances.

    ``dynamics`` is the vessel's model (from its file), ``payload`` the mass changes in
    time order (``dynamics.mass_dependent`` only). ``engine`` (one of :data:`ENGINES`) asks for the
    compiled plant and pipeline, which fall back to the reference (and say so) where they lack a part.
    """

    start: SimStart
    current: CurrentParams
    waves: WaveParams | None
    duration_s: float
    seed: int
    faults: tuple[FaultSpec, ...]
    dt_s: float = 0.02
    disturbances: tuple[DisturbanceSpec, ...] = ()
    dynamics: VesselDynamics = VesselDynamics()
    payload: tuple[PayloadChange, ...] = ()
    engine: str = "compiled"

    def __post_init__(self) -> None:
        if self.engine not in ENGINES:
            raise ValueError(f"engine must be one of {ENGINES}, got {self.engine!r}")
        if self.payload and not self.dynamics.mass_dependent:
            raise ValueError(f"a payload change needs a vessel whose dynamics depend on the mass (lpv-178); "
                             f"this vessel's dynamics are {self.dynamics.kind}")
        times = [c.t_s for c in self.payload]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"payload changes must be in strictly increasing t_s, got {times}")


# ---------------------------------------------------------------- declarations

SIM = Record("sim", None, (
    Field("duration_s", unit="s", gt=0, required=True, doc="length of the run"),
    Field("seed", type="integer", ge=0, default=0, doc="seed of every random process"),
    Field("dt_s", unit="s", gt=0, le=0.1, default=0.02, doc="control and physics period"),
    Field("engine", type="choice", choices=ENGINES, default="compiled",
          doc="compiled kernels, or the Python reference (the same trajectory)"),
), doc="the run's own keys (beside start, current, ...)")

SIM_START = Record("sim.start", SimStart, (
    Field("north_m", unit="m", default=0.0, doc="north of home"),
    Field("east_m", unit="m", default=0.0, doc="east of home"),
    Field("heading_deg", attr="heading_rad", unit="deg", convert=DEGREES, default=0.0, doc="heading from north"),
    Field("speed_mps", unit="m/s", ge=0, doc="surge speed"),
), doc="the vessel's state when the run starts")

CURRENT = Record("sim.current", CurrentParams, (
    Field("kind", type="choice", choices=("constant", "gauss_markov"), doc="constant, or Gauss-Markov about speed_mps"),
    Field("speed_mps", unit="m/s", ge=0, doc="mean speed"),
    Field("direction_deg", attr="direction_rad", unit="deg", convert=DEGREES, doc="flowing towards, from north"),
    Field("mu0_per_s", unit="1/s", ge=0, doc="Gauss-Markov mu0"),
    Field("sigma", unit="m/s/sqrt(s)", ge=0, doc="Gauss-Markov white-noise intensity"),
    Field("min_mps", unit="m/s", ge=0, doc="Gauss-Markov lower bound"),
    Field("max_mps", unit="m/s", ge=0, allow_inf=True, doc="Gauss-Markov upper bound"),
), doc="the ocean current")
#: the keys only a gauss_markov current takes
CURRENT_GAUSS_MARKOV_KEYS = ("mu0_per_s", "sigma", "min_mps", "max_mps")

WAVES = Record("sim.waves", WaveParams, (
    Field("gain", doc="gain of the wave filter"),
    Field("omega0_rad_s", unit="rad/s", gt=0, doc="peak frequency"),
    Field("zeta", gt=0, doc="damping of the wave filter"),
    Field("noise_std", ge=0, doc="standard deviation of the driving noise"),
    Field("surge_n", unit="N", doc="surge force per unit filter output"),
    Field("sway_n", unit="N", doc="sway force per unit filter output"),
    Field("yaw_nm", unit="N m", doc="yaw moment per unit filter output"),
), doc="first-order wave forces")

FAULT = Record("sim.faults[]", FaultSpec, (
    Field("actuator", type="choice", choices=ACTUATOR_NAMES, doc="the faulty actuator"),
    Field("kind", type="choice", choices=FAULT_KINDS, doc="fault model (11)"),
    FAULT_VALUE,
    START_S,
    END_S,
), doc="an actuator fault (11) on [start_s, end_s)")

#: the amplitude's key of each (kind, axis unit): accel_ for a constant, amplitude_ for a sine
_AMPLITUDE_KEYS = ("accel_mps2", "accel_rad_s2", "amplitude_mps2", "amplitude_rad_s2")
DISTURBANCE = Record("sim.disturbances[]", DisturbanceSpec, (
    Field("axis", type="choice", choices=DISTURBANCE_AXES, doc="body axis"),
    Field("kind", type="choice", choices=DISTURBANCE_KINDS, doc="constant a, or A sin(omega t)"),
    Field("accel_mps2", attr="amplitude", unit="m/s^2", doc="a constant surge or sway acceleration"),
    Field("accel_rad_s2", attr="amplitude", unit="rad/s^2", doc="a constant yaw acceleration"),
    Field("amplitude_mps2", attr="amplitude", unit="m/s^2", doc="a sine's surge or sway amplitude"),
    Field("amplitude_rad_s2", attr="amplitude", unit="rad/s^2", doc="a sine's yaw amplitude"),
    Field("omega_rad_s", unit="rad/s", gt=0, doc="a sine's frequency"),
    replace(START_S, default=0.0),
    END_S,
), doc="a body-axis acceleration on [start_s, end_s)")

RECORDS = (SIM, SIM_START, CURRENT, WAVES, FAULT, DISTURBANCE)


def disturbance_key(axis: str, kind: str) -> str:
    """The amplitude's key: ``accel_`` (constant) or ``amplitude_`` (sine), in rad/s^2 for yaw, else m/s^2."""
    return ("accel_" if kind == "constant" else "amplitude_") + ("rad_s2" if axis == "yaw" else "mps2")


# ---------------------------------------------------------------- readers

def _read_current(sim: Section) -> CurrentParams:
    sec = CURRENT.section(sim, "current")
    if sec is None:
        return CurrentParams()
    kind = CURRENT.field("kind").read(sec, CurrentParams.kind)
    if kind == "constant":
        for key in CURRENT_GAUSS_MARKOV_KEYS:
            if sec.has(key):
                sec.fail_key(key, f"{key} only applies to kind: gauss_markov (this current is constant)")
    return CURRENT.read(sec)


def _read_fault(it: Item, duration_s: float) -> FaultSpec:
    sec = it.section(FAULT.keys)
    values = FAULT.read_values(sec, omit=("value", "start_s", "end_s"))
    start_s, end_s = read_window(sec, duration_s)
    value = read_fault_value(sec, values["kind"], stuck_ge=None, outage="the actuator output is 0")
    return sec.build(FaultSpec, start_s=start_s, end_s=end_s, value=value, **values)


def _read_disturbance(it: Item, duration_s: float) -> DisturbanceSpec:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a disturbance mapping {{axis, kind, ...}}, got {describe(it.value)}")
    sec = it.section(DISTURBANCE.keys)
    axis = DISTURBANCE.field("axis").read(sec)
    kind = DISTURBANCE.field("kind").read(sec)
    name = disturbance_key(axis, kind)
    for key in _AMPLITUDE_KEYS:
        if key != name and sec.has(key):
            sec.fail_key(key, f"a {kind} {axis} disturbance takes {name}, not {key}")
    if kind == "constant" and sec.has("omega_rad_s"):
        sec.fail_key("omega_rad_s", "omega_rad_s only applies to kind: sine (this disturbance is constant)")
    amplitude = DISTURBANCE.field(name).read(sec)
    omega = DISTURBANCE.field("omega_rad_s").read(sec) if kind == "sine" else 0.0
    start_s, end_s = read_window(sec, duration_s, 0.0)
    return sec.build(DisturbanceSpec, axis=axis, kind=kind, amplitude=amplitude, start_s=start_s, end_s=end_s,
                     omega_rad_s=omega)


def _read_sim(root: Section, dynamics: VesselDynamics = VesselDynamics()) -> SimSpec | None:
    sim = root.section("sim", SIM_KEYS)
    if sim is None:
        return None
    start = SIM_START.read_or_default(sim, "start")
    current = _read_current(sim)
    waves = None if (w := WAVES.section(sim, "waves")) is None else WAVES.read(w)
    run = SIM.read_values(sim)
    duration_s = run["duration_s"]
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_fault(f, duration_s) for f in faults_it.items())
    dist_it = sim.optional("disturbances")
    disturbances = () if dist_it is None else tuple(_read_disturbance(d, duration_s) for d in dist_it.items())
    if dynamics.kind == "lpv-178" and dist_it is not None:
        for d_it, d in zip(dist_it.items(), disturbances):
            if d.axis == "sway":
                sec = d_it.section(DISTURBANCE.keys)
                sec.fail_key("axis", "the vessel's dynamics lpv-178 (model (178)) have no sway; "
                                     "expected axis surge or yaw")
    if sim.optional("payload") is not None and not dynamics.mass_dependent:
        sim.fail_key("payload", f"a payload change needs a vessel whose dynamics depend on the mass "
                                f"(dynamics: lpv-178); this mission's vessel has dynamics: {dynamics.kind}")
    payload = read_payload(sim, duration_s)
    return SimSpec(start=start, current=current, waves=waves, faults=faults, disturbances=disturbances,
                   dynamics=dynamics, payload=payload, **run)


def _read_vessel(root: Section, base_dir: Path | None) -> tuple[str, VesselParams, VesselDynamics]:
    name = root.string("vessel")
    try:
        path = resolve_vessel(name, base_dir)
    except LookupError as exc:
        root.fail_key("vessel", str(exc))
    # the vessel file must load too: nothing half-valid runs (its errors name that file)
    params, dynamics = load_vessel_and_dynamics(str(path))
    return (str(path) if path.stem != name else name), params, dynamics


def read_usv_mission(root: Section, source: str, base_dir: Path | None, kind: VehicleKind) -> Mission:
    """A boat's mission (vessel, path, LOS guidance, its tracking controller, a sea world)."""
    for key in ("airframe", "takeoff", "land"):
        if root.has(key):
            root.fail_key(key, f"{key} belongs to a quadrotor mission (vehicle: quadrotor); this one is a usv")
    if root.has("altitude_m"):
        root.fail_key("altitude_m", "altitude_m belongs to a fixed-wing mission (vehicle: fixedwing); this one is a usv")
    vessel, vessel_params, dynamics = _read_vessel(root, base_dir)
    frame = root.choice("frame", FRAMES, "local")
    home = read_home(root, frame)
    speed = root.number("speed_mps", gt=0, wire=wire_f32)
    path_kind = root.choice("path", PATH_KINDS, "hermite")
    guidance = read_guidance(root, path_kind)
    control = read_vessel_control(root, vessel, vessel_params)
    waypoints = read_waypoint_list(root, frame, home)
    rtl = root.boolean("return_to_launch", False)
    sim = _read_sim(root, dynamics)
    return Mission(source=source, kind=kind, vessel=vessel, frame=frame, home=home,
                   speed_mps=speed, guidance=guidance, control=control,
                   waypoints=waypoints, sim=sim, return_to_launch=rtl)


def read_usv_config(root: Section, source: str, base: Path | None, kind: VehicleKind) -> ServiceConfig:
    """A boat's configuration (vessel, path, the LOS guidance and its tracking controller)."""
    if root.has("airframe"):
        root.fail_key("airframe", "airframe belongs to vehicle: quadrotor; a usv names a vessel")
    vessel_name = root.string("vessel")
    try:
        vessel_path = resolve_vessel(vessel_name, base)
    except LookupError as exc:
        root.fail_key("vessel", str(exc))
    vessel_params = load_vessel(str(vessel_path))
    vessel = vessel_name if not looks_like_path(vessel_name) else str(vessel_path)
    common = read_service(root, base, kind)
    speed = root.number("speed_mps", gt=0)
    path_kind = root.choice("path", PATH_KINDS, "hermite")
    control = read_vessel_control(root, vessel, vessel_params)
    return ServiceConfig(source=source, kind=kind, vessel=vessel, guidance=read_guidance(root, path_kind),
                         control=control, default_speed_mps=speed, **common)
