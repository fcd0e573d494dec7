"""Service configuration and vessel YAML -> typed, validated, frozen objects.

``load_config`` reads the daemon's configuration (e.g. ``config/usv-sitl.yaml``)::

    vehicle: usv                 # required; only usv today
    vessel: thesis-3.1           # required: a shipped vessel (uvpilot/vehicles/usv/vessels/<name>.yaml), or a path
    system_id: 1                 # 1..255 (default 1): the daemon's id towards ground stations
    component_id: 1              # 1..255 (default 1)
    autopilot: {url: "udpin:127.0.0.1:14550", heartbeat_timeout_s: 3}   # required
    # autopilot.kind: sitl (default) | ardupilot-rover | ardupilot-copter | px4
    # autopilot.setpoint, per kind (first = default):
    #   sitl: actuator
    #   ardupilot-rover: velocity_yaw | velocity_yaw_rate | attitude_yaw_rate | rc_override
    #   ardupilot-copter, px4: velocity_yaw | position
    # ardupilot-rover only: wp_speed_mps (Rover's WP_SPEED, for attitude_yaw_rate, default 2),
    #   rc: {steering_channel: 1, throttle_channel: 3, pwm_min: 1100, pwm_trim: 1500, pwm_max: 1900}
    # not sitl: mode_timeout_s (1..600, default 30): how long the GUIDED / OFFBOARD / MANUAL request
    #   is repeated while the firmware answers FAILED or TEMPORARILY_REJECTED (or stays silent)
    gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}         # required
                                 # gcs.mode_encoding: ardupilot | px4 (default ardupilot): the
                                 # numbering of the HEARTBEAT's custom_mode (uvpilot.vehicles.modes);
                                 # set/do-set-mode requests are read in both
    loop: {rate_hz: 50, lockstep: true}   # rate 1..1000 Hz (default 50), lockstep default false
    speed_mps: 1.5               # required: cruise speed when a mission has no DO_CHANGE_SPEED
    path: hermite                # hermite | straight (default hermite)
    guidance: {...}              # as in a mission (uvpilot.param_sections)
    control: {...}
    log: {dir: logs}             # optional; absent or null: no logs
                                 # log.max_bytes (default 100000000, 65536..2**40): a log file (tlog, CSV,
                                 # text log) that would grow past this is rotated; log.keep (default 5,
                                 # 1..1000): rotated parts kept per file (NAME.1.tlog newest .. NAME.5.tlog)
    state: {dir: state}          # optional
    failsafe: {...}              # optional, see below
    formation: {...}             # optional: this vehicle's place in a fleet's formation, see below
    telemetry: {fault_rate_hz: 2}  # optional: NAMED_VALUE_FLOATs of the fault estimates per second, 0..50 (0: none)

``failsafe`` (every key optional; the defaults are :class:`FailsafeParams`'s)::

    failsafe:
      gcs_timeout_s: 5           # no ground-station HEARTBEAT for this long: gcs_lost
                                 # (default: gcs.heartbeat_timeout_s when written, else 5)
      autopilot_timeout_s: 3     # default: autopilot.heartbeat_timeout_s
      nav_stale_s: 0.5           # no navigation frame for this long: nav_stale
      clear_after_s: 2           # a cause clears after this long without its condition
      battery_low_fraction: 0.2  # battery_low below this, cleared at or above the next
      battery_clear_fraction: 0.25
      actuator_min_effectiveness: 0.1   # see uvpilot.fdd.steering_authority
      actuator_max_fault_fraction: 0.9
      actuator_persist_s: 1      # the actuator condition must hold this long: an estimator's transient is no fault
      actions: {gcs_lost: continue, autopilot_lost: stop-thrust, nav_stale: stop-thrust,
                geofence: hold, battery_low: return, actuator_fault: hold}   # a boat's defaults
      # a quadrotor's defaults: {gcs_lost: continue, autopilot_lost: land, nav_stale: land,
      #                          geofence: hold, battery_low: return, actuator_fault: land}
      fence:
        margin_m: 2              # breach when closer than this to leaving the fence
        clear_m: 1               # cleared only beyond margin_m + clear_m
        zones:                   # inclusion/exclusion polygons and circles
          - {type: inclusion, frame: global, polygon: [[31.300, 121.400], [31.302, 121.400], [31.302, 121.403]]}
          - {type: exclusion, frame: local, center: [40, 25], radius_m: 8}

Actions are ``continue``, ``return``, ``hold``, ``land`` (a quadrotor only: refused for a
boat) and ``stop-thrust`` (a quadrotor applies it on the ground only; in the air it
lands, see :func:`uvpilot.supervisor.failsafe.quadrotor_action`). An action not written
takes the vehicle's default (:func:`uvpilot.supervisor.failsafe.default_actions`). A zone's points are
``[lat_deg, lon_deg]`` in ``frame: global`` and ``[north_m, east_m]`` (about the
autopilot's origin) in ``frame: local``; an inclusion zone may name an inclusion
``group`` (an integer >= 0, as MAVLink's FENCE param2). The configured zones become
FENCE mission items (:attr:`ServiceConfig.fence_items`); a fence uploaded over MAVLink
replaces them while it is stored, and clearing it brings them back.

``formation`` (optional) makes the vehicle a member of a fleet file's formation
(:mod:`uvpilot.loading.formation_member` reads it)::

    formation:
      fleet: ../missions/fleet-usv-formation.yaml   # relative to this file: places, gains, timeout, lost action
      member: bravo              # this vehicle in the fleet; system_id must be the fleet's for it
      listen: "udpin:127.0.0.1:14601"               # optional: where the other members send to us
      peers: ["udpout:127.0.0.1:14600", "udpout:127.0.0.1:14602"]   # where we send our state
      frame_wait_s: 0.5          # lockstep: how long a step waits for its neighbours' state of the frame

Every navigation frame (and every 0.1 s) the vehicle sends its GLOBAL_POSITION_INT and
ATTITUDE, with its own system id, on each peer link, and it hears the others' on every
peer link and ``listen``. A follower flies its place in mode FOLLOW.

A quadrotor's configuration (``vehicle: quadrotor``) names ``airframe:
thesis-4.1`` (``uvpilot/vehicles/quadrotor/airframes/<name>.yaml``, or a path) instead of a vessel,
has no ``path``, and reads a quadrotor's ``guidance`` and ``control`` sections
(:func:`uvpilot.param_sections.read_quad_guidance`, ``read_quad_control``); its
``loop.rate_hz`` should be the SITL's step rate (100 Hz for ``dt_s: 0.01``).

Link URLs are pymavlink connection strings: ``udpin:``, ``udpout:``, ``udp:``,
``tcp:`` or ``tcpin:`` followed by ``host:port``, or a serial device path
(``/dev/ttyUSB0``, ``COM3``) with an optional ``,baud``. The host must be
written out; the examples bind 127.0.0.1, and any other address (``0.0.0.0``,
a radio's interface) is used only when the configuration names it. A relative log
or state directory is taken under the user's state directory,
``$XDG_STATE_HOME/uvpilot`` (else ``~/.local/state/uvpilot``), never the working
directory (:mod:`uvpilot.loading.dirs`); ``--log-dir`` on the command line is taken
from the working directory, as a command-line path is.

A link may add ``signing_key_file: PATH`` (relative to the configuration file's
directory): MAVLink 2 signing with the 32-byte key in that file, which must not
be accessible by group or others (``uvpilot.mavlink.signing.load_key``). The
key itself is never written in the YAML or given on the command line.

``load_vessel`` reads a shipped vessel (``uvpilot/vehicles/usv/vessels/<name>.yaml``, see
:mod:`uvpilot.shipped`) or a vessel file: inertia ``m11 m22 m33``,
damping ``d11 d22 d33``, optional ``length_m``, and

- ``steering: {kind: rudder, moment_per_rad_nm, limit_deg, rate_limit_deg_s, a_per_s, b_per_s}``
- ``steering: {kind: differential_thrust, arm_m, limit_n, rate_limit_n_s, a_per_s, b_per_s}``
- ``propulsion: {max_n, min_n, rate_limit_n_s, a_per_s, b_per_s}`` (``min_n <= 0 < max_n``)
- ``dynamics: 3dof | lpv-178`` (default ``3dof``): the model the SITL integrates for this vessel
  (``load_vessel_dynamics``): ``3dof`` is kinematics (1) with kinetics (3) from the coefficients
  above; ``lpv-178`` is the surge-steering LPV model (178)-(184), whose coefficients depend on
  the mass, with
- ``lpv: {params: thesis-table-4.3, mass_kg: 23.8}`` (``lpv-178`` only): the LPV parameter file
  (a shipped table, ``uvpilot/vehicles/usv/lpv/<name>.yaml``, or a path relative to the vessel
  file) and the mass at the start of a run (default the file's ``mass_min_kg``). The diagonal coefficients ``m11 m33 d11 d33``
  and the rudder moment above must be the LPV model's at that mass (to 0.1 %), so the
  controllers that read them see the vessel the SITL flies.

Every problem raises :class:`uvpilot.errors.ConfigError` with file, line and field.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import Any
from pathlib import Path

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.control.params import ControlParams
from uvpilot.formation.spec import FormationSpec, MemberPlace
from uvpilot.errors import ConfigError
from uvpilot.guidance.params import GuidanceParams
from uvpilot.mavlink.autopilot import AUTOPILOT_KINDS, MODE_TIMEOUT_S, SETPOINT_KINDS
from uvpilot.mavlink.fence_items import check_fence, circle_item, polygon_items
from uvpilot.mavlink.mission_item import MissionItem
from uvpilot.mavlink.signing import SigningKeyError, load_key
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.loading.dirs import resolve_state_dir
from uvpilot.supervisor.failsafe import Action, Cause, FailsafeParams
from uvpilot.supervisor.fault_telemetry import FaultTelemetryParams
from uvpilot.vehicles.kind import VehicleKind
from uvpilot.vehicles.modes import MODE_ENCODINGS
from uvpilot.schema_fields import Field, Record
from uvpilot.yaml_source import Item, Section

__all__ = [
    "LINK_SCHEMES", "LinkConfig", "AutopilotConfig", "ServiceConfig", "CONFIG_KEYS", "read_service",
    "ACTION_NAMES", "CAUSE_KEYS", "check_link_url", "MODE_ENCODINGS",
    "LINK", "AUTOPILOT", "RC", "LOOP", "FAILSAFE", "FENCE", "FORMATION", "TELEMETRY", "LOG", "RECORDS", "FormationConfig",
    "LogRotation",
]

LINK_SCHEMES = ("udpin", "udpout", "udp", "tcp", "tcpin")

CONFIG_KEYS = ("vehicle", "vessel", "system_id", "component_id", "autopilot", "gcs", "loop",
               "speed_mps", "path", "guidance", "control", "log", "state", "failsafe", "airframe", "formation",
               "telemetry")
_SERIAL_RE = re.compile(r"^(?:/[^\s,]+|COM[0-9]+)$", re.IGNORECASE)

#: YAML name of each failsafe action
ACTION_NAMES = {"continue": Action.CONTINUE, "return": Action.RETURN, "hold": Action.HOLD,
                "land": Action.LAND, "stop-thrust": Action.STOP_THRUST}
#: YAML key of each failsafe cause under ``failsafe.actions``
CAUSE_KEYS = {c.name.lower(): c for c in Cause}
FAILSAFE = Record("failsafe", FailsafeParams, (
    Field("gcs_timeout_s", unit="s", gt=0, doc="no ground-station HEARTBEAT for this long: gcs_lost"),
    Field("autopilot_timeout_s", unit="s", gt=0, doc="no autopilot HEARTBEAT for this long: autopilot_lost"),
    Field("nav_stale_s", unit="s", gt=0, doc="no navigation frame for this long: nav_stale"),
    Field("clear_after_s", unit="s", gt=0, doc="a cause clears after this long without its condition"),
    Field("battery_low_fraction", ge=0, le=1, doc="battery_low below this fraction"),
    Field("battery_clear_fraction", ge=0, le=1, doc="battery_low cleared at or above this fraction"),
    Field("actuator_min_effectiveness", ge=0, lt=1, doc="steering authority below this: actuator_fault"),
    Field("actuator_max_fault_fraction", gt=0, doc="estimated fault above this fraction: actuator_fault"),
    Field("actuator_persist_s", unit="s", ge=0, doc="actuator_fault only once its condition has held this long"),
), doc="failsafe thresholds (the actions and the fence are sections of their own)")
FENCE = Record("failsafe.fence", FailsafeParams, (
    Field("margin_m", attr="fence_margin_m", unit="m", ge=0, doc="breach when closer than this to leaving"),
    Field("clear_m", attr="fence_clear_m", unit="m", ge=0, doc="cleared only beyond margin_m + clear_m"),
), doc="the fence's margins (its zones are read by _read_zones)")
_FAILSAFE_KEYS = FAILSAFE.keys + ("actions", "fence")
_ZONE_KEYS = ("type", "frame", "polygon", "center", "radius_m", "group")


# ---------------------------------------------------------------- service config

def check_link_url(url: str) -> str | None:
    """Why ``url`` is not a MAVLink connection string we accept, or None when it is fine."""
    scheme, sep, rest = url.partition(":")
    if sep and scheme in LINK_SCHEMES:
        host, sep2, port = rest.rpartition(":")
        if not sep2 or not host or any(c.isspace() for c in host):
            return f"expected {scheme}:HOST:PORT, got {url!r}"
        if not (port.isdigit() and 1 <= int(port) <= 65535):
            return f"expected a port number 1..65535 after the host, got {port!r}"
        return None
    device, comma, baud = url.partition(",")
    if _SERIAL_RE.match(device):
        if comma and not (baud.isdigit() and int(baud) > 0):
            return f"expected a positive integer baud rate after the comma, got {baud!r}"
        return None
    return (f"expected a link URL starting with {', '.join(s + ':' for s in LINK_SCHEMES)} "
            f"or a serial device path with an optional ,baud (e.g. /dev/ttyUSB0,921600), got {url!r}")


@dataclass(frozen=True)
class LinkConfig:
    """One MAVLink link: its pymavlink URL, how long without a HEARTBEAT means lost,
    and the absolute path of its signing key file (None: unsigned)."""

    url: str
    heartbeat_timeout_s: float = 3.0
    signing_key_file: str | None = None


@dataclass(frozen=True)
class AutopilotConfig:
    """Which adapter drives the autopilot and how (see ``uvpilot.mavlink.autopilot``); the link is separate."""

    kind: str = "sitl"
    setpoint: str = "actuator"
    wp_speed_mps: float = 2.0
    mode_timeout_s: float = MODE_TIMEOUT_S
    rc_steering_channel: int = 1
    rc_throttle_channel: int = 3
    pwm_min: int = 1100
    pwm_trim: int = 1500
    pwm_max: int = 1900


@dataclass(frozen=True)
class FormationConfig:
    """This vehicle's part in a fleet's formation: who it is, whom it hears, and its links to them.

    ``system_ids`` maps each member's name to its system id (the fleet's); ``obstacles``
    are the fleet's (each with ``position_ne_m(t_s)`` and ``radius_m``); ``reference_speed_mps``
    is what the gain rule of :class:`uvpilot.formation.member.FormationMember` takes (the leader's
    mission speed, or a consensus formation's reference speed).
    """

    fleet: str
    member: str
    spec: FormationSpec
    system_ids: tuple[tuple[str, int], ...]
    reference_speed_mps: float
    obstacles: tuple[Any, ...] = ()
    listen: LinkConfig | None = None
    peers: tuple[LinkConfig, ...] = ()
    frame_wait_s: float = 0.5

    @property
    def follows(self) -> bool:
        """Whether this member has a place to keep (the leader of a leader-follower formation has none)."""
        return self.spec.place(self.member) is not None

    @property
    def own_place(self) -> MemberPlace:
        """This member's place (ValueError for a member without one: a leader-follower formation's leader)."""
        place = self.spec.place(self.member)
        if place is None:
            raise ValueError(f"{self.member} has no place in the formation (it leads)")
        return place

    def with_own_place(self, place: MemberPlace) -> "FormationConfig":
        """This configuration with the member at ``place`` (a follower's FORM_FWD_M / FORM_RIGHT_M).

        ValueError when it cannot be: not a leader-follower follower, a non-finite offset, or a place
        closer to the leader than the avoidance's d_min (the follower would keep station inside the
        distance at which it is pushed away)."""
        if self.spec.kind != "leader_follower":
            raise ValueError("a consensus member's place is every neighbour's too: change it in the fleet file")
        own = self.own_place
        if not (math.isfinite(place.forward_m) and math.isfinite(place.right_m)):
            raise ValueError(f"a place needs finite offsets, got {place.forward_m!r}, {place.right_m!r}")
        d_min = self.spec.avoidance.d_min_m
        if math.hypot(place.forward_m, place.right_m) < d_min:
            raise ValueError(f"the place ({place.forward_m:g}, {place.right_m:g}) m is closer to the leader than "
                             f"the avoidance's d_min {d_min:g} m")
        moved = replace(own, forward_m=place.forward_m, right_m=place.right_m)
        places = tuple(moved if p.name == self.member else p for p in self.spec.places)
        return replace(self, spec=replace(self.spec, places=places))


@dataclass(frozen=True)
class LogRotation:
    """Size-based rotation of each log file the daemon writes (uvpilot.service.log_rotation)."""

    max_bytes: int = 100_000_000
    keep: int = 5

    def __post_init__(self) -> None:
        if self.max_bytes < 1 or self.keep < 1:
            raise ValueError(f"expected max_bytes >= 1 and keep >= 1, got {self.max_bytes} and {self.keep}")


@dataclass(frozen=True)
class ServiceConfig:
    """The daemon's configuration (see the module docstring for the YAML)."""

    source: str
    kind: VehicleKind
    vessel: str
    system_id: int
    component_id: int
    autopilot: LinkConfig
    gcs: LinkConfig
    rate_hz: float
    lockstep: bool
    guidance: GuidanceParams
    control: ControlParams
    default_speed_mps: float
    log_dir: str | None
    state_dir: str | None
    failsafe: FailsafeParams = FailsafeParams()
    fence_items: tuple[MissionItem, ...] = ()
    mode_encoding: str = MODE_ENCODINGS[0]  # gcs.mode_encoding: how the HEARTBEAT numbers custom modes
    adapter: AutopilotConfig = AutopilotConfig()
    airframe: str = ""
    reference: QuadReferenceParams | None = None
    quad_law: str = ""
    quad_schedule: tuple[float, float] | None = None  # control.lpv: (mass_kg, effectiveness) for quad-lpv
    formation: FormationConfig | None = None
    kind_settings: Any = None  # what a kind's own schema adds (a fixed-wing's inner law)
    telemetry: FaultTelemetryParams = FaultTelemetryParams()
    log_rotation: LogRotation = LogRotation()  # log.max_bytes, log.keep
    engine: str = "compiled"  # loop.engine: compiled kernels where the kind has them, or the reference

    @property
    def vehicle(self) -> str:
        """The ``vehicle:`` name (the kind's)."""
        return self.kind.name

    def with_overrides(
        self,
        *,
        autopilot_url: str | None = None,
        gcs_url: str | None = None,
        log_dir: str | None = None,
    ) -> "ServiceConfig":
        """A copy with command-line overrides applied (None: keep); URLs are checked."""
        cfg = self
        for name, url in (("autopilot", autopilot_url), ("gcs", gcs_url)):
            if url is None:
                continue
            why = check_link_url(url)
            if why is not None:
                raise ConfigError(why, file="<command line>", field=f"{name}.url")
            cfg = replace(cfg, **{name: replace(getattr(cfg, name), url=url)})
        if log_dir is not None:
            if not log_dir.strip():
                raise ConfigError("expected a non-empty directory", file="<command line>", field="log.dir")
            cfg = replace(cfg, log_dir=log_dir)
        return cfg


