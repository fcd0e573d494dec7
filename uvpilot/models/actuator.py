"""First-order actuator with amplitude and rate limits (42)-(44), and faults (11).

The healthy position u follows the command u_o through u/u_o = b/(s + a) (42),
so its rate is u_r = b u_o - a u (43); the rate is held within +-rate_limit and
the position within the bounds (44). Faults act on the output only: the position
keeps evolving underneath a stuck or dead actuator, as a servo's internal
state does when its linkage fails.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

from uvpilot.models.faults import ACTUATOR_NAMES, FaultSet, FaultSpec
from uvpilot.models.vessel import ActuatorParams

__all__ = ["Actuator"]


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class Actuator:
    """One actuator channel: lag, limits and the faults injected into it.

    Parameters
    ----------
    params:
        Lag (a, b), amplitude bounds and rate limit, in the actuator's unit.
    faults:
        Fault specifications; only those whose ``actuator`` equals ``name`` are used.
    name:
        ``rudder`` (the steering channel) or ``thrust``.

    Notes
    -----
    ``step(command, t_s, dt_s)`` integrates the rate-limited lag exactly over
    [t_s, t_s + dt_s] with the command held, and returns the output at
    t_s + dt_s; faults are evaluated at that end time.
    """

    def __init__(
        self,
        params: ActuatorParams,
        faults: Sequence[FaultSpec] = (),
        name: str = "rudder",
    ) -> None:
        if name not in ACTUATOR_NAMES:
            raise ValueError(f"actuator name must be one of {ACTUATOR_NAMES}, got {name!r}")
        self._params = params
        self._name = name
        self._lo, self._hi = params.bounds
        self._faults = FaultSet(faults, actuator=name)
        self.reset()

    @property
    def params(self) -> ActuatorParams:
        return self._params

    @property
    def name(self) -> str:
        return self._name

    @property
    def faults(self) -> FaultSet:
        return self._faults

    @property
    def position(self) -> float:
        """Healthy internal position u, in ``params.unit``."""
        return self._position

    @property
    def output(self) -> float:
        """Effective output after faults and bounds, in ``params.unit``."""
        return self._output

    @property
    def saturated(self) -> bool:
        """Position at an amplitude bound, or the last command at or beyond one."""
        return self._saturated

    @property
    def rate_saturated(self) -> bool:
        """The rate limit held the position back during the last step."""
        return self._rate_saturated

    def add_fault(self, spec: FaultSpec) -> None:
        """Inject a fault at run time; faults already active keep what they froze."""
        if spec.actuator != self._name:
            raise ValueError(f"fault for {spec.actuator!r} given to actuator {self._name!r}")
        self._faults.add(spec)

    def clear_faults(self) -> None:
        self._faults.clear()

    def reset(self, position: float = 0.0) -> None:
        """Put the actuator at rest at ``position`` (clamped to the bounds), no fault memory."""
        if not math.isfinite(position):
            raise ValueError(f"{self._name} actuator position must be finite, got {position!r}")
        self._position = _clip(float(position), self._lo, self._hi)
        self._output = self._position
        self._command = self._position
        self._saturated = self._position in (self._lo, self._hi)
        self._rate_saturated = False
        self._faults_active = 0
        self._faults.reset()

    def step(self, command: float, t_s: float, dt_s: float) -> float:
        """Advance by ``dt_s`` with ``command`` held; return the output at ``t_s + dt_s``.

        Parameters
        ----------
        command:
            Demanded position u_o in ``params.unit``; clipped to the bounds first.
        t_s:
            Time at the start of the step.
        dt_s:
            Step length, > 0.
        """
        if not math.isfinite(command):
            raise ValueError(f"{self._name} actuator command must be finite, got {command!r}")
        if not (math.isfinite(dt_s) and dt_s > 0):
            raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
        lo, hi = self._lo, self._hi
        u_o = _clip(float(command), lo, hi)
        u = self._position
        a, b, rate_max = self._params.a_per_s, self._params.b_per_s, self._params.rate_limit

        u_ss = b * u_o / a  # (42) DC gain b/a
        gap = u_ss - u
        # (43): u_r = b u_o - a u = a * gap; along the lag |u_r| only shrinks.
        # The 1e-12 slack stops round-off at the end of a ramp flagging one more step.
        if a * abs(gap) <= rate_max * (1.0 + 1e-12):
            u_new = u_ss - gap * math.exp(-a * dt_s)
            limited = False
        else:
            direction = 1.0 if gap > 0 else -1.0
            # (44) ramp at the limit until |u_r| falls to rate_max, then follow the lag
            t_switch = (abs(gap) - rate_max / a) / rate_max
            if dt_s <= t_switch:
                u_new = u + direction * rate_max * dt_s
            else:
                gap_switch = direction * rate_max / a
                u_new = u_ss - gap_switch * math.exp(-a * (dt_s - t_switch))
            pinned = (u >= hi and direction > 0) or (u <= lo and direction < 0)
            limited = not pinned
        u_new = _clip(u_new, lo, hi)  # (44) amplitude

        self._position = u_new
        self._command = float(command)
        self._rate_saturated = limited
        # saturated when the demand is at (or beyond) a limit: the lagged position only approaches the
        # limit, so a test on the position alone would never be true while the demand sits there
        self._saturated = u_new <= lo or u_new >= hi or u_o <= lo or u_o >= hi
        self._faults_active = len(self._faults.active(t_s + dt_s))
        self._output = _clip(self._faults.apply(t_s + dt_s, u_new), lo, hi)
        return self._output

    def diagnostics(self) -> Mapping[str, float | bool | int]:
        """The last step's command, position, output, saturation flags and active fault count."""
        return {
            "command": self._command,
            "position": self._position,
            "output": self._output,
            "saturated": self._saturated,
            "rate_saturated": self._rate_saturated,
            "faults_active": self._faults_active,
        }
