"""Mission and scenario YAML -> a typed, validated, frozen :class:`Mission`.

A load either returns a complete Mission or raises
:class:`uvpilot.errors.MissionError` naming the file, the 1-based line, the
dotted field and what was expected, e.g.
``missions/x.yaml:12: sim.current.speed_mps: expected a number >= 0, got 'fast'``.

Schema (degrees in YAML become radians in the dataclasses)::

    vehicle: usv                  # required; only usv today
    vessel: thesis-3.1            # required: a shipped vessel (uvpilot/vehicles/usv/vessels/), or a path
                                  #   (relative to the mission file) to a vessel file
    frame: local                  # local: waypoints [north_m, east_m] about home (default)
                                  # global: waypoints [lat_deg, lon_deg]
    home: {lat_deg: 31.3, lon_deg: 121.4, alt_m: 0}   # required for global; default 0, 0
    speed_mps: 1.5                # required, > 0: cruise speed
    path: hermite                 # hermite | straight (default hermite)
    guidance: {...}               # optional, see uvpilot.param_sections
    control: {...}                # optional, see uvpilot.param_sections
    waypoints:                    # required, at least one, each within 100 km of home:
      - [40, 24]                  #   [a, b], or a mapping with the frame's two keys and
      - {north_m: 30, east_m: 90, acceptance_radius_m: 3, speed_mps: 1.2}   # optional overrides
      - {north_m: 60, east_m: 90, loiter_s: 20}   # keep station 20 s once within the radius
    return_to_launch: false       # true: after the last waypoint, a leg back to the launch
                                  #   point (sim.start; where armed over MAVLink), then hold there
    sim:                          # optional: the simulated world
      start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}        # default all 0
      current: {speed_mps: 0.3, direction_deg: 30}   # flowing towards direction_deg; or
               # {kind: gauss_markov, speed_mps, direction_deg, mu0_per_s, sigma, min_mps, max_mps}
      waves: {gain: 1, omega0_rad_s: 0.8, zeta: 0.1, noise_std: 1, sway_n: 0.5, yaw_nm: 0.05}
      duration_s: 400             # required, > 0
      seed: 1                     # integer >= 0 (default 0)
      dt_s: 0.02                  # > 0 and <= 0.1 (default 0.02)
      faults: [{actuator: rudder, kind: bias, value: 0.2, start_s: 20, end_s: 100}]
      disturbances:               # body-axis accelerations on [start_s, end_s) (end_s default .inf)
        - {axis: sway, kind: constant, accel_mps2: -0.4, start_s: 60, end_s: 140}
        - {axis: sway, kind: sine, amplitude_mps2: 0.4, omega_rad_s: 0.1, start_s: 60}
        # axis surge | sway | yaw; yaw takes accel_rad_s2 / amplitude_rad_s2 instead
      payload:                    # only for a vessel with dynamics: lpv-178 (mass-dependent model):
        - {t_s: 0, mass_kg: 63.8} #   from t_s on, the vessel's total mass is mass_kg (> 0);
                                  #   t_s >= 0, before duration_s, strictly increasing

The vessel file's ``dynamics`` (``3dof`` or ``lpv-178``, see :mod:`uvpilot.config`) is
read with the mission and kept in ``SimSpec.dynamics``: the SITL integrates that
model. A vessel with ``lpv-178`` has no sway, so ``sim.disturbances`` on the sway
axis are refused for it.

An optional mapping written as ``key:`` with no value (null) counts as absent.

A quadrotor mission (``vehicle: quadrotor``) names an airframe instead of a vessel and
carries altitude::

    vehicle: quadrotor
    airframe: thesis-4.1          # required: a shipped airframe (uvpilot/vehicles/quadrotor/airframes/), or a path
    frame: local                  # local: [north_m, east_m, up_m]; global: [lat_deg, lon_deg, up_m]
    speed_mps: 0.8                # required, > 0: leg speed
    takeoff: {altitude_m: 2}      # optional: climb vertically where the vehicle is, then the route
    guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5}
    control: {law: quad-baseline} # quad-baseline | quad-fuzzy | quad-normal | quad-aftc | quad-lpv | quad-lqr
                                  # quad-lpv also takes lpv: {mass_kg: 1.6, effectiveness: 0.8}: the
                                  # scheduling delta, known and constant (default: airframe mass, 1.0)
    waypoints:                    # up_m >= 0 above home; loiter_s: hover there once within the radius
      - [10, 0, 2]
      - {north_m: 10, east_m: 10, up_m: 2, loiter_s: 3, acceptance_radius_m: 0.4, speed_mps: 0.5}
    return_to_launch: false       # true: back to the launch north/east at the last altitude, then hover
    land: false                   # true: at the end, descend vertically and land (motors idle once down)
    sim:
      start: {north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}   # hovering there, motors at hover PWM
      duration_s: 120             # required
      seed: 0
      dt_s: 0.01                  # control and physics period (default 0.01, whole milliseconds)
      faults: [{motor: rear, kind: loe, value: 0.3, start_s: 20, end_s: .inf}]  # kinds as uvpilot.models.faults
      battery: {start_v: 12.5, end_v: 11.7, start_s: 0, end_s: 60}   # effectiveness 100 % -> 80 %
      payload: [{t_s: 10, mass_kg: 1.6}]    # from t_s on the total mass is mass_kg (as for the boat)
      disturbances: [{axis: up, force_n: 1, start_s: 40, end_s: 50}]  # axis north | east | up
      noise: {variance: 0.0001, sample_s: 0.01, seed: 0}   # on every measured state

The ``up_m`` of a waypoint and the take-off altitude are float32 (the z of MISSION_ITEM_INT).

Wire resolution. A mission holds exactly what a MAVLink upload carries, so a
mission flown in-process and the same mission uploaded over MAVLink are
bit-identical. At load time:

- global waypoint and home latitudes/longitudes are rounded to 1e-7 deg,
  ``round(v * 1e7) / 1e7`` (MISSION_ITEM_INT x/y are int32 degE7; the receiver
  computes ``x / 1e7``, the same float);
- local waypoint north/east are rounded to 1e-4 m, ``round(v * 1e4) / 1e4``
  (MISSION_ITEM_INT x/y in MAV_FRAME_LOCAL_NED are metres * 1e4);
- speeds, acceptance radii and the home altitude are rounded to float32,
  ``float(np.float32(v))`` (float fields of the mission items).

Range checks are applied to the rounded values as well.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvpilot import geo
from uvpilot.models.vessel import VesselDynamics
from uvpilot.loading.catalogue import load_vessel, load_vessel_dynamics, resolve_vessel
from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError
from uvpilot.guidance.params import PATH_KINDS, GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.models.current import CurrentParams
from uvpilot.models.disturbance import DISTURBANCE_AXES, DISTURBANCE_KINDS, DisturbanceSpec
from uvpilot.models.faults import ACTUATOR_NAMES, FAULT_KINDS, FaultSpec
from uvpilot.guidance.quad_reference import QuadReferenceParams, QuadRoute
from uvpilot.models.quadrotor import MOTOR_NAMES, BatteryDrain, ForceDisturbance
from uvpilot.loading.catalogue import load_airframe
from uvpilot.models.signals import to_f32
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.models.vessel import VesselParams
from uvpilot.models.waves import WaveParams
from uvpilot.param_sections import (
    read_guidance, read_quad_control, read_quad_guidance, read_quad_schedule, read_vessel_control,
)
from uvpilot.yaml_source import MISSING, Item, Section, YamlMap, YamlSeq, describe

__all__ = [
    "FRAMES", "MAX_WAYPOINT_DISTANCE_M", "MISSION_KEYS",
    "Home", "Waypoint", "SimStart", "PayloadChange", "SimSpec", "Mission",
    "QuadSimStart", "MotorFault", "NoiseSpec", "QuadSimSpec", "QUAD_DISTURBANCE_AXES",
    "wire_deg", "wire_local_m", "read_usv_mission", "read_quad_mission",
]

FRAMES = ("local", "global")
#: waypoints farther than this from home are refused (the flat-earth map of geo is local)
MAX_WAYPOINT_DISTANCE_M = 100_000.0

_TOP_KEYS = ("vehicle", "vessel", "frame", "home", "speed_mps", "path",
             "guidance", "control", "waypoints", "return_to_launch", "sim")
_QUAD_TOP_KEYS = ("vehicle", "airframe", "frame", "home", "speed_mps", "takeoff",
                  "guidance", "control", "waypoints", "return_to_launch", "land", "sim")
_QUAD_SIM_KEYS = ("start", "duration_s", "seed", "dt_s", "faults", "battery", "payload", "disturbances", "noise")
_QUAD_FAULT_KEYS = ("motor", "kind", "value", "start_s", "end_s")
#: axes of a quadrotor force disturbance (NED north, east; up)
QUAD_DISTURBANCE_AXES = ("north", "east", "up")
_WAYPOINT_NAMES = {"local": ("north_m", "east_m"), "global": ("lat_deg", "lon_deg")}
_WAYPOINT_OPTIONS = ("acceptance_radius_m", "speed_mps", "loiter_s")
_SIM_KEYS = ("start", "current", "waves", "duration_s", "seed", "dt_s", "faults", "disturbances", "payload")
_PAYLOAD_KEYS = ("t_s", "mass_kg")
_CURRENT_CONSTANT_KEYS = ("kind", "speed_mps", "direction_deg")
_CURRENT_GM_KEYS = ("mu0_per_s", "sigma", "min_mps", "max_mps")
_WAVE_KEYS = ("gain", "omega0_rad_s", "zeta", "noise_std", "surge_n", "sway_n", "yaw_nm")
_FAULT_KEYS = ("actuator", "kind", "value", "start_s", "end_s")
_DISTURBANCE_KEYS = ("axis", "kind", "accel_mps2", "accel_rad_s2", "amplitude_mps2", "amplitude_rad_s2",
                     "omega_rad_s", "start_s", "end_s")


def _wire_f32(v: float) -> float:
    """A float32 MAVLink field; an overflow becomes inf quietly, for the range check to refuse."""
    with np.errstate(over="ignore"):
        return to_f32(v)


def wire_deg(v: float) -> float:
    """A latitude or longitude at MISSION_ITEM_INT resolution (int32 degE7)."""
    x = v * 1e7
    return round(x) / 1e7 if math.isfinite(x) else x


def wire_local_m(v: float) -> float:
    """A local NED coordinate at MISSION_ITEM_INT resolution (int32, metres * 1e4)."""
    x = v * 1e4
    # a huge value would overflow round(); leave it infinite so the range check refuses it
    return round(x) / 1e4 if math.isfinite(x) else x


@dataclass(frozen=True)
class Home:
    """The mission origin: WGS84 position (1e-7 deg resolution) and altitude (float32)."""

    lat_deg: float
    lon_deg: float
    alt_m: float = 0.0


@dataclass(frozen=True)
class Waypoint:
    """One waypoint; ``a, b`` are north_m, east_m (frame local) or lat_deg, lon_deg (global).

    ``acceptance_radius_m`` overrides the guidance switching distance at this
    waypoint; ``speed_mps`` overrides the cruise speed on the leg that ends
    here. ``line`` is where the waypoint is in the source file. ``loiter_s``
    (float32, >= 0) is how long the vessel keeps station here once within the
    acceptance radius (a MAV_CMD_NAV_LOITER_TIME when uploaded).
    """

    a: float
    b: float
    acceptance_radius_m: float | None = None
    speed_mps: float | None = None
    line: int = 0
    loiter_s: float = 0.0
    up_m: float | None = None  # a quadrotor's altitude above home (float32, >= 0); None for a USV


@dataclass(frozen=True)
class SimStart:
    """Initial vessel state of a simulation: position in NED about home, heading, surge speed."""

    north_m: float
    east_m: float
    heading_rad: float
    speed_mps: float = 0.0


@dataclass(frozen=True)
class PayloadChange:
    """From ``t_s`` on, the vessel's total mass is ``mass_kg`` (a payload loaded or dropped)."""

    t_s: float
    mass_kg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ValueError(f"t_s must be a finite number >= 0, got {self.t_s!r}")
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ValueError(f"mass_kg must be a finite number > 0, got {self.mass_kg!r}")


