"""Service configuration and vessel YAML -> typed, validated, frozen objects.

``load_config`` reads the daemon's configuration (e.g. ``config/usv-sitl.yaml``)::

    vehicle: usv                 # required; only usv today
    vessel: thesis-3.1           # required: config/vessels/<name>.yaml, or a path to a vessel file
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
    gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}         # required
    loop: {rate_hz: 50, lockstep: true}   # rate 1..1000 Hz (default 50), lockstep default false
    speed_mps: 1.5               # required: cruise speed when a mission has no DO_CHANGE_SPEED
    path: hermite                # hermite | straight (default hermite)
    guidance: {...}              # as in a mission (uvpilot.param_sections)
    control: {...}
    log: {dir: logs}             # optional; absent or null: no logs
    state: {dir: state}          # optional

Link URLs are pymavlink connection strings: ``udpin:``, ``udpout:``, ``udp:``,
``tcp:`` or ``tcpin:`` followed by ``host:port``, or a serial device path
(``/dev/ttyUSB0``, ``COM3``) with an optional ``,baud``. Relative log and state
directories are kept as written (the daemon resolves them from its working
directory, like the command-line overrides).

``load_vessel`` reads ``config/vessels/<name>.yaml``: inertia ``m11 m22 m33``,
damping ``d11 d22 d33``, optional ``length_m``, and

- ``steering: {kind: rudder, moment_per_rad_nm, limit_deg, rate_limit_deg_s, a_per_s, b_per_s}``
- ``steering: {kind: differential_thrust, arm_m, limit_n, rate_limit_n_s, a_per_s, b_per_s}``
- ``propulsion: {max_n, min_n, rate_limit_n_s, a_per_s, b_per_s}`` (``min_n <= 0 < max_n``)

Every problem raises :class:`uvpilot.errors.ConfigError` with file, line and field.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path

from uvpilot.control.params import ControlParams
from uvpilot.errors import ConfigError
from uvpilot.guidance.params import PATH_KINDS, GuidanceParams
from uvpilot.mavlink.autopilot import AUTOPILOT_KINDS, SETPOINT_KINDS
from uvpilot.models.vessel import ActuatorParams, PropulsionParams, SteeringParams, VesselParams
from uvpilot.param_sections import read_control, read_guidance, read_vehicle
from uvpilot.yaml_source import Section, load_yaml

__all__ = [
    "REPO_ROOT", "VESSEL_DIR", "LINK_SCHEMES",
    "LinkConfig", "AutopilotConfig", "ServiceConfig", "load_config", "parse_config",
    "available_vessels", "resolve_vessel", "load_vessel", "check_link_url",
]

#: the repository root: the parent of the ``uvpilot`` package
REPO_ROOT = Path(__file__).resolve().parent.parent
VESSEL_DIR = REPO_ROOT / "config" / "vessels"
LINK_SCHEMES = ("udpin", "udpout", "udp", "tcp", "tcpin")

_TOP_KEYS = ("vehicle", "vessel", "system_id", "component_id", "autopilot", "gcs", "loop",
             "speed_mps", "path", "guidance", "control", "log", "state")
_VESSEL_KEYS = ("name", "length_m", "m11", "m22", "m33", "d11", "d22", "d33", "steering", "propulsion")
_LAG_KEYS = ("a_per_s", "b_per_s")
_STEERING_KEYS = {
    "rudder": ("kind", "moment_per_rad_nm", "limit_deg", "rate_limit_deg_s") + _LAG_KEYS,
    "differential_thrust": ("kind", "arm_m", "limit_n", "rate_limit_n_s") + _LAG_KEYS,
}
_PROPULSION_KEYS = ("max_n", "min_n", "rate_limit_n_s") + _LAG_KEYS
_SERIAL_RE = re.compile(r"^(?:/[^\s,]+|COM[0-9]+)$", re.IGNORECASE)


# ---------------------------------------------------------------- vessels

def available_vessels() -> tuple[str, ...]:
    """Names of the vessel files in ``config/vessels``."""
    return tuple(sorted(p.stem for p in VESSEL_DIR.glob("*.yaml")))


def _looks_like_path(name_or_path: str) -> bool:
    return "/" in name_or_path or os.sep in name_or_path or name_or_path.endswith((".yaml", ".yml"))


def resolve_vessel(name_or_path: str, base_dir: Path | None = None) -> Path:
    """The vessel file for a name (``config/vessels/<name>.yaml``) or a path.

    A relative path is taken from ``base_dir`` (the directory of the file
    that names the vessel), else from the working directory.

    Raises
    ------
    LookupError
        No such file; the message lists the available vessel names.
    """
    if _looks_like_path(name_or_path):
        p = Path(name_or_path).expanduser()
        if not p.is_absolute() and base_dir is not None:
            p = base_dir / p
        if p.is_file():
            return p.resolve()
        raise LookupError(f"vessel file {name_or_path!r} not found (looked for {p})")
    p = VESSEL_DIR / f"{name_or_path}.yaml"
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


def _parse_vessel(text: str, source: str) -> VesselParams:
    root = Section.root(load_yaml(text, source, error=ConfigError), source=source,
                        error=ConfigError, allowed=_VESSEL_KEYS)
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


def load_vessel(name_or_path: str, source: str | None = None) -> VesselParams:
    """Read a vessel file by name (``config/vessels/<name>.yaml``) or path.

    Parameters
    ----------
    name_or_path:
        A vessel name or a path to a vessel YAML.
    source:
        The file that names the vessel, if any: relative paths are taken from
        its directory, and a missing vessel is reported against it.
    """
    base = Path(source).parent if source else None
    try:
        path = resolve_vessel(name_or_path, base)
    except LookupError as exc:
        raise ConfigError(str(exc), file=source, field="vessel") from None
    return _parse_vessel(path.read_text(encoding="utf-8"), str(path))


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
    """One MAVLink link: its pymavlink URL and how long without a HEARTBEAT means lost."""

    url: str
    heartbeat_timeout_s: float = 3.0


@dataclass(frozen=True)
class AutopilotConfig:
    """Which adapter drives the autopilot and how (see ``uvpilot.mavlink.autopilot``); the link is separate."""

    kind: str = "sitl"
    setpoint: str = "actuator"
    wp_speed_mps: float = 2.0
    rc_steering_channel: int = 1
    rc_throttle_channel: int = 3
    pwm_min: int = 1100
    pwm_trim: int = 1500
    pwm_max: int = 1900


@dataclass(frozen=True)
class ServiceConfig:
    """The daemon's configuration (see the module docstring for the YAML)."""

    source: str
    vehicle: str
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
    adapter: AutopilotConfig = AutopilotConfig()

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


