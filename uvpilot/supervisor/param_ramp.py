"""New parameter values reach the running GNC pipeline at a step boundary, ramped so no command jumps.

A parameter accepted over MAVLink (:mod:`uvpilot.mavlink.param_protocol`) changes the vehicle's
:class:`uvpilot.config.ServiceConfig`. :class:`RampedPipeline` stands where the supervisor keeps the
kind's pipeline and forwards every call to it; before each ``step`` (or ``follow``) it moves the
values the pipeline uses a fraction ``dt_s / ramp_s`` of the way from where they were to where they
are asked to be, and hands them to the pipeline through its kind's ``retune`` (which keeps every
state: the ALOS estimate beta_hat, the ILOS integral, the heading filter and integral, the leg).
So the time is the loop's own (``dt_s``), never the wall clock, and a lockstep run stays
reproducible.

Why a ramp: the LOS command (25)/(34) psi_d = gamma + atan(-eps / Delta - beta_hat) depends on the
lookahead Delta at once; set from 4 m to 8 m with eps = 2 m off the path it would step by
atan(2/4) - atan(2/8) = 0.2187 rad in one period. Over ``ramp_s`` = 2 s at 50 Hz each period moves
Delta by 0.04 m and psi_d by at most |d psi_d / d Delta| 0.04 m = eps / (Delta^2 + eps^2) 0.04 m
<= 0.04 / (2 Delta_min) rad (0.005 rad at Delta_min = 4 m). An integral time is ramped in 1/Ti
(the integral gain), so Ti = .inf (none) to 5 s passes through gains between 0 and 1/5, never a
short Ti. A change while nothing is flown is applied at once (no command to keep continuous).
"""

from __future__ import annotations

import math
from typing import Any

from uvpilot.config import ServiceConfig
from uvpilot.param_table import ParamSpec, ParamTable

__all__ = ["PARAM_RAMP_S", "RampedPipeline"]

#: how long a new value takes to reach the pipeline, s (see the module docstring)
PARAM_RAMP_S = 2.0


def _to_ramp_space(spec: ParamSpec, v: float) -> float:
    return 1.0 / v if spec.zero_is_inf else v  # 1/inf = 0: no integral action


def _from_ramp_space(spec: ParamSpec, x: float) -> float:
    return (math.inf if x == 0.0 else 1.0 / x) if spec.zero_is_inf else x


class RampedPipeline:
    """The kind's ``pipeline`` with :meth:`retune` (a new configuration) ramped in over ``ramp_s``.

    Everything else (``start``, ``stop``, ``active``, ``route``, ``set_speed``, ...) is the
    pipeline's own. With no change asked for, ``step`` is the pipeline's step and nothing else.
    """

    def __init__(self, pipeline: Any, kind: Any, cfg: ServiceConfig, table: ParamTable,
                 ramp_s: float = PARAM_RAMP_S) -> None:
        if not (math.isfinite(ramp_s) and ramp_s > 0):
            raise ValueError(f"ramp_s must be a finite number > 0 s, got {ramp_s!r}")
        self.pipeline = pipeline
        self._kind = kind
        self._table = table
        self._specs = tuple(s for s in table.specs if s.pipeline)
        self._ramp_s = ramp_s
        self._in_use = cfg  # what the pipeline has now
        self._target = cfg
        self._from: dict[str, float] = {}
        self._to: dict[str, float] = {}
        self._elapsed_s = 0.0

    def __getattr__(self, name: str) -> Any:
        return getattr(self.pipeline, name)

    @property
    def ramping(self) -> bool:
        """Whether a change is still on its way to the pipeline."""
        return bool(self._to)

    @property
    def in_use(self) -> ServiceConfig:
        """The configuration whose pipeline numbers are in use this step."""
        return self._in_use

    def retune(self, cfg: ServiceConfig) -> None:
        """Move the pipeline's numbers to ``cfg``'s: ramped from where they are now while a route is
        flown, at once otherwise."""
        changed = [s for s in self._specs if s.internal_of(cfg) != s.internal_of(self._in_use)]
        self._target = cfg
        if not changed or not self.pipeline.active:
            self._from, self._to = {}, {}
            if changed:
                self._kind.retune(self.pipeline, cfg)
            self._in_use = cfg
            return
        self._from = {s.name: _to_ramp_space(s, s.internal_of(self._in_use)) for s in changed}
        self._to = {s.name: _to_ramp_space(s, s.internal_of(cfg)) for s in changed}
        self._elapsed_s = 0.0

    def _advance(self, dt_s: float) -> None:
        if not self._to:
            return
        self._elapsed_s += dt_s
        frac = min(1.0, self._elapsed_s / self._ramp_s)
        if frac >= 1.0:
            cfg = self._target
            self._from, self._to = {}, {}
        else:
            values = {}
            for name, x1 in self._to.items():
                x0 = self._from[name]
                values[name] = _from_ramp_space(self._table.spec(name), x0 + (x1 - x0) * frac)
            cfg = self._table.with_internal(self._target, values)
        self._kind.retune(self.pipeline, cfg)
        self._in_use = cfg

    def step(self, nav: Any, dt_s: float) -> Any:
        self._advance(dt_s)
        return self.pipeline.step(nav, dt_s)

    def follow(self, nav: Any, dt_s: float, speed_mps: float, turn_rate_rad_s: float) -> Any:
        self._advance(dt_s)
        return self.pipeline.follow(nav, dt_s, speed_mps, turn_rate_rad_s)
