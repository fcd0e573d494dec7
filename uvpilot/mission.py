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

Where the schema lives. This module holds what every kind shares: the
:class:`Mission`, :class:`Home`, :class:`Waypoint` and :class:`PayloadChange`, the wire
rounding, and the readers of home, waypoints, payload, fault values and time windows.
Each kind reads its own part (its vessel or airframe, its sim world) in
``uvpilot/vehicles/<kind>/schema.py``, which its kind object calls. Every leaf mapping
is declared once as a :class:`uvpilot.schema_fields.Record`: its reader, its writer
(:mod:`uvpilot.mission_formats.yaml_writer`) and its description come from that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from uvpilot import geo
from uvpilot.control.params import ControlParams
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.quad_reference import QuadReferenceParams, QuadRoute
from uvpilot.guidance.route import Route
from uvpilot.models.signals import to_f32
from uvpilot.schema_fields import Field, Record
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.yaml_source import Item, Section, YamlMap, YamlSeq, describe

__all__ = [
    "FRAMES", "MAX_WAYPOINT_DISTANCE_M", "MISSION_KEYS",
    "Home", "Waypoint", "PayloadChange", "Mission",
    "wire_deg", "wire_local_m", "wire_f32",
    "HOME", "WAYPOINT_COORDINATES", "WAYPOINT_OPTIONS", "WAYPOINT", "waypoint_record", "PAYLOAD",
    "START_S", "END_S", "FAULT_VALUE", "RECORDS",
    "read_home", "read_waypoint_list", "read_waypoint", "read_payload", "read_window", "read_fault_value",
]

FRAMES = ("local", "global")
#: waypoints farther than this from home are refused (the flat-earth map of geo is local)
MAX_WAYPOINT_DISTANCE_M = 100_000.0

_TOP_KEYS = ("vehicle", "vessel", "frame", "home", "speed_mps", "path",
             "guidance", "control", "waypoints", "return_to_launch", "sim")
_QUAD_TOP_KEYS = ("vehicle", "airframe", "frame", "home", "speed_mps", "takeoff",
                  "guidance", "control", "waypoints", "return_to_launch", "land", "sim")
#: the keys a mission mapping may hold, whatever its vehicle
MISSION_KEYS = tuple(dict.fromkeys(_TOP_KEYS + _QUAD_TOP_KEYS + ("altitude_m",)))  # altitude_m: a fixed-wing's


def wire_f32(v: float) -> float:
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
class PayloadChange:
    """From ``t_s`` on, the vessel's total mass is ``mass_kg`` (a payload loaded or dropped)."""

    t_s: float
    mass_kg: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.t_s) and self.t_s >= 0):
            raise ValueError(f"t_s must be a finite number >= 0, got {self.t_s!r}")
        if not (math.isfinite(self.mass_kg) and self.mass_kg > 0):
            raise ValueError(f"mass_kg must be a finite number > 0, got {self.mass_kg!r}")


# ---------------------------------------------------------------- declarations

HOME = Record("home", Home, (
    Field("lat_deg", unit="deg", ge=-90, le=90, wire=wire_deg, doc="WGS84 latitude of the local NED origin"),
    Field("lon_deg", unit="deg", ge=-180, le=180, wire=wire_deg, doc="WGS84 longitude of the origin"),
    Field("alt_m", unit="m", wire=wire_f32, doc="altitude of the origin (float32)"),
), doc="the mission origin")

#: a waypoint's two coordinates, by frame (``a``, ``b`` of :class:`Waypoint`)
WAYPOINT_COORDINATES = {
    "local": (Field("north_m", attr="a", unit="m", wire=wire_local_m, doc="north of home (1e-4 m)"),
              Field("east_m", attr="b", unit="m", wire=wire_local_m, doc="east of home (1e-4 m)")),
    "global": (Field("lat_deg", attr="a", unit="deg", ge=-90, le=90, wire=wire_deg, doc="latitude (1e-7 deg)"),
               Field("lon_deg", attr="b", unit="deg", ge=-180, le=180, wire=wire_deg, doc="longitude (1e-7 deg)")),
}
#: what a waypoint written as a mapping may add to its coordinates
WAYPOINT_OPTIONS = (
    Field("acceptance_radius_m", unit="m", gt=0, wire=wire_f32, optional=True,
          doc="switching distance at this waypoint (absent: the guidance's)"),
    Field("speed_mps", unit="m/s", gt=0, wire=wire_f32, optional=True,
          doc="speed on the leg that ends here (absent: the mission's)"),
    Field("loiter_s", unit="s", ge=0, wire=wire_f32, doc="station keeping here once within the radius"),
)


