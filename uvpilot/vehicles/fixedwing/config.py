"""A fixed-wing service configuration's own part (``vehicle: fixedwing``) -> :class:`uvpilot.config.ServiceConfig`.

Besides the shared sections (ids, links, loop, logs, state, failsafe)::

    vehicle: fixedwing
    airframe: thesis-5.3          # required: a shipped fixed-wing airframe, or a path to one
    speed_mps: 139                # required: the airspeed of a mission without DO_CHANGE_SPEED,
                                  #   within the airframe's speed band
    guidance: {law: los, lookahead: 3000, switching: {kind: circle, acceptance_radius_m: 600}}
    control: {law: fw-lqr}

The loop rate defaults to the kind's 50 Hz; in lockstep it must be the SITL's step (1 / sim.dt_s).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from uvpilot.control.fixedwing_lqr import DEFAULT_FIXEDWING_LAW, FIXEDWING_LAWS
from uvpilot.control.params import ControlParams
from uvpilot.vehicles.fixedwing.mission import FixedWingSettings, _read_airframe, read_fixedwing_guidance

__all__ = ["read_fixedwing_config"]


def read_fixedwing_config(root: Any, source: str, base: Path | None, kind: Any) -> Any:
    from uvpilot.config import ServiceConfig, read_service

    for key in ("vessel", "path"):
        if root.has(key):
            root.fail_key(key, f"a fixed-wing configuration has no {key}; it names an airframe")
    airframe, params = _read_airframe(root, base)
    common = read_service(root, base, kind)
    speed = root.number("speed_mps", ge=params.speed_min_mps, le=params.speed_max_mps)
    guidance = read_fixedwing_guidance(root)
    ctl = root.section("control", ("law",))
    law = DEFAULT_FIXEDWING_LAW if ctl is None else ctl.choice("law", tuple(FIXEDWING_LAWS), DEFAULT_FIXEDWING_LAW)
    return ServiceConfig(source=source, kind=kind, vessel="", guidance=guidance, control=ControlParams(),
                         default_speed_mps=speed, airframe=airframe,
                         kind_settings=FixedWingSettings(altitude_m=0.0, law=law), **common)
