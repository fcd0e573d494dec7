"""uvpilot Mission -> mission YAML that :func:`uvpilot.loading.missions.parse_mission` reads back equal.

Every field of the Mission is written explicitly (guidance and control in
full, not only what differs from the defaults), so the file says exactly what
flies and does not change meaning when a default changes. Floats are written
with ``repr`` (the shortest digits that read back to the same double); angles
held in radians are written in degrees chosen so that ``math.radians`` of the
written value gives back the same radians. A quadrotor mission (``vehicle:
quadrotor``) is written with its airframe, take-off, waypoints with ``up_m``,
hover times, landing or return to launch, outer-loop (``guidance``) settings, control
law (with ``control.lpv`` when scheduled) and its quadrotor ``sim`` world. Equal means equal except
``Mission.source`` and each ``Waypoint.line``, which say where the values were
read from.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from uvpilot.control.params import ControlParams
from uvpilot.guidance.params import GuidanceParams
from uvpilot.errors import MissionError
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.mission import QUAD_DISTURBANCE_AXES, Mission, MotorFault, QuadSimSpec, SimSpec, Waypoint
from uvpilot.models.current import CurrentParams
from uvpilot.models.disturbance import DisturbanceSpec
from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import ForceDisturbance
from uvpilot.param_sections import QUAD_GUIDANCE_KEYS

__all__ = ["dump_yaml", "write_yaml"]

_WAYPOINT_KEYS = {"local": ("north_m", "east_m"), "global": ("lat_deg", "lon_deg")}
_DEG_SEARCH_STEPS = 8  # ulps either side of degrees(x) searched for an exact radians() pre-image


def _num(v: float) -> str:
    x = float(v)
    if math.isnan(x):
        raise ValueError("a mission holds no NaN")
    if math.isinf(x):
        return ".inf" if x > 0 else "-.inf"
    return repr(x)


def _deg(rad: float) -> str:
    """Degrees whose math.radians() is exactly ``rad``: of those within a few ulps of
    degrees(rad), the one with the fewest digits (so radians(60) is written 60.0)."""
    d = math.degrees(rad)
    candidates = [d]
    up = down = d
    for _ in range(_DEG_SEARCH_STEPS):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        candidates += [up, down]
    exact = [c for c in candidates if math.radians(c) == rad]
    return _num(min(exact, key=lambda c: len(repr(c))) if exact else d)  # else: the nearest degrees value


def _str(s: str) -> str:
    return json.dumps(s)  # a JSON string is a valid double-quoted YAML scalar


def _flow(pairs: list[tuple[str, str]]) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in pairs) + "}"


def _guidance(g: GuidanceParams) -> list[str]:
    la = g.lookahead
    if la.time_varying:
        lookahead = _flow([("min_m", _num(la.min_m)), ("max_m", _num(la.max_m)), ("k_e1", _num(la.k_e1)),
                           ("k_e2", _num(la.k_e2))])
    else:
        lookahead = _flow([("delta_m", _num(la.delta_m))])
    sw = g.switching
    return [
        "guidance:",
        f"  law: {g.law}",
        f"  lookahead: {lookahead}",
        "  switching: " + _flow([("kind", sw.kind), ("switch_distance_m", _num(sw.switch_distance_m)),
                                 ("acceptance_radius_m", _num(sw.acceptance_radius_m))]),
        "  alos: " + _flow([("k_o", _num(g.alos.k_o)), ("kappa", _num(g.alos.kappa)),
                            ("beta_max_deg", _deg(g.alos.beta_max_rad)),
                            ("beta_min_deg", _deg(g.alos.beta_min_rad))]),
        "  ilos: " + _flow([("sigma", _num(g.ilos.sigma))]),
        f"  min_speed_mps: {_num(g.min_speed_mps)}",
    ]


def _control(c: ControlParams) -> list[str]:
    h, s = c.heading, c.speed
    return [
        "control:",
        f"  law: {c.law}",
        "  heading: " + _flow([("omega_n_rad_s", _num(h.omega_n_rad_s)), ("zeta", _num(h.zeta)),
                               ("integral_time_s", _num(h.integral_time_s)),
                               ("yaw_rate_filter_s", _num(h.yaw_rate_filter_s)),
                               ("max_yaw_rate_deg_s", _deg(h.max_yaw_rate_rad_s))]),
        "  speed: " + _flow([("bandwidth_rad_s", _num(s.bandwidth_rad_s)),
                             ("integral_time_s", _num(s.integral_time_s))]),
        "  sf: " + _flow([("design_speed_mps", _num(c.sf.design_speed_mps))]),
    ]


def _waypoint(wp: Waypoint, frame: str, up: str | None = None) -> str:
    """One waypoint line; ``up`` (the altitude, already formatted) for a quadrotor's third coordinate."""
    ka, kb = _WAYPOINT_KEYS[frame]
    if wp.acceptance_radius_m is None and wp.speed_mps is None and not wp.loiter_s:
        return f"  - [{_num(wp.a)}, {_num(wp.b)}{'' if up is None else ', ' + up}]"
    pairs = [(ka, _num(wp.a)), (kb, _num(wp.b))] + ([] if up is None else [("up_m", up)])
    if wp.acceptance_radius_m is not None:
        pairs.append(("acceptance_radius_m", _num(wp.acceptance_radius_m)))
    if wp.speed_mps is not None:
        pairs.append(("speed_mps", _num(wp.speed_mps)))
    if wp.loiter_s:
        pairs.append(("loiter_s", _num(wp.loiter_s)))
    return "  - " + _flow(pairs)


