"""A fixed-wing :class:`uvpilot.mission.Mission` -> the mission YAML that reads back equal (see
:mod:`uvpilot.vehicles.fixedwing.mission` for the schema, :mod:`uvpilot.mission_formats.yaml_writer` for the rules)."""

from __future__ import annotations

from typing import Any

from uvpilot.models.fixedwing import SurfaceFault

__all__ = ["fixedwing_mission_yaml"]


def _fault(f: SurfaceFault) -> str:
    from uvpilot.mission_formats.yaml_writer import _deg, _flow, _num

    pairs = [("surface", f.surface), ("kind", f.kind)]
    if f.value is not None:
        pairs.append(("value_deg", _deg(f.value)) if f.kind == "stuck" else ("value", _num(f.value)))
    pairs += [("start_s", _num(f.start_s)), ("end_s", _num(f.end_s))]
    return "    - " + _flow(pairs)


def fixedwing_mission_yaml(mission: Any) -> list[str]:
    """The lines of ``mission``'s YAML, every field written."""
    from uvpilot.mission_formats.yaml_writer import _WAYPOINT_KEYS, _deg, _flow, _guidance, _num, _str, _waypoint

    h = mission.home
    out = [
        f"vehicle: {mission.vehicle}",
        f"airframe: {_str(mission.airframe)}",
        f"frame: {mission.frame}",
        "home: " + _flow([("lat_deg", _num(h.lat_deg)), ("lon_deg", _num(h.lon_deg)), ("alt_m", _num(h.alt_m))]),
        f"speed_mps: {_num(mission.speed_mps)}",
        f"altitude_m: {_num(mission.kind_settings.altitude_m)}",
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        *_guidance(mission.guidance),
        f"control: {_flow([('law', mission.kind_settings.law)])}",
        f"waypoints:                    # {', '.join(_WAYPOINT_KEYS[mission.frame])}",
        *(_waypoint(wp, mission.frame) for wp in mission.waypoints),
    ]
    s = mission.sim
    if s is not None:
        st = s.start
        out += [
            "sim:",
            "  start: " + _flow([("north_m", _num(st.north_m)), ("east_m", _num(st.east_m)),
                                 ("heading_deg", _deg(st.heading_rad))]),
            f"  duration_s: {_num(s.duration_s)}", f"  seed: {int(s.seed)}", f"  dt_s: {_num(s.dt_s)}",
        ]
        if s.faults:
            out.append("  faults:")
            out += [_fault(f) for f in s.faults]
    return out
