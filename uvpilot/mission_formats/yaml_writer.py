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
from dataclasses import replace
from pathlib import Path

from uvpilot.control.params import ControlParams, ResynthesisParams
from uvpilot.errors import MissionError
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.quad_reference import QuadReferenceParams
from uvpilot.mission import HOME, PAYLOAD, WAYPOINT, WAYPOINT_COORDINATES, Mission, Waypoint
from uvpilot.param_sections import (
    ALOS, CONTROL_LAW, GUIDANCE_LAW, HEADING, ILOS, MIN_SPEED, QUAD_GUIDANCE, QUAD_SCHEDULE, RESYNTHESIS, SF, SPEED,
    SWITCHING, write_lookahead,
)
from uvpilot.schema_fields import Record, flow, format_number
from uvpilot.vehicles.quadrotor import schema as quad
from uvpilot.vehicles.usv import schema as usv

__all__ = ["dump_yaml", "write_yaml"]


def _str(s: str) -> str:
    return json.dumps(s)  # a JSON string is a valid double-quoted YAML scalar


def _guidance(g: GuidanceParams) -> list[str]:
    return [
        "guidance:",
        f"  law: {GUIDANCE_LAW.write(g.law)}",
        f"  lookahead: {write_lookahead(g.lookahead)}",
        f"  switching: {SWITCHING.flow(g.switching)}",
        f"  alos: {ALOS.flow(g.alos)}",
        f"  ilos: {ILOS.flow(g.ilos)}",
        f"  min_speed_mps: {MIN_SPEED.write(g.min_speed_mps)}",
    ]


def _control(c: ControlParams) -> list[str]:
    return [
        "control:",
        f"  law: {CONTROL_LAW.write(c.law)}",
        f"  heading: {HEADING.flow(c.heading)}",
        f"  speed: {SPEED.flow(c.speed)}",
        f"  sf: {SF.flow(c.sf)}",
        f"  resynthesis: {RESYNTHESIS.flow(c.resynthesis)}",
    ]


def _waypoint(wp: Waypoint, record: Record, positional: int) -> str:
    """One waypoint: ``[a, b(, up)]`` when it has no options, else the mapping with them."""
    pairs = record.pairs(wp)
    if len(pairs) == positional:
        return "  - [" + ", ".join(v for _, v in pairs) + "]"
    return "  - " + flow(pairs)


def _items(key: str, texts: list[str]) -> list[str]:
    """A block list of flow mappings under ``key`` (nothing when empty)."""
    return [f"  {key}:", *(f"    - {t}" for t in texts)] if texts else []


def _sim(s: usv.SimSpec) -> list[str]:
    gauss_markov = s.current.kind == "gauss_markov"
    return [
        "sim:",
        f"  start: {usv.SIM_START.flow(s.start)}",
        f"  current: {usv.CURRENT.flow(s.current, omit=() if gauss_markov else usv.CURRENT_GAUSS_MARKOV_KEYS)}",
        *([] if s.waves is None else [f"  waves: {usv.WAVES.flow(s.waves)}"]),
        *usv.SIM.lines(s, indent="  "),
        *_items("faults", [usv.FAULT.flow(f) for f in s.faults]),
        *_items("disturbances", [_disturbance(d) for d in s.disturbances]),
        *_items("payload", [PAYLOAD.flow(p) for p in s.payload]),
    ]


def _disturbance(d: usv.DisturbanceSpec) -> str:
    name = usv.disturbance_key(d.axis, d.kind)
    omit = [k for k in usv.DISTURBANCE.keys if k.startswith(("accel_", "amplitude_")) and k != name]
    if d.kind != "sine":
        omit.append("omega_rad_s")
    return usv.DISTURBANCE.flow(d, omit=omit)


# ---------------------------------------------------------------- quadrotor