def _current(c: CurrentParams) -> str:
    pairs = [("kind", c.kind), ("speed_mps", _num(c.speed_mps)), ("direction_deg", _deg(c.direction_rad))]
    if c.kind == "gauss_markov":
        pairs += [("mu0_per_s", _num(c.mu0_per_s)), ("sigma", _num(c.sigma)), ("min_mps", _num(c.min_mps)),
                  ("max_mps", _num(c.max_mps))]
    return _flow(pairs)


def _fault(f: FaultSpec) -> str:
    pairs = [("actuator", f.actuator), ("kind", f.kind)]
    if f.value is not None:
        pairs.append(("value", _num(f.value)))
    pairs += [("start_s", _num(f.start_s)), ("end_s", _num(f.end_s))]
    return "    - " + _flow(pairs)


def _disturbance(d: DisturbanceSpec) -> str:
    unit = "rad_s2" if d.axis == "yaw" else "mps2"
    name = ("accel_" if d.kind == "constant" else "amplitude_") + unit
    pairs = [("axis", d.axis), ("kind", d.kind), (name, _num(d.amplitude))]
    if d.kind == "sine":
        pairs.append(("omega_rad_s", _num(d.omega_rad_s)))
    pairs += [("start_s", _num(d.start_s)), ("end_s", _num(d.end_s))]
    return "    - " + _flow(pairs)


def _sim(s: SimSpec) -> list[str]:
    st = s.start
    out = [
        "sim:",
        "  start: " + _flow([("north_m", _num(st.north_m)), ("east_m", _num(st.east_m)),
                             ("heading_deg", _deg(st.heading_rad)), ("speed_mps", _num(st.speed_mps))]),
        f"  current: {_current(s.current)}",
    ]
    if s.waves is not None:
        w = s.waves
        out.append("  waves: " + _flow([("gain", _num(w.gain)), ("omega0_rad_s", _num(w.omega0_rad_s)),
                                        ("zeta", _num(w.zeta)), ("noise_std", _num(w.noise_std)),
                                        ("surge_n", _num(w.surge_n)), ("sway_n", _num(w.sway_n)),
                                        ("yaw_nm", _num(w.yaw_nm))]))
    out += [f"  duration_s: {_num(s.duration_s)}", f"  seed: {int(s.seed)}", f"  dt_s: {_num(s.dt_s)}"]
    if s.faults:
        out.append("  faults:")
        out += [_fault(f) for f in s.faults]
    if s.disturbances:
        out.append("  disturbances:")
        out += [_disturbance(d) for d in s.disturbances]
    if s.payload:
        out.append("  payload:")
        out += ["    - " + _flow([("t_s", _num(p.t_s)), ("mass_kg", _num(p.mass_kg))]) for p in s.payload]
    return out


# ---------------------------------------------------------------- quadrotor

def _quad_guidance(r: QuadReferenceParams) -> str:
    return "guidance: " + _flow([(k, _num(getattr(r, k))) for k in QUAD_GUIDANCE_KEYS])


def _quad_control(law: str, schedule: tuple[float, float] | None) -> str:
    pairs = [("law", law)]
    if schedule is not None:
        pairs.append(("lpv", _flow([("mass_kg", _num(schedule[0])), ("effectiveness", _num(schedule[1]))])))
    return "control: " + _flow(pairs)


def _quad_waypoint(wp: Waypoint, frame: str) -> str:
    return _waypoint(wp, frame, _num(wp.up_m if wp.up_m is not None else 0.0))


def _motor_fault(f: MotorFault) -> str:
    pairs = [("motor", f.motor), ("kind", f.spec.kind)]
    if f.spec.value is not None:
        pairs.append(("value", _num(f.spec.value)))
    pairs += [("start_s", _num(f.spec.start_s)), ("end_s", _num(f.spec.end_s))]
    return "    - " + _flow(pairs)