@dataclass(frozen=True)
class SimSpec:
    """The simulated world: start state, environment, faults, duration, seed, step and disturbances.

    ``dynamics`` is the vessel's model (from its file), ``payload`` the mass changes in
    time order (``dynamics.mass_dependent`` only).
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

    def __post_init__(self) -> None:
        if self.payload and not self.dynamics.mass_dependent:
            raise ValueError(f"a payload change needs a vessel whose dynamics depend on the mass (lpv-178); "
                             f"this vessel's dynamics are {self.dynamics.kind}")
        times = [c.t_s for c in self.payload]
        if any(b <= a for a, b in zip(times, times[1:])):
            raise ValueError(f"payload changes must be in strictly increasing t_s, got {times}")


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


@dataclass(frozen=True)
class Mission:
    """A loaded mission; see the module docstring for the YAML and its rounding.

    ``vessel`` is the vessel name as written, or the resolved absolute path of
    the vessel file when the mission gave a path (so it loads from anywhere).
    """

    source: str
    kind: VehicleKind
    vessel: str
    frame: str
    home: Home
    speed_mps: float
    guidance: GuidanceParams
    control: ControlParams
    waypoints: tuple[Waypoint, ...]
    sim: "SimSpec | QuadSimSpec | None"
    return_to_launch: bool = False
    airframe: str = ""
    takeoff_alt_m: float | None = None
    reference: QuadReferenceParams | None = None
    quad_law: str = ""
    land: bool = False
    quad_schedule: tuple[float, float] | None = None  # control.lpv (mass_kg, effectiveness) of quad-lpv
    kind_settings: Any = None  # what a kind's own schema adds (a fixed-wing's altitude and inner law)

    @property
    def vehicle(self) -> str:
        """The ``vehicle:`` name (the kind's)."""
        return self.kind.name

    def quad_route(self) -> QuadRoute:
        """A quadrotor's route: the take-off (when given), the waypoints with altitude, the return to launch.

        ``mission_seq`` is 0..N-1 over these points, as :meth:`route` numbers a USV's.
        """
        if self.reference is None:
            raise ValueError("quad_route() is for a quadrotor mission (one with a carrot reference)")
        wps = self.waypoints_ne()
        pts: list[list[float]] = []
        kinds: list[str] = []
        speeds: list[float] = []
        radii: list[float | None] = []
        hover: list[float] = []
        if self.takeoff_alt_m is not None:
            pts.append([math.nan, math.nan, self.takeoff_alt_m])
            kinds.append("takeoff")
            speeds.append(self.speed_mps)
            radii.append(None)
            hover.append(0.0)
        for w, (n, e) in zip(self.waypoints, wps):
            pts.append([float(n), float(e), float(w.up_m or 0.0)])
            kinds.append("waypoint")
            speeds.append(self.speed_mps if w.speed_mps is None else w.speed_mps)
            radii.append(w.acceptance_radius_m)
            hover.append(w.loiter_s)
        if self.return_to_launch:
            pts.append([*self.launch_ne(), math.nan])
            kinds.append("rtl")
            speeds.append(self.speed_mps)
            radii.append(None)
            hover.append(0.0)
        if self.land:
            pts.append([math.nan, math.nan, math.nan])
            kinds.append("land")
            speeds.append(self.speed_mps)
            radii.append(None)
            hover.append(0.0)
        return QuadRoute(np.array(pts), tuple(kinds), tuple(speeds), tuple(radii), tuple(range(len(pts))),
                         tuple(hover) if any(hover) else (), self.return_to_launch)

    def launch_ne(self) -> tuple[float, float]:
        """Where a return to launch goes in-process: the sim start (where it is armed), else home."""
        if self.sim is None:
            return (0.0, 0.0)
        return (self.sim.start.north_m, self.sim.start.east_m)

    def waypoints_ne(self) -> np.ndarray:
        """(N, 2) north/east of the waypoints in m, about ``home``."""
        a = np.array([w.a for w in self.waypoints], dtype=float)
        b = np.array([w.b for w in self.waypoints], dtype=float)
        if self.frame == "global":
            a, b = geo.ned_from_geodetic(a, b, self.home.lat_deg, self.home.lon_deg)
        return np.column_stack((a, b))

    def route(self) -> Route:
        """The route to fly: waypoints in local NED about home, leg speeds and radii.

        Leg i (ending at waypoint i) flies at the waypoint's ``speed_mps`` when
        given, else at the mission's; ``mission_seq`` is 0..N-1. With
        ``return_to_launch`` a last waypoint at :meth:`launch_ne` is added (seq N,
        mission speed, default radius) and the route holds there.
        """
        n = len(self.waypoints)
        wps = self.waypoints_ne()
        speeds = tuple(self.speed_mps if w.speed_mps is None else w.speed_mps for w in self.waypoints)
        radii = tuple(w.acceptance_radius_m for w in self.waypoints)
        loiters = tuple(w.loiter_s for w in self.waypoints)
        if self.return_to_launch:
            wps = np.vstack((wps, np.array(self.launch_ne()).reshape(1, 2)))
            speeds += (self.speed_mps,)
            radii += (None,)
            loiters += (0.0,)
            n += 1
        return Route(wps, speeds, radii, tuple(range(n)), loiters if any(loiters) else (), self.return_to_launch)


# ---------------------------------------------------------------- sections

def _read_home(root: Section, frame: str) -> Home:
    sec = root.section("home", ("lat_deg", "lon_deg", "alt_m"))
    if sec is None:
        if frame == "global":
            root.fail_key("frame", "frame: global needs home: {lat_deg: ..., lon_deg: ...}, "
                                   "the origin of the local NED frame")
        return Home(0.0, 0.0, 0.0)
    lat = sec.number("lat_deg", ge=-90, le=90, wire=wire_deg)
    lon = sec.number("lon_deg", ge=-180, le=180, wire=wire_deg)
    if frame == "global" and abs(lat) == 90.0:
        sec.fail_key("lat_deg", "a home at a pole has no north/east tangent plane; expected |lat_deg| < 90")
    alt = sec.number("alt_m", 0.0, wire=_wire_f32)
    return Home(lat, lon, alt)


def _coordinate(it: Item, name: str) -> float:
    if name == "lat_deg":
        return it.number(ge=-90, le=90, wire=wire_deg)
    if name == "lon_deg":
        return it.number(ge=-180, le=180, wire=wire_deg)
    return it.number(wire=wire_local_m)


def _read_waypoint(it: Item, frame: str, home: Home) -> Waypoint:
    names = _WAYPOINT_NAMES[frame]
    radius = speed = None
    loiter = 0.0
    if isinstance(it.value, YamlSeq):
        if len(it.value) != 2:
            it.fail(f"a USV waypoint takes 2 numbers [{', '.join(names)}], got {len(it.value)}")
        a, b = (_coordinate(Item(v, ln, f"{it.path}.{n}", it.source, it.error), n)
                for v, ln, n in zip(it.value, it.value.item_lines, names))
    elif isinstance(it.value, YamlMap):
        other = "global" if frame == "local" else "local"
        for key in _WAYPOINT_NAMES[other]:
            if key in it.value:
                line = it.value.key_lines[key]
                raise it.error(f"{key} belongs to frame: {other}; this mission's frame is {frame}, "
                               f"so waypoints take {', '.join(names)}",
                               file=it.source, line=line, field=f"{it.path}.{key}")
        sec = it.section(names + _WAYPOINT_OPTIONS)
        a, b = (_coordinate(sec.item(n), n) for n in names)
        radius = sec.number("acceptance_radius_m", None, gt=0, wire=_wire_f32)
        speed = sec.number("speed_mps", None, gt=0, wire=_wire_f32)
        loiter = sec.number("loiter_s", 0.0, ge=0, wire=_wire_f32)
    else:
        it.fail(f"expected a waypoint [{', '.join(names)}] or a mapping "
                f"{{{names[0]}: ..., {names[1]}: ...}}, got {describe(it.value)}")
    if frame == "global":
        n_m, e_m = geo.ned_from_geodetic(a, b, home.lat_deg, home.lon_deg)
    else:
        n_m, e_m = a, b
    dist_m = math.hypot(n_m, e_m)
    if dist_m > MAX_WAYPOINT_DISTANCE_M:
        it.fail(f"waypoint is {dist_m / 1000.0:.3f} km from home; expected within "
                f"{MAX_WAYPOINT_DISTANCE_M / 1000.0:g} km")
    return Waypoint(a, b, radius, speed, it.line, loiter)


def _read_waypoints(root: Section, frame: str, home: Home) -> tuple[Waypoint, ...]:
    it = root.item("waypoints")
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of waypoints, got {describe(it.value)}")
    if len(it.value) == 0:
        it.fail("expected at least one waypoint, got an empty list")
    return tuple(_read_waypoint(w, frame, home) for w in it.items())


def _read_current(sim: Section) -> CurrentParams:
    d = CurrentParams()
    it = sim.optional("current")
    if it is None:
        return d
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a mapping, got {describe(it.value)}")
    sec = it.section(_CURRENT_CONSTANT_KEYS + _CURRENT_GM_KEYS)
    kind = sec.choice("kind", ("constant", "gauss_markov"), d.kind)
    if kind == "constant":
        for key in _CURRENT_GM_KEYS:
            if sec.has(key):
                sec.fail_key(key, f"{key} only applies to kind: gauss_markov (this current is constant)")
    kw = dict(
        kind=kind,
        speed_mps=sec.number("speed_mps", d.speed_mps, ge=0),
        direction_rad=math.radians(sec.number("direction_deg", 0.0)),
    )
    if kind == "gauss_markov":
        kw.update(
            mu0_per_s=sec.number("mu0_per_s", d.mu0_per_s, ge=0),
            sigma=sec.number("sigma", d.sigma, ge=0),
            min_mps=sec.number("min_mps", d.min_mps, ge=0),
            max_mps=sec.number("max_mps", d.max_mps, ge=0, allow_inf=True),
        )
    return sec.build(CurrentParams, **kw)


def _read_waves(sim: Section) -> WaveParams | None:
    sec = sim.section("waves", _WAVE_KEYS)
    if sec is None:
        return None
    d = WaveParams()
    return sec.build(
        WaveParams,
        gain=sec.number("gain", d.gain),
        omega0_rad_s=sec.number("omega0_rad_s", d.omega0_rad_s, gt=0),
        zeta=sec.number("zeta", d.zeta, gt=0),
        noise_std=sec.number("noise_std", d.noise_std, ge=0),
        surge_n=sec.number("surge_n", d.surge_n),
        sway_n=sec.number("sway_n", d.sway_n),
        yaw_nm=sec.number("yaw_nm", d.yaw_nm),
    )


def _read_fault(it: Item, duration_s: float) -> FaultSpec:
    sec = it.section(_FAULT_KEYS)
    actuator = sec.choice("actuator", ACTUATOR_NAMES)
    kind = sec.choice("kind", FAULT_KINDS)
    start_s = sec.number("start_s", ge=0)
    if start_s >= duration_s:
        sec.fail_key("start_s", f"expected a start before the end of the run (sim.duration_s = "
                                f"{duration_s:g}), got {start_s:g}")
    end_s = sec.number("end_s", math.inf, ge=0, allow_inf=True)
    if not end_s > start_s:
        sec.fail_key("end_s", f"expected end_s > start_s = {start_s:g}, got {end_s:g}")
    value: float | None = None
    if kind == "loe":
        value = sec.number("value", ge=0, le=1)
    elif kind == "bias":
        value = sec.number("value")
    elif kind == "stuck":
        value = sec.number("value", None)
    elif sec.has("value"):
        sec.fail_key("value", "an outage fault takes no value (the actuator output is 0)")
    return sec.build(FaultSpec, actuator=actuator, kind=kind, start_s=start_s, end_s=end_s, value=value)


def _read_disturbance(it: Item, duration_s: float) -> DisturbanceSpec:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a disturbance mapping {{axis, kind, ...}}, got {describe(it.value)}")
    sec = it.section(_DISTURBANCE_KEYS)
    axis = sec.choice("axis", DISTURBANCE_AXES)
    kind = sec.choice("kind", DISTURBANCE_KINDS)
    unit = "rad_s2" if axis == "yaw" else "mps2"
    name = ("accel_" if kind == "constant" else "amplitude_") + unit
    for key in _DISTURBANCE_KEYS[2:6]:
        if key != name and sec.has(key):
            sec.fail_key(key, f"a {kind} {axis} disturbance takes {name}, not {key}")
    if kind == "constant" and sec.has("omega_rad_s"):
        sec.fail_key("omega_rad_s", "omega_rad_s only applies to kind: sine (this disturbance is constant)")
    amplitude = sec.number(name)
    omega = sec.number("omega_rad_s", gt=0) if kind == "sine" else 0.0
    start_s = sec.number("start_s", 0.0, ge=0)
    if start_s >= duration_s:
        sec.fail_key("start_s", f"expected a start before the end of the run (sim.duration_s = "
                                f"{duration_s:g}), got {start_s:g}")
    end_s = sec.number("end_s", math.inf, ge=0, allow_inf=True)
    if not end_s > start_s:
        sec.fail_key("end_s", f"expected end_s > start_s = {start_s:g}, got {end_s:g}")
    return sec.build(DisturbanceSpec, axis=axis, kind=kind, amplitude=amplitude, start_s=start_s, end_s=end_s,
                     omega_rad_s=omega)


def _read_payload(sim: Section, duration_s: float, dynamics: VesselDynamics,
                  quadrotor: bool = False) -> tuple[PayloadChange, ...]:
    it = sim.optional("payload")
    if it is None:
        return ()
    if not quadrotor and not dynamics.mass_dependent:
        sim.fail_key("payload", f"a payload change needs a vessel whose dynamics depend on the mass "
                                f"(dynamics: lpv-178); this mission's vessel has dynamics: {dynamics.kind}")
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of {{t_s, mass_kg}} changes, got {describe(it.value)}")
    out: list[PayloadChange] = []
    for ch in it.items():
        if not isinstance(ch.value, YamlMap):
            ch.fail(f"expected a payload change {{t_s: ..., mass_kg: ...}}, got {describe(ch.value)}")
        sec = ch.section(_PAYLOAD_KEYS)
        t_s = sec.number("t_s", ge=0)
        if t_s >= duration_s:
            sec.fail_key("t_s", f"expected a time before the end of the run (sim.duration_s = {duration_s:g}), "
                                f"got {t_s:g}")
        if out and t_s <= out[-1].t_s:
            sec.fail_key("t_s", f"expected payload changes in increasing time, after t_s = {out[-1].t_s:g}; "
                                f"got {t_s:g}")
        mass = sec.number("mass_kg", gt=0)
        out.append(sec.build(PayloadChange, t_s=t_s, mass_kg=mass))
    return tuple(out)


def _read_sim(root: Section, dynamics: VesselDynamics = VesselDynamics()) -> SimSpec | None:
    sim = root.section("sim", _SIM_KEYS)
    if sim is None:
        return None
    st = sim.section("start", ("north_m", "east_m", "heading_deg", "speed_mps"))
    start = SimStart(0.0, 0.0, 0.0, 0.0) if st is None else SimStart(
        north_m=st.number("north_m", 0.0),
        east_m=st.number("east_m", 0.0),
        heading_rad=math.radians(st.number("heading_deg", 0.0)),
        speed_mps=st.number("speed_mps", 0.0, ge=0),
    )
    current = _read_current(sim)
    waves = _read_waves(sim)
    duration_s = sim.number("duration_s", gt=0)
    seed = sim.integer("seed", 0, ge=0)
    dt_s = sim.number("dt_s", 0.02, gt=0, le=0.1)
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_fault(f, duration_s) for f in faults_it.items())
    dist_it = sim.optional("disturbances")
    disturbances = () if dist_it is None else tuple(_read_disturbance(d, duration_s) for d in dist_it.items())
    if dynamics.kind == "lpv-178" and dist_it is not None:
        for d_it, d in zip(dist_it.items(), disturbances):
            if d.axis == "sway":
                sec = d_it.section(_DISTURBANCE_KEYS)
                sec.fail_key("axis", "the vessel's dynamics lpv-178 (model (178)) have no sway; "
                                     "expected axis surge or yaw")
    payload = _read_payload(sim, duration_s, dynamics)
    return SimSpec(start=start, current=current, waves=waves, duration_s=duration_s,
                   seed=seed, faults=faults, dt_s=dt_s, disturbances=disturbances,
                   dynamics=dynamics, payload=payload)