def _read_link(root: Section, key: str, allowed: tuple[str, ...] = ("url", "heartbeat_timeout_s")) -> LinkConfig:
    sec = root.section(key, allowed, required=True)
    assert sec is not None
    url = sec.string("url")
    why = check_link_url(url)
    if why is not None:
        sec.fail_key("url", why)
    return LinkConfig(url=url, heartbeat_timeout_s=sec.number("heartbeat_timeout_s", 3.0, gt=0))


_AUTOPILOT_KEYS = ("url", "heartbeat_timeout_s", "kind", "setpoint", "wp_speed_mps", "rc")
_RC_KEYS = ("steering_channel", "throttle_channel", "pwm_min", "pwm_trim", "pwm_max")


def _read_autopilot(root: Section) -> AutopilotConfig:
    sec = root.section("autopilot", _AUTOPILOT_KEYS, required=True)
    assert sec is not None
    kind = sec.choice("kind", AUTOPILOT_KINDS, "sitl")
    allowed = SETPOINT_KINDS[kind]
    if sec.has("setpoint") and sec.value["setpoint"] not in allowed:
        sec.fail_key("setpoint", f"kind {kind} takes setpoint {' | '.join(allowed)}; "
                                 f"got {sec.value['setpoint']!r}")
    setpoint = sec.string("setpoint", allowed[0])
    for key in ("wp_speed_mps", "rc"):
        if sec.has(key) and kind != "ardupilot-rover":
            sec.fail_key(key, f"{key} applies to kind ardupilot-rover only, not {kind}")
    wp_speed = sec.number("wp_speed_mps", 2.0, gt=0)
    rc = sec.section("rc", _RC_KEYS)
    ch = {"steering_channel": 1, "throttle_channel": 3, "pwm_min": 1100, "pwm_trim": 1500, "pwm_max": 1900}
    if rc is not None:
        for key in ("steering_channel", "throttle_channel"):
            ch[key] = rc.integer(key, ch[key], ge=1, le=8)
        for key in ("pwm_min", "pwm_trim", "pwm_max"):
            ch[key] = rc.integer(key, ch[key], ge=800, le=2200)
        if ch["steering_channel"] == ch["throttle_channel"]:
            rc.fail_key("throttle_channel", "steering and throttle need different RC channels")
        if not ch["pwm_min"] < ch["pwm_trim"] < ch["pwm_max"]:
            rc.fail("expected pwm_min < pwm_trim < pwm_max")
    return AutopilotConfig(kind=kind, setpoint=setpoint,
                           wp_speed_mps=wp_speed, rc_steering_channel=ch["steering_channel"],
                           rc_throttle_channel=ch["throttle_channel"], pwm_min=ch["pwm_min"],
                           pwm_trim=ch["pwm_trim"], pwm_max=ch["pwm_max"])