LINK = Record("link", LinkConfig, (
    Field("url", type="string", required=True, doc="pymavlink connection string (check_link_url)"),
    Field("heartbeat_timeout_s", unit="s", gt=0, doc="no HEARTBEAT for this long: the link is lost"),
    Field("signing_key_file", type="string", optional=True, doc="MAVLink 2 signing key (absent: unsigned)"),
), doc="a MAVLink link")
AUTOPILOT = Record("autopilot", AutopilotConfig, (
    Field("kind", type="choice", choices=AUTOPILOT_KINDS, doc="the adapter (uvpilot.mavlink.autopilot)"),
    Field("setpoint", type="string", doc="what the adapter commands (SETPOINT_KINDS of its kind)"),
    Field("wp_speed_mps", unit="m/s", gt=0, doc="Rover's WP_SPEED (ardupilot-rover only)"),
    Field("mode_timeout_s", unit="s", ge=1, le=600,
          doc="how long a mode request is repeated while the firmware refuses it (not kind sitl)"),
), doc="the autopilot adapter")
RC = Record("autopilot.rc", AutopilotConfig, (
    Field("steering_channel", attr="rc_steering_channel", type="integer", ge=1, le=8, doc="RC steering channel"),
    Field("throttle_channel", attr="rc_throttle_channel", type="integer", ge=1, le=8, doc="RC throttle channel"),
    Field("pwm_min", type="integer", unit="us", ge=800, le=2200, doc="lowest PWM"),
    Field("pwm_trim", type="integer", unit="us", ge=800, le=2200, doc="centre PWM"),
    Field("pwm_max", type="integer", unit="us", ge=800, le=2200, doc="highest PWM"),
), doc="RC override channels (ardupilot-rover only)")
LOOP = Record("loop", None, (
    Field("rate_hz", unit="Hz", ge=1, le=1000, doc="control-loop rate (default: the kind's)"),
    Field("lockstep", type="boolean", default=False, doc="step with the SITL (autopilot.kind sitl only)"),
    Field("engine", type="choice", choices=("compiled", "reference"), default="compiled",
          doc="the GNC step on compiled kernels where the kind has them, or the Python reference"),
), doc="the control loop")
_AUTOPILOT_KEYS = LINK.keys + AUTOPILOT.keys + ("rc",)
FORMATION = Record("formation", None, (
    Field("fleet", type="string", required=True, doc="the fleet file (relative to this file) whose formation this is"),
    Field("member", type="string", required=True, doc="this vehicle's name in the fleet"),
    Field("listen", type="string", optional=True, doc="a link the other members send their state to"),
    Field("frame_wait_s", unit="s", gt=0, le=10, default=0.5,
          doc="lockstep: how long a step waits for its neighbours' state of its frame"),
    Field("signing_key_file", type="string", optional=True,
          doc="MAVLink 2 signing of every peer link with the formation's shared key (absent: unsigned)"),
), doc="a formation member (the peer links' list, peers, is read beside it)")
TELEMETRY = Record("telemetry", FaultTelemetryParams, (
    Field("fault_rate_hz", unit="Hz", ge=0, le=50,
          doc="NAMED_VALUE_FLOATs of the fault estimates per second (0: none)"),
), doc="what the vehicle tells its ground stations beyond the standard streams")
LOG = Record("log", LogRotation, (
    Field("max_bytes", type="integer", unit="B", ge=65536, le=2**40,
          doc="a log file that would grow past this is rotated (its parts NAME.1.tlog, NAME.2.tlog, ...)"),
    Field("keep", type="integer", ge=1, le=1000, doc="rotated parts kept per log file; older ones are deleted"),
), doc="the daemon's log files (tlogs, GNC CSV, text log); the directory, dir, is read beside it")