def _read_vessel(root: Section, base_dir: Path | None) -> tuple[str, VesselParams, VesselDynamics]:
    name = root.string("vessel")
    try:
        path = resolve_vessel(name, base_dir)
    except LookupError as exc:
        root.fail_key("vessel", str(exc))
    # the vessel file must load too: nothing half-valid runs (its errors name that file)
    params = load_vessel(str(path))
    return (str(path) if path.stem != name else name), params, load_vessel_dynamics(str(path))


# ---------------------------------------------------------------- quadrotor

def _read_quad_waypoint(it: Item, frame: str, home: Home) -> Waypoint:
    names = _WAYPOINT_NAMES[frame] + ("up_m",)
    radius = speed = None
    loiter = 0.0
    if isinstance(it.value, YamlSeq):
        if len(it.value) != 3:
            it.fail(f"a quadrotor waypoint takes 3 numbers [{', '.join(names)}], got {len(it.value)}")
        items = [Item(v, ln, f"{it.path}.{n}", it.source, it.error)
                 for v, ln, n in zip(it.value, it.value.item_lines, names)]
        a, b = (_coordinate(i, n) for i, n in zip(items[:2], names))
        up = items[2].number(ge=0, wire=_wire_f32)
    elif isinstance(it.value, YamlMap):
        other = "global" if frame == "local" else "local"
        for key in _WAYPOINT_NAMES[other]:
            if key in it.value:
                raise it.error(f"{key} belongs to frame: {other}; this mission's frame is {frame}, "
                               f"so waypoints take {', '.join(names)}",
                               file=it.source, line=it.value.key_lines[key], field=f"{it.path}.{key}")
        sec = it.section(names + _WAYPOINT_OPTIONS)
        a, b = (_coordinate(sec.item(n), n) for n in names[:2])
        up = sec.number("up_m", ge=0, wire=_wire_f32)
        radius = sec.number("acceptance_radius_m", None, gt=0, wire=_wire_f32)
        speed = sec.number("speed_mps", None, gt=0, wire=_wire_f32)
        loiter = sec.number("loiter_s", 0.0, ge=0, wire=_wire_f32)
    else:
        it.fail(f"expected a waypoint [{', '.join(names)}] or a mapping "
                f"{{{names[0]}: ..., {names[1]}: ..., up_m: ...}}, got {describe(it.value)}")
    n_m, e_m = geo.ned_from_geodetic(a, b, home.lat_deg, home.lon_deg) if frame == "global" else (a, b)
    dist_m = math.hypot(n_m, e_m)
    if dist_m > MAX_WAYPOINT_DISTANCE_M:
        it.fail(f"waypoint is {dist_m / 1000.0:.3f} km from home; expected within "
                f"{MAX_WAYPOINT_DISTANCE_M / 1000.0:g} km")
    return Waypoint(a, b, radius, speed, it.line, loiter, up)


