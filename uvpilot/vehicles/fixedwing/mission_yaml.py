"""A fixed-wing :class:`uvpilot.mission.Mission` -> the mission YAML that reads back equal (see
:mod:`uvpilot.vehicles.fixedwing.mission` for the schema, :mod:`uvpilot.mission_formats.yaml_writer` for the rules)."""

from __future__ import annotations

from typing import Any

from uvpilot.models.fixedwing import SurfaceFault
from uvpilot.vehicles.fixedwing.schema import ALTITUDE, LAW, NOISE, SIM, SIM_START, SURFACE_FAULT

__all__ = ["fixedwing_mission_yaml"]


def _fault(f: SurfaceFault) -> str:
    values = {"surface": f.surface, "kind": f.kind, "start_s": f.start_s, "end_s": f.end_s,
              "value": f.value if f.kind == "loe" else None, "value_rad": f.value if f.kind == "stuck" else None}
    return SURFACE_FAULT.flow(values)


def fixedwing_mission_yaml(mission: Any) -> list[str]:
    """The lines of ``mission``'s YAML, every field written."""
    from uvpilot.mission import HOME, WAYPOINT, WAYPOINT_COORDINATES
    from uvpilot.mission_formats.yaml_writer import _guidance, _str, _waypoint
    from uvpilot.schema_fields import format_number

    keys = [f.key for f in WAYPOINT_COORDINATES[mission.frame]]
    out = [
        f"vehicle: {mission.vehicle}",
        f"airframe: {_str(mission.airframe)}",
        f"frame: {mission.frame}",
        f"home: {HOME.flow(mission.home)}",
        f"speed_mps: {format_number(mission.speed_mps)}",
        f"altitude_m: {ALTITUDE.write(mission.kind_settings.altitude_m)}",
        *(["return_to_launch: true"] if mission.return_to_launch else []),
        *_guidance(mission.guidance),
        f"control: {{law: {LAW.write(mission.kind_settings.law)}}}",
        f"waypoints:                    # {', '.join(keys)}",
        *(_waypoint(wp, WAYPOINT[mission.frame], 2) for wp in mission.waypoints),
    ]
    s = mission.sim
    if s is not None:
        out += ["sim:", f"  start: {SIM_START.flow(s.start)}", *SIM.lines(s, indent="  ")]
        if s.faults:
            out += ["  faults:", *(f"    - {_fault(f)}" for f in s.faults)]
        if s.noise is not None:
            out.append(f"  noise: {NOISE.flow(s.noise)}")
    return out