#: the records declared here
RECORDS = (LINK, AUTOPILOT, RC, LOOP, FAILSAFE, FENCE, FORMATION, TELEMETRY, LOG)


def read_key_file(sec: Section, base: Path) -> str | None:
    """``sec``'s ``signing_key_file`` (relative to ``base``) as an absolute path, checked; None when absent."""
    if sec.optional("signing_key_file") is None:
        return None
    p = Path(LINK.field("signing_key_file").read(sec)).expanduser()
    p = p if p.is_absolute() else base / p
    try:
        load_key(p)  # checked now so that a bad file is reported at its line; the daemon reads it again
    except SigningKeyError as exc:
        sec.fail_key("signing_key_file", str(exc))
    return str(p.resolve())


def _read_link(root: Section, key: str, base: Path, extra: tuple[str, ...] = ()) -> LinkConfig:
    sec = root.section(key, LINK.keys + extra, required=True)
    assert sec is not None
    url = LINK.field("url").read(sec)
    why = check_link_url(url)
    if why is not None:
        sec.fail_key("url", why)
    key_file = read_key_file(sec, base)
    return LinkConfig(url=url, signing_key_file=key_file, **LINK.read_values(sec, omit=("url", "signing_key_file")))


def _read_autopilot(root: Section) -> AutopilotConfig:
    sec = root.section("autopilot", _AUTOPILOT_KEYS, required=True)
    assert sec is not None
    kind = AUTOPILOT.field("kind").read(sec, AutopilotConfig.kind)
    allowed = SETPOINT_KINDS[kind]
    if sec.has("setpoint") and sec.value["setpoint"] not in allowed:
        sec.fail_key("setpoint", f"kind {kind} takes setpoint {' | '.join(allowed)}; "
                                 f"got {sec.value['setpoint']!r}")
    for key in ("wp_speed_mps", "rc"):
        if sec.has(key) and kind != "ardupilot-rover":
            sec.fail_key(key, f"{key} applies to kind ardupilot-rover only, not {kind}")
    if sec.has("mode_timeout_s") and kind == "sitl":
        sec.fail_key("mode_timeout_s", "mode_timeout_s applies to a firmware with modes, not kind sitl")
    values = AUTOPILOT.read_values(sec, defaults={"kind": kind, "setpoint": allowed[0]})
    rc = RC.section(sec, "rc")
    channels = RC.values_of(AutopilotConfig()) if rc is None else RC.read_values(rc)
    if rc is not None:
        if channels["rc_steering_channel"] == channels["rc_throttle_channel"]:
            rc.fail_key("throttle_channel", "steering and throttle need different RC channels")
        if not channels["pwm_min"] < channels["pwm_trim"] < channels["pwm_max"]:
            rc.fail("expected pwm_min < pwm_trim < pwm_max")
    return AutopilotConfig(**values, **channels)