def waypoint_record(frame: str, altitude: Field | None = None) -> Record:
    """A waypoint mapping of ``frame`` (with ``altitude``, a third coordinate, for a vehicle that flies).

    The writer leaves out the options at their defaults; with none left, the waypoint is
    written as the list of its coordinates.
    """
    coords = WAYPOINT_COORDINATES[frame] + (() if altitude is None else (altitude,))
    return Record(f"waypoints[] ({frame})", Waypoint, coords + WAYPOINT_OPTIONS, sparse=True)


#: a USV's waypoint mapping, by frame
WAYPOINT = {frame: waypoint_record(frame) for frame in FRAMES}

PAYLOAD = Record("sim.payload[]", PayloadChange, (
    Field("t_s", unit="s", ge=0, doc="from this time on (before sim.duration_s, strictly increasing)"),
    Field("mass_kg", unit="kg", gt=0, doc="the total mass"),
), doc="a total-mass change")

#: the window [start_s, end_s) of a fault or disturbance (start before sim.duration_s, end after start)
START_S = Field("start_s", unit="s", ge=0, doc="start of the window (before sim.duration_s)")
END_S = Field("end_s", unit="s", ge=0, allow_inf=True, doc="end of the window (after start_s; .inf: never)")
#: a fault's value: its bounds depend on the fault's kind (read_fault_value)
FAULT_VALUE = Field("value", optional=True, doc="loe: lost fraction in [0, 1]; bias: offset; stuck: position")

#: the records declared here (the kinds add theirs in uvpilot/vehicles/<kind>/schema.py)
RECORDS = (HOME, *WAYPOINT.values(), PAYLOAD)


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
    sim: Any  # the kind's simulated world (uvpilot/vehicles/<kind>/schema.py), or None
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

    def moved(self, north_m: float, east_m: float, *, seed: int | None = None) -> "Mission":
        """This mission ``north_m`` north and ``east_m`` east of where it is, about the same home.

        Its waypoints (at the wire's 1e-4 m, as a file's are read) and its sim start move by the
        offset, so a return to launch goes to the moved start; ``seed`` (when given) replaces the
        sim's seed. What a mission file with the moved numbers reads to.

        Raises
        ------
        ValueError
            The mission is not in frame local, or a moved waypoint would lie beyond
            :data:`MAX_WAYPOINT_DISTANCE_M` of home.
        """
        if self.frame != "local":
            raise ValueError(f"only a mission in frame local can be moved (its waypoints are north/east of home); "
                             f"this one is in frame {self.frame}")
        wps = tuple(replace(w, a=wire_local_m(w.a + north_m), b=wire_local_m(w.b + east_m)) for w in self.waypoints)
        far = next((w for w in wps if math.hypot(w.a, w.b) > MAX_WAYPOINT_DISTANCE_M), None)
        if far is not None:
            raise ValueError(f"moved by ({north_m:g}, {east_m:g}) m, the waypoint ({far.a:g}, {far.b:g}) m lies "
                             f"beyond {MAX_WAYPOINT_DISTANCE_M / 1000.0:g} km of home")
        sim = self.sim
        if sim is not None:
            start = replace(sim.start, north_m=sim.start.north_m + north_m, east_m=sim.start.east_m + east_m)
            sim = replace(sim, start=start) if seed is None else replace(sim, start=start, seed=seed)
        return replace(self, waypoints=wps, sim=sim)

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



# ---------------------------------------------------------------- shared readers

def read_home(root: Section, frame: str) -> Home:
    """``home`` (required for frame global; absent: 0, 0, 0)."""
    sec = HOME.section(root, "home")
    if sec is None:
        if frame == "global":
            root.fail_key("frame", "frame: global needs home: {lat_deg: ..., lon_deg: ...}, "
                                   "the origin of the local NED frame")
        return Home(0.0, 0.0, 0.0)
    home = HOME.read(sec)
    if frame == "global" and abs(home.lat_deg) == 90.0:
        sec.fail_key("lat_deg", "a home at a pole has no north/east tangent plane; expected |lat_deg| < 90")
    return home