def _read_window(sec: Section, duration_s: float, start_default: Any = MISSING) -> tuple[float, float]:
    start_s = sec.number("start_s", start_default, ge=0) if start_default is not MISSING else sec.number(
        "start_s", ge=0)
    if start_s >= duration_s:
        sec.fail_key("start_s", f"expected a start before the end of the run (sim.duration_s = "
                                f"{duration_s:g}), got {start_s:g}")
    end_s = sec.number("end_s", math.inf, ge=0, allow_inf=True)
    if not end_s > start_s:
        sec.fail_key("end_s", f"expected end_s > start_s = {start_s:g}, got {end_s:g}")
    return start_s, end_s


def _read_motor_fault(it: Item, duration_s: float) -> MotorFault:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a motor fault {{motor, kind, ...}}, got {describe(it.value)}")
    sec = it.section(_QUAD_FAULT_KEYS)
    motor = sec.choice("motor", MOTOR_NAMES)
    kind = sec.choice("kind", FAULT_KINDS)
    start_s, end_s = _read_window(sec, duration_s)
    value: float | None = None
    if kind == "loe":
        value = sec.number("value", ge=0, le=1)
    elif kind == "bias":
        value = sec.number("value")
    elif kind == "stuck":
        value = sec.number("value", None, ge=0)
    elif sec.has("value"):
        sec.fail_key("value", "an outage fault takes no value (the motor's thrust is 0)")
    spec = sec.build(FaultSpec, actuator="thrust", kind=kind, start_s=start_s, end_s=end_s, value=value)
    return MotorFault(motor, spec)


