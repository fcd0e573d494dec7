"""Map generalised forces to normalised actuator demands and back, for a USV."""

from __future__ import annotations

from uvpilot.models.signals import ActuatorCommand
from uvpilot.models.vessel import VesselParams

__all__ = ["allocate", "commanded_positions"]


def _normalise(value: float, lower: float, upper: float) -> float:
    """+1 is the upper bound, -1 the lower bound (a propeller's astern limit may differ)."""
    return value / upper if value >= 0.0 else -value / lower


def allocate(vessel: VesselParams, tau_u_n: float, tau_r_nm: float) -> ActuatorCommand:
    """tau_u -> throttle, tau_r -> steering position tau_r / moment_per_unit, both normalised and clamped."""
    s_lo, s_hi = vessel.steering.actuator.bounds
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    steering = _normalise(tau_r_nm / vessel.steering.moment_per_unit, s_lo, s_hi)
    throttle = _normalise(tau_u_n, p_lo, p_hi)
    return ActuatorCommand(steering=steering, throttle=throttle).clamped()


def commanded_positions(vessel: VesselParams, cmd: ActuatorCommand) -> tuple[float, float]:
    """The inverse of ``allocate``: actuator positions u_o (steering unit, N) a command asks for."""
    c = cmd.clamped()
    s_lo, s_hi = vessel.steering.actuator.bounds
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    steer = c.steering * s_hi if c.steering >= 0.0 else -c.steering * s_lo
    thrust = c.throttle * p_hi if c.throttle >= 0.0 else -c.throttle * p_lo
    return steer, thrust