def _quad_control(law: str, schedule: tuple[float, float] | None, resynthesis: ResynthesisParams) -> str:
    pairs = [("law", law)]
    if schedule is not None:
        pairs.append(("lpv", QUAD_SCHEDULE.flow(dict(zip(QUAD_SCHEDULE.keys, schedule)))))
    if resynthesis != ResynthesisParams():
        pairs.append(("resynthesis", RESYNTHESIS.flow(resynthesis)))
    return "control: " + flow(pairs)


def _motor_fault(f: quad.MotorFault) -> str:
    return quad.MOTOR_FAULT.flow({"motor": f.motor, "kind": f.spec.kind, "value": f.spec.value,
                                  "start_s": f.spec.start_s, "end_s": f.spec.end_s})


def _force(d: quad.ForceDisturbance) -> str:
    """One ``{axis, force_n, ...}`` item; the model's vector is (north, west, up), east = -west."""
    axis, force = quad.force_of(d)
    return quad.FORCE.flow({"axis": axis, "force_n": force, "start_s": d.start_s, "end_s": d.end_s})


def _quad_sim(s: quad.QuadSimSpec) -> list[str]:
    return [
        "sim:",
        f"  start: {quad.SIM_START.flow(s.start)}",
        *quad.SIM.lines(s, indent="  "),
        *_items("faults", [_motor_fault(f) for f in s.faults]),
        *([] if s.battery is None else [f"  battery: {quad.BATTERY.flow(s.battery)}"]),
        *_items("payload", [PAYLOAD.flow(p) for p in s.payload]),
        *_items("disturbances", [_force(d) for d in s.disturbances]),
        *([] if s.noise is None else [f"  noise: {quad.NOISE.flow(s.noise)}"]),
    ]


def _dump_quad(mission: Mission) -> list[str]:
    reference = mission.reference if mission.reference is not None else QuadReferenceParams()
    keys = [f.key for f in WAYPOINT_COORDINATES[mission.frame]]
    waypoint = quad.WAYPOINT[mission.frame]
    out = [
        "vehicle: quadrotor",
        f"airframe: {_str(mission.airframe)}",
        f"frame: {mission.frame}",
        f"home: {HOME.flow(mission.home)}",
        f"speed_mps: {format_number(mission.speed_mps)}",
        *([f"takeoff: {quad.TAKEOFF.flow({'altitude_m': mission.takeoff_alt_m})}"]
          if mission.takeoff_alt_m is not None else []),
        f"guidance: {QUAD_GUIDANCE.flow(reference)}",
        _quad_control(mission.quad_law, mission.quad_schedule, mission.control.resynthesis),
        f"waypoints:                    # {', '.join(keys)}, up_m",
        *(_waypoint(replace(wp, up_m=wp.up_m if wp.up_m is not None else 0.0), waypoint, 3)
          for wp in mission.waypoints),
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        *(["land: true"] if mission.land else []),
    ]
    if mission.sim is not None:
        if not isinstance(mission.sim, quad.QuadSimSpec):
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
    out += [
        f"vehicle: {mission.vehicle}",
        f"vessel: {_str(mission.vessel)}",
        f"frame: {mission.frame}",
        f"home: {HOME.flow(mission.home)}",
        f"speed_mps: {format_number(mission.speed_mps)}",
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        f"path: {mission.guidance.path}",
        *_guidance(mission.guidance),
        *_control(mission.control),
        f"waypoints:                    # {', '.join(f.key for f in WAYPOINT_COORDINATES[mission.frame])}",
        *(_waypoint(wp, WAYPOINT[mission.frame], 2) for wp in mission.waypoints),
    ]
    if mission.sim is not None:
        out += _sim(mission.sim)
    return "\n".join(out) + "\n"


def write_yaml(mission: Mission, path: str | Path, *, comment: str | None = None) -> None:
    """Write ``mission`` as uvpilot mission YAML."""
    Path(path).write_text(dump_yaml(mission, comment=comment), encoding="utf-8")