def read_waypoint(it: Item, frame: str, home: Home, *, altitude: Field | None = None,
                  what: str = "a USV waypoint") -> Waypoint:
    """One waypoint: ``[a, b]`` (``[a, b, up]`` with ``altitude``) or a mapping of the frame's keys and options.

    A key of the other frame is refused at its line; the waypoint must lie within
    :data:`MAX_WAYPOINT_DISTANCE_M` of home.
    """
    coords = WAYPOINT_COORDINATES[frame]
    fields = coords + (() if altitude is None else (altitude,))
    names = tuple(f.key for f in fields)
    values: dict[str, Any] = {}
    if isinstance(it.value, YamlSeq):
        if len(it.value) != len(fields):
            it.fail(f"{what} takes {len(fields)} numbers [{', '.join(names)}], got {len(it.value)}")
        for f, v, ln in zip(fields, it.value, it.value.item_lines):
            values[f.attr] = f.read_item(Item(v, ln, f"{it.path}.{f.key}", it.source, it.error))
    elif isinstance(it.value, YamlMap):
        other = "global" if frame == "local" else "local"
        for f in WAYPOINT_COORDINATES[other]:
            if f.key in it.value:
                raise it.error(f"{f.key} belongs to frame: {other}; this mission's frame is {frame}, "
                               f"so waypoints take {', '.join(names)}",
                               file=it.source, line=it.value.key_lines[f.key], field=f"{it.path}.{f.key}")
        record = waypoint_record(frame, altitude)
        values = record.read_values(it.section(record.keys))
    else:
        extra = "" if altitude is None else f", {altitude.key}: ..."
        it.fail(f"expected a waypoint [{', '.join(names)}] or a mapping "
                f"{{{names[0]}: ..., {names[1]}: ...{extra}}}, got {describe(it.value)}")
    a, b = values["a"], values["b"]
    n_m, e_m = geo.ned_from_geodetic(a, b, home.lat_deg, home.lon_deg) if frame == "global" else (a, b)
    dist_m = math.hypot(n_m, e_m)
    if dist_m > MAX_WAYPOINT_DISTANCE_M:
        it.fail(f"waypoint is {dist_m / 1000.0:.3f} km from home; expected within "
                f"{MAX_WAYPOINT_DISTANCE_M / 1000.0:g} km")
    return Waypoint(line=it.line, **values)


def read_waypoint_list(root: Section, frame: str, home: Home, **kw: Any) -> tuple[Waypoint, ...]:
    """``waypoints``: a non-empty list of :func:`read_waypoint` items."""
    it = root.item("waypoints")
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of waypoints, got {describe(it.value)}")
    if len(it.value) == 0:
        it.fail("expected at least one waypoint, got an empty list")
    return tuple(read_waypoint(w, frame, home, **kw) for w in it.items())


def read_window(sec: Section, duration_s: float, start_default: float | None = None) -> tuple[float, float]:
    """``start_s`` (required unless ``start_default``) before the run's end, and ``end_s`` after it."""
    start_s = START_S.read(sec, start_default if start_default is not None else START_S.default)
    if start_s >= duration_s:
        sec.fail_key("start_s", f"expected a start before the end of the run (sim.duration_s = "
                                f"{duration_s:g}), got {start_s:g}")
    end_s = END_S.read(sec, math.inf)
    if not end_s > start_s:
        sec.fail_key("end_s", f"expected end_s > start_s = {start_s:g}, got {end_s:g}")
    return start_s, end_s


def read_fault_value(sec: Section, kind: str, *, stuck_ge: float | None, outage: str) -> float | None:
    """A fault's ``value``: loe a fraction in [0, 1], bias any number, stuck optional, outage none."""
    if kind == "loe":
        return replace(FAULT_VALUE, ge=0, le=1, required=True).read(sec)
    if kind == "bias":
        return replace(FAULT_VALUE, required=True).read(sec)
    if kind == "stuck":
        return replace(FAULT_VALUE, ge=stuck_ge).read(sec, None)
    if sec.has("value"):
        sec.fail_key("value", f"an outage fault takes no value ({outage})")
    return None


def read_payload(sim: Section, duration_s: float) -> tuple[PayloadChange, ...]:
    """``sim.payload``: total-mass changes, each before the run's end, in strictly increasing time."""
    it = sim.optional("payload")
    if it is None:
        return ()
    if not isinstance(it.value, YamlSeq):
        it.fail(f"expected a list of {{t_s, mass_kg}} changes, got {describe(it.value)}")
    out: list[PayloadChange] = []
    for ch in it.items():
        if not isinstance(ch.value, YamlMap):
            ch.fail(f"expected a payload change {{t_s: ..., mass_kg: ...}}, got {describe(ch.value)}")
        sec = ch.section(PAYLOAD.keys)
        t_s = PAYLOAD.field("t_s").read(sec)
        if t_s >= duration_s:
            sec.fail_key("t_s", f"expected a time before the end of the run (sim.duration_s = {duration_s:g}), "
                                f"got {t_s:g}")
        if out and t_s <= out[-1].t_s:
            sec.fail_key("t_s", f"expected payload changes in increasing time, after t_s = {out[-1].t_s:g}; "
                                f"got {t_s:g}")
        out.append(PAYLOAD.read(sec))
    return tuple(out)