def _read_dir(root: Section, key: str, beside: tuple[str, ...] = ()) -> str | None:
    """``log.dir`` or ``state.dir``: absolute, or under the user's state directory (uvpilot.loading.dirs)."""
    sec = root.section(key, ("dir",) + beside)
    if sec is None or sec.optional("dir") is None:
        return None
    return resolve_state_dir(sec.string("dir"))


def _read_point(it: Item, global_frame: bool) -> tuple[float, float]:
    values = list(it.items())
    if len(values) != 2:
        it.fail(f"expected a pair [{'lat_deg, lon_deg' if global_frame else 'north_m, east_m'}], "
                f"got {len(values)} values")
    if global_frame:
        return values[0].number(ge=-90, le=90), values[1].number(ge=-180, le=180)
    return values[0].number(), values[1].number()


def _read_zones(fence: Section) -> tuple[MissionItem, ...]:
    zones = fence.optional("zones")
    if zones is None:
        return ()
    items: list[MissionItem] = []
    for zit in zones.items():
        z = zit.section(_ZONE_KEYS)
        inclusion = z.choice("type", ("inclusion", "exclusion")) == "inclusion"
        frame_name = z.choice("frame", ("global", "local"))
        frame = mavlink2.MAV_FRAME_GLOBAL_INT if frame_name == "global" else mavlink2.MAV_FRAME_LOCAL_NED
        group = z.integer("group", 0, ge=0, le=255)
        if group and not inclusion:
            z.fail_key("group", "only an inclusion zone has a group")
        if z.has("polygon") == z.has("center"):
            z.fail("expected exactly one of 'polygon' (a list of points) or 'center' with 'radius_m'")
        if z.has("polygon"):
            if z.has("radius_m"):
                z.fail_key("radius_m", "a polygon has no radius")
            pts = [_read_point(p, frame_name == "global") for p in z.item("polygon").items()]
            if len(pts) < 3:
                z.fail_key("polygon", f"a fence polygon needs at least 3 points, got {len(pts)}")
            items += polygon_items(pts, inclusion=inclusion, frame=frame, first_seq=len(items), group=group)
        else:
            centre = _read_point(z.item("center"), frame_name == "global")
            radius = z.number("radius_m", gt=0)
            items.append(circle_item(centre, radius, inclusion=inclusion, frame=frame, seq=len(items), group=group))
    result, why = check_fence(items)
    if result != mavlink2.MAV_MISSION_ACCEPTED:
        fence.fail_key("zones", f"the zones do not make a valid fence: {why}")
    return tuple(items)


