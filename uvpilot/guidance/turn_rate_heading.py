"""A heading reference from a turn-rate reference, for a vehicle whose inner loop tracks headings.

The formation laws ask for a turn rate w (:mod:`uvpilot.formation`); a boat's heading loop
tracks a heading. The reference integrates ``psi_d' = w`` from the vehicle's heading when it
starts, and is kept within ``leash_rad`` of the measured heading, so that a turn faster than
the vehicle can make does not wind the reference up: at the leash the reference turns with
the vehicle, at most ``leash_rad`` ahead of it.
"""

from __future__ import annotations

import math

from uvpilot.control.angles import wrap_pi

__all__ = ["TurnRateHeading"]


class TurnRateHeading:
    """``psi_d' = w`` with a leash to the measured heading."""

    def __init__(self, leash_rad: float = math.radians(30.0)) -> None:
        if not (math.isfinite(leash_rad) and 0 < leash_rad < math.pi):
            raise ValueError(f"leash_rad must be in (0, pi), got {leash_rad!r}")
        self.leash_rad = leash_rad
        self._psi_d: float | None = None

    def reset(self, heading_rad: float | None = None) -> None:
        """Start from ``heading_rad`` (None: from the first measured heading)."""
        self._psi_d = None if heading_rad is None else wrap_pi(heading_rad)

    def step(self, dt_s: float, heading_rad: float, turn_rate_rad_s: float) -> float:
        """The reference for the next ``dt_s``, then advanced by ``turn_rate_rad_s * dt_s``."""
        if self._psi_d is None:
            self._psi_d = wrap_pi(heading_rad)
        ahead = wrap_pi(self._psi_d - heading_rad)
        if abs(ahead) > self.leash_rad:
            self._psi_d = wrap_pi(heading_rad + math.copysign(self.leash_rad, ahead))
        out = self._psi_d
        self._psi_d = wrap_pi(self._psi_d + turn_rate_rad_s * dt_s)
        return out