def _read_quad_disturbance(it: Item, duration_s: float) -> ForceDisturbance:
    if not isinstance(it.value, YamlMap):
        it.fail(f"expected a force disturbance {{axis, force_n, start_s, end_s}}, got {describe(it.value)}")
    sec = it.section(("axis", "force_n", "start_s", "end_s"))
    axis = sec.choice("axis", QUAD_DISTURBANCE_AXES)
    force = sec.number("force_n")
    start_s, end_s = _read_window(sec, duration_s, 0.0)
    if not math.isfinite(end_s):
        end_s = math.inf
    # the model's earth frame is north-west-up: east is -y
    vec = {"north": (force, 0.0, 0.0), "east": (0.0, -force, 0.0), "up": (0.0, 0.0, force)}[axis]
    return sec.build(ForceDisturbance, start_s=start_s, end_s=end_s, force_n=vec)


def _read_battery(sim: Section, duration_s: float) -> BatteryDrain | None:
    sec = sim.section("battery", ("start_v", "end_v", "start_s", "end_s"))
    if sec is None:
        return None
    d = BatteryDrain()
    start_s = sec.number("start_s", 0.0, ge=0)
    end_s = sec.number("end_s", start_s, ge=0)
    if end_s < start_s:
        sec.fail_key("end_s", f"expected end_s >= start_s = {start_s:g}, got {end_s:g}")
    return sec.build(BatteryDrain, start_s=start_s, end_s=end_s,
                     start_v=sec.number("start_v", d.start_v, gt=0), end_v=sec.number("end_v", d.end_v, gt=0))


