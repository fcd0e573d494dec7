"""The autopilot adapter a service configuration names (``autopilot.kind``), built from it.

Each adapter module builds on :mod:`uvpilot.mavlink.autopilot`; this one sits above them
all, so that choosing one is a lookup and no module imports its own importer.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from uvpilot.mavlink.actuator_autopilot import ActuatorAutopilot
from uvpilot.mavlink.ardupilot_copter import ArduCopter
from uvpilot.mavlink.ardupilot_rover import ArduPilotRover, RcMapping
from uvpilot.mavlink.autopilot import Autopilot
from uvpilot.mavlink.px4 import Px4

if TYPE_CHECKING:
    from uvpilot.config import AutopilotConfig

__all__ = ["build_autopilot"]


def build_autopilot(cfg: "AutopilotConfig", rate_hz: float) -> Autopilot:
    """The adapter ``cfg.kind`` names, set up from the configuration."""
    telemetry_rate_hz = min(50.0, rate_hz)
    if cfg.kind == "sitl":
        return ActuatorAutopilot()
    timeout_s = cfg.mode_timeout_s
    if cfg.kind == "ardupilot-rover":
        return ArduPilotRover(cfg.setpoint, wp_speed_mps=cfg.wp_speed_mps,
                              rc=RcMapping(cfg.rc_steering_channel, cfg.rc_throttle_channel,
                                           cfg.pwm_min, cfg.pwm_trim, cfg.pwm_max),
                              telemetry_rate_hz=telemetry_rate_hz, mode_timeout_s=timeout_s)
    if cfg.kind == "ardupilot-copter":
        return ArduCopter(cfg.setpoint, telemetry_rate_hz=telemetry_rate_hz, mode_timeout_s=timeout_s)
    if cfg.kind == "px4":
        return Px4(cfg.setpoint, telemetry_rate_hz=telemetry_rate_hz, mode_timeout_s=timeout_s)
    raise ValueError(f"unknown autopilot kind {cfg.kind!r}")
