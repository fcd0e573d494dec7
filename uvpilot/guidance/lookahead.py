"""Lookahead distance Delta_d of the LOS laws: constant, or the time-varying law (35).

References
----------
Thesis section 3.1.2, equation (35). Lekkas and Fossen (2012), "A time-varying
lookahead distance guidance law for path following", for the idea in eps alone.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol, runtime_checkable

from uvpilot.guidance.params import LookaheadParams

__all__ = ["Lookahead", "ConstantLookahead", "TimeVaryingLookahead", "make_lookahead"]


@runtime_checkable
class Lookahead(Protocol):
    """Gives the lookahead distance for the current cross-track error and its rate."""

    def reset(self) -> None:
        """Forget any state (both laws here are memoryless)."""
        ...

    def step(self, eps_m: float, eps_dot_mps: float) -> float:
        """Lookahead distance Delta_d in m, > 0."""
        ...


class ConstantLookahead:
    """Delta_d = ``params.delta_m`` whatever the error."""

    def __init__(self, params: LookaheadParams) -> None:
        self.params = params

    def reset(self) -> None:
        """Memoryless: nothing to forget."""

    def step(self, eps_m: float, eps_dot_mps: float) -> float:
        return self.params.delta_m


class TimeVaryingLookahead:
    """(35) Delta_d = (Delta_max - Delta_min) exp(-(K_e1 eps^2 + K_e2 eps_dot^2)) + Delta_min.

    Short lookahead (aggressive steering) far from the path or when closing
    fast, long lookahead (gentle, no overshoot) on it. ``k_e1`` is in 1/m^2 and
    ``k_e2`` in s^2/m^2 so that the exponent is dimensionless.
    """

    def __init__(self, params: LookaheadParams) -> None:
        self.params = params

    def reset(self) -> None:
        """Memoryless: nothing to forget."""

    def step(self, eps_m: float, eps_dot_mps: float) -> float:
        p = self.params
        exponent = p.k_e1 * eps_m * eps_m + p.k_e2 * eps_dot_mps * eps_dot_mps
        # +inf (a huge error) is fine and gives Delta_min; nan is not
        if math.isnan(exponent):
            raise ValueError(f"lookahead inputs must be numbers, got eps={eps_m!r}, eps_dot={eps_dot_mps!r}")
        return (p.max_m - p.min_m) * math.exp(-exponent) + p.min_m  # (35)


_LOOKAHEADS: dict[bool, Callable[[LookaheadParams], Lookahead]] = {
    False: ConstantLookahead,
    True: TimeVaryingLookahead,
}


def make_lookahead(params: LookaheadParams) -> Lookahead:
    """The lookahead law ``params`` asks for (``time_varying`` selects (35))."""
    return _LOOKAHEADS[bool(params.time_varying)](params)