def _read_noise(sim: Section) -> NoiseSpec | None:
    sec = sim.section("noise", ("variance", "sample_s", "seed"))
    if sec is None:
        return None
    d = NoiseSpec()
    return sec.build(NoiseSpec, variance=sec.number("variance", d.variance, ge=0),
                     sample_s=sec.number("sample_s", d.sample_s, gt=0), seed=sec.integer("seed", None, ge=0))


def _read_quad_sim(root: Section) -> QuadSimSpec | None:
    sim = root.section("sim", _QUAD_SIM_KEYS)
    if sim is None:
        return None
    st = sim.section("start", ("north_m", "east_m", "up_m", "heading_deg"))
    start = QuadSimStart() if st is None else QuadSimStart(
        north_m=st.number("north_m", 0.0), east_m=st.number("east_m", 0.0), up_m=st.number("up_m", 0.0, ge=0),
        heading_rad=math.radians(st.number("heading_deg", 0.0)))
    duration_s = sim.number("duration_s", gt=0)
    seed = sim.integer("seed", 0, ge=0)
    dt_s = sim.number("dt_s", 0.01, gt=0, le=0.05)
    if abs(dt_s * 1000.0 - round(dt_s * 1000.0)) > 1e-9:
        sim.fail_key("dt_s", f"expected a whole number of milliseconds, got {dt_s:g}")
    faults_it = sim.optional("faults")
    faults = () if faults_it is None else tuple(_read_motor_fault(f, duration_s) for f in faults_it.items())
    dist_it = sim.optional("disturbances")
    dist = () if dist_it is None else tuple(_read_quad_disturbance(d, duration_s) for d in dist_it.items())
    payload = _read_payload(sim, duration_s, VesselDynamics(), quadrotor=True)
    return QuadSimSpec(start=start, duration_s=duration_s, seed=seed, dt_s=dt_s, faults=faults,
                       battery=_read_battery(sim, duration_s), payload=payload, disturbances=dist,
                       noise=_read_noise(sim))