def _force(d: ForceDisturbance) -> str:
    """One ``{axis, force_n, ...}`` item; the model's vector is (north, west, up), east = -west."""
    x, y, z = (float(v) for v in d.force_n)
    nonzero = [i for i, v in enumerate((x, y, z)) if v != 0.0]
    if len(nonzero) > 1:
        raise ValueError(f"a force disturbance acts on one axis in a mission; got {d.force_n!r}")
    axis = "north" if not nonzero else QUAD_DISTURBANCE_AXES[nonzero[0]]
    force = {"north": x, "east": -y, "up": z}[axis]
    return "    - " + _flow([("axis", axis), ("force_n", _num(force)), ("start_s", _num(d.start_s)),
                             ("end_s", _num(d.end_s))])


def _quad_sim(s: QuadSimSpec) -> list[str]:
    st = s.start
    out = [
        "sim:",
        "  start: " + _flow([("north_m", _num(st.north_m)), ("east_m", _num(st.east_m)), ("up_m", _num(st.up_m)),
                             ("heading_deg", _deg(st.heading_rad))]),
        f"  duration_s: {_num(s.duration_s)}", f"  seed: {int(s.seed)}", f"  dt_s: {_num(s.dt_s)}",
    ]
    if s.faults:
        out.append("  faults:")
        out += [_motor_fault(f) for f in s.faults]
    if s.battery is not None:
        b = s.battery
        out.append("  battery: " + _flow([("start_v", _num(b.start_v)), ("end_v", _num(b.end_v)),
                                          ("start_s", _num(b.start_s)), ("end_s", _num(b.end_s))]))
    if s.payload:
        out.append("  payload:")
        out += ["    - " + _flow([("t_s", _num(p.t_s)), ("mass_kg", _num(p.mass_kg))]) for p in s.payload]
    if s.disturbances:
        out.append("  disturbances:")
        out += [_force(d) for d in s.disturbances]
    if s.noise is not None:
        n = s.noise
        pairs = [("variance", _num(n.variance)), ("sample_s", _num(n.sample_s))]
        if n.seed is not None:
            pairs.append(("seed", str(int(n.seed))))
        out.append("  noise: " + _flow(pairs))
    return out


def _dump_quad(mission: Mission) -> list[str]:
    h = mission.home
    reference = mission.reference if mission.reference is not None else QuadReferenceParams()
    out = [
        "vehicle: quadrotor",
        f"airframe: {_str(mission.airframe)}",
        f"frame: {mission.frame}",
        "home: " + _flow([("lat_deg", _num(h.lat_deg)), ("lon_deg", _num(h.lon_deg)), ("alt_m", _num(h.alt_m))]),
        f"speed_mps: {_num(mission.speed_mps)}",
        *([f"takeoff: {{altitude_m: {_num(mission.takeoff_alt_m)}}}"] if mission.takeoff_alt_m is not None else []),
        _quad_guidance(reference),
        _quad_control(mission.quad_law, mission.quad_schedule),
        f"waypoints:                    # {', '.join(_WAYPOINT_KEYS[mission.frame])}, up_m",
        *(_quad_waypoint(wp, mission.frame) for wp in mission.waypoints),
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        *(["land: true"] if mission.land else []),
    ]
    if mission.sim is not None:
        if not isinstance(mission.sim, QuadSimSpec):
            raise MissionError("a quadrotor mission's sim must be a quadrotor world", file=mission.source,
                               field="sim")
        out += _quad_sim(mission.sim)
    return out


def dump_yaml(mission: Mission, *, comment: str | None = None) -> str:
    """The mission YAML of ``mission``; ``comment`` (may be several lines) goes on top as ``#`` lines."""
    out = [f"# {line}".rstrip() for line in comment.splitlines()] if comment else []
    own = getattr(mission.kind, "mission_yaml", None)  # a kind whose schema is in its own folder writes it
    if own is not None:
        return "\n".join(out + own(mission)) + "\n"
    if mission.kind.has_altitude:
        return "\n".join(out + _dump_quad(mission)) + "\n"
    h = mission.home
    out += [
        f"vehicle: {mission.vehicle}",
        f"vessel: {_str(mission.vessel)}",
        f"frame: {mission.frame}",
        "home: " + _flow([("lat_deg", _num(h.lat_deg)), ("lon_deg", _num(h.lon_deg)), ("alt_m", _num(h.alt_m))]),
        f"speed_mps: {_num(mission.speed_mps)}",
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        f"path: {mission.guidance.path}",
        *_guidance(mission.guidance),
        *_control(mission.control),
        f"waypoints:                    # {', '.join(_WAYPOINT_KEYS[mission.frame])}",
        *(_waypoint(wp, mission.frame) for wp in mission.waypoints),
    ]
    if mission.sim is not None:
        out += _sim(mission.sim)
    return "\n".join(out) + "\n"


def write_yaml(mission: Mission, path: str | Path, *, comment: str | None = None) -> None:
    """Write ``mission`` as uvpilot mission YAML."""
    Path(path).write_text(dump_yaml(mission, comment=comment), encoding="utf-8")