def _read_dir(root: Section, key: str) -> str | None:
    sec = root.section(key, ("dir",))
    if sec is None or sec.optional("dir") is None:
        return None
    return sec.string("dir")


def parse_config(text: str, source: str) -> ServiceConfig:
    """Parse a service configuration from text (``source`` names it in errors)."""
    root = Section.root(load_yaml(text, source, error=ConfigError), source=source,
                        error=ConfigError, allowed=_TOP_KEYS)
    vehicle = read_vehicle(root)
    vessel_name = root.string("vessel")
    base = Path(source).parent if Path(source).is_file() else None
    try:
        vessel_path = resolve_vessel(vessel_name, base)
    except LookupError as exc:
        root.fail_key("vessel", str(exc))
    _parse_vessel(vessel_path.read_text(encoding="utf-8"), str(vessel_path))
    vessel = vessel_name if not _looks_like_path(vessel_name) else str(vessel_path)
    system_id = root.integer("system_id", 1, ge=1, le=255)
    component_id = root.integer("component_id", 1, ge=1, le=255)
    autopilot = _read_link(root, "autopilot", _AUTOPILOT_KEYS)
    adapter = _read_autopilot(root)
    gcs = _read_link(root, "gcs")
    loop = root.section("loop", ("rate_hz", "lockstep"))
    rate_hz = 50.0 if loop is None else loop.number("rate_hz", 50.0, ge=1, le=1000)
    lockstep = False if loop is None else loop.boolean("lockstep", False)
    if loop is not None and lockstep and adapter.kind != "sitl":
        loop.fail_key("lockstep", f"lockstep needs autopilot.kind sitl; {adapter.kind} runs on its own clock")
    if adapter.kind == "px4" and rate_hz <= 2.0:
        where = loop if loop is not None else root
        where.fail_key("rate_hz", "PX4 leaves OFFBOARD unless setpoints stream above 2 Hz; use rate_hz > 2")
    speed = root.number("speed_mps", gt=0)
    path_kind = root.choice("path", PATH_KINDS, "hermite")
    return ServiceConfig(
        source=source,
        vehicle=vehicle,
        vessel=vessel,
        system_id=system_id,
        component_id=component_id,
        autopilot=autopilot,
        gcs=gcs,
        rate_hz=rate_hz,
        lockstep=lockstep,
        guidance=read_guidance(root, path_kind),
        control=read_control(root),
        default_speed_mps=speed,
        log_dir=_read_dir(root, "log"),
        state_dir=_read_dir(root, "state"),
        adapter=adapter,
    )


def load_config(path: str | Path) -> ServiceConfig:
    """Read a service configuration file; raises ConfigError on any problem."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"cannot read the file: {exc.strerror or exc}", file=source) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"the file is not UTF-8 text ({exc.reason})", file=source) from None
    return parse_config(text, source)