def read_quad_mission(root: Section, source: str, base_dir: Path | None, kind: VehicleKind) -> Mission:
    for key in ("vessel", "path"):
        if root.has(key):
            root.fail_key(key, f"a quadrotor mission has no {key}; it names an airframe "
                               f"(a shipped airframe name or a path to an airframe file)")
    if root.has("altitude_m"):
        root.fail_key("altitude_m", "altitude_m belongs to a fixed-wing mission; a quadrotor's waypoints carry up_m")
    name = root.string("airframe")
    path = Path(name)
    if path.suffix in (".yaml", ".yml") and not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    try:
        load_airframe(str(path) if path.suffix in (".yaml", ".yml") else name)  # it must load: nothing half-valid
    except ConfigError as exc:
        if "not found" in str(exc):
            root.fail_key("airframe", str(exc))
        raise
    airframe = str(path.resolve()) if path.suffix in (".yaml", ".yml") else name
    frame = root.choice("frame", FRAMES, "local")
    home = _read_home(root, frame)
    speed = root.number("speed_mps", gt=0, wire=_wire_f32)
    reference = read_quad_guidance(root)
    law = read_quad_control(root, allow_schedule=True)
    schedule = read_quad_schedule(root)
    to = root.section("takeoff", ("altitude_m",))
    takeoff = None if to is None else to.number("altitude_m", gt=0, wire=_wire_f32)
    it = root.item("waypoints")
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of waypoints, got {describe(it.value)}")
    if len(it.value) == 0:
        it.fail("expected at least one waypoint, got an empty list")
    waypoints = tuple(_read_quad_waypoint(w, frame, home) for w in it.items())
    rtl = root.boolean("return_to_launch", False)
    land = root.boolean("land", False)
    if land and rtl:
        root.fail_key("land", "a mission ends with either return_to_launch or land (MAVLink allows no item "
                              "after NAV_RETURN_TO_LAUNCH)")
    sim = _read_quad_sim(root)
    return Mission(source=source, kind=kind, vessel=airframe, frame=frame, home=home, speed_mps=speed,
                   guidance=GuidanceParams(), control=ControlParams(), waypoints=waypoints, sim=sim,
                   return_to_launch=rtl, airframe=airframe, takeoff_alt_m=takeoff, reference=reference,
                   quad_law=law, land=land, quad_schedule=schedule)