def _read_failsafe(root: Section, autopilot: LinkConfig, gcs: LinkConfig,
                   kind: VehicleKind) -> tuple[FailsafeParams, tuple[MissionItem, ...]]:
    gcs_sec = root.value.get("gcs")
    gcs_timeout = gcs.heartbeat_timeout_s if "heartbeat_timeout_s" in gcs_sec else FailsafeParams.gcs_timeout_s
    defaults = FailsafeParams(autopilot_timeout_s=autopilot.heartbeat_timeout_s, gcs_timeout_s=gcs_timeout,
                              actions=kind.failsafe_defaults, can_land=kind.can_land)
    sec = root.section("failsafe", _FAILSAFE_KEYS)
    if sec is None:
        return defaults, ()
    kw: dict[str, object] = FAILSAFE.read_values(sec, defaults={f.key: getattr(defaults, f.attr)
                                                                for f in FAILSAFE.fields})
    actions = dict(defaults.actions)
    act = sec.section("actions", tuple(CAUSE_KEYS))
    if act is not None:
        names = tuple(n for n, a in ACTION_NAMES.items() if kind.can_land or a != Action.LAND)
        for key, cause in CAUSE_KEYS.items():
            if act.has(key):
                if not kind.can_land and act.value.get(key) == "land":
                    act.fail_key(key, f"land is not an action of a {kind.name}: it cannot land "
                                      f"(use hold or stop-thrust)")
                actions[cause] = ACTION_NAMES[act.choice(key, names)]
    fence = sec.section("fence", FENCE.keys + ("zones",))
    items: tuple[MissionItem, ...] = ()
    if fence is not None:
        kw.update(FENCE.read_values(fence))
        items = _read_zones(fence)
    return sec.build(FailsafeParams, actions=actions, can_land=kind.can_land, **kw), items