# ---------------------------------------------------------------- entry points

#: the keys a mission mapping may hold, whatever its vehicle
MISSION_KEYS = tuple(dict.fromkeys(_TOP_KEYS + _QUAD_TOP_KEYS + ("altitude_m",)))  # altitude_m: a fixed-wing's


def read_usv_mission(root: Section, source: str, base_dir: Path | None, kind: VehicleKind) -> Mission:
    """A boat's mission (vessel, path, LOS guidance, its tracking controller, a sea world)."""
    for key in ("airframe", "takeoff", "land"):
        if root.has(key):
            root.fail_key(key, f"{key} belongs to a quadrotor mission (vehicle: quadrotor); this one is a usv")
    if root.has("altitude_m"):
        root.fail_key("altitude_m", "altitude_m belongs to a fixed-wing mission (vehicle: fixedwing); this one is a usv")
    vessel, vessel_params, dynamics = _read_vessel(root, base_dir)
    frame = root.choice("frame", FRAMES, "local")
    home = _read_home(root, frame)
    speed = root.number("speed_mps", gt=0, wire=_wire_f32)
    path_kind = root.choice("path", PATH_KINDS, "hermite")
    guidance = read_guidance(root, path_kind)
    control = read_vessel_control(root, vessel, vessel_params)
    waypoints = _read_waypoints(root, frame, home)
    rtl = root.boolean("return_to_launch", False)
    sim = _read_sim(root, dynamics)
    return Mission(source=source, kind=kind, vessel=vessel, frame=frame, home=home,
                   speed_mps=speed, guidance=guidance, control=control,
                   waypoints=waypoints, sim=sim, return_to_launch=rtl)