def read_service(root: Section, base: Path | None, kind: VehicleKind) -> dict[str, Any]:
    """The sections every vehicle's configuration shares: ids, links, loop, logs, failsafes."""
    here = base if base is not None else Path.cwd()
    autopilot = _read_link(root, "autopilot", here,
                           tuple(k for k in _AUTOPILOT_KEYS if k not in ("url", "heartbeat_timeout_s")))
    adapter = _read_autopilot(root)
    gcs = _read_link(root, "gcs", here, ("mode_encoding",))
    gcs_sec = root.section("gcs", ("url", "heartbeat_timeout_s", "signing_key_file", "mode_encoding"),
                           required=True)
    assert gcs_sec is not None
    mode_encoding = gcs_sec.choice("mode_encoding", MODE_ENCODINGS, MODE_ENCODINGS[0])
    loop = LOOP.section(root, "loop")
    timing = {"rate_hz": kind.default_rate_hz, "lockstep": False, "engine": "compiled"}
    if loop is not None:
        timing = LOOP.read_values(loop, defaults={"rate_hz": kind.default_rate_hz})
    rate_hz, lockstep = timing["rate_hz"], timing["lockstep"]
    if loop is not None and lockstep and adapter.kind != "sitl":
        loop.fail_key("lockstep", f"lockstep needs autopilot.kind sitl; {adapter.kind} runs on its own clock")
    if adapter.kind == "px4" and rate_hz <= 2.0:
        where = loop if loop is not None else root
        where.fail_key("rate_hz", "PX4 leaves OFFBOARD unless setpoints stream above 2 Hz; use rate_hz > 2")
    failsafe, fence_items = _read_failsafe(root, autopilot, gcs, kind)
    telemetry = TELEMETRY.section(root, "telemetry")
    log = root.section("log", ("dir",) + LOG.keys)
    return dict(
        system_id=root.integer("system_id", 1, ge=1, le=255),
        component_id=root.integer("component_id", 1, ge=1, le=255),
        autopilot=autopilot, gcs=gcs, rate_hz=rate_hz, lockstep=lockstep, engine=timing["engine"],
        log_dir=_read_dir(root, "log", LOG.keys), state_dir=_read_dir(root, "state"),
        log_rotation=LogRotation() if log is None else LOG.read(log),
        failsafe=failsafe, fence_items=fence_items, mode_encoding=mode_encoding, adapter=adapter,
        telemetry=FaultTelemetryParams() if telemetry is None else TELEMETRY.read(telemetry),
    )
