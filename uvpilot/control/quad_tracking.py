"""The quadrotor's inner controllers by name (``control.law`` of a quadrotor mission or config).

Every inner controller follows :class:`uvpilot.control.quad_baseline.QuadBaseline`'s
interface: ``reset(state=None, pwm=None)`` and ``step(state(12), reference [x, y, z,
psi], dt_s) -> (pwm(4), diag)`` with ``diag["saturated"]`` and
``diag["rate_saturated"]`` per motor. A factory builds one for an airframe; it gets
the synthesis cache so an LMI design is solved once per machine. Adding a
controller is one entry in :data:`QUAD_CONTROLLERS`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.quadrotor import QuadrotorParams

__all__ = ["QuadInnerController", "QUAD_CONTROLLERS", "QUAD_CONTROL_LAWS", "DEFAULT_QUAD_LAW",
           "make_quad_controller"]


class QuadInnerController(Protocol):
    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None: ...

    def step(self, state: ArrayLike, reference: ArrayLike, dt_s: float) -> tuple[np.ndarray, dict[str, Any]]: ...


def _baseline(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadBaseline(quad, cache.tracking(baseline_problem(quad)))


#: name -> factory(airframe, synthesis cache)
QUAD_CONTROLLERS: dict[str, Callable[[QuadrotorParams, SynthesisCache], QuadInnerController]] = {
    "quad-baseline": _baseline,
}
#: the names a quadrotor's ``control.law`` may take
QUAD_CONTROL_LAWS = tuple(QUAD_CONTROLLERS)
DEFAULT_QUAD_LAW = "quad-baseline"


def make_quad_controller(law: str, quad: QuadrotorParams,
                         cache_dir: str | Path | None = None) -> QuadInnerController:
    """The inner controller ``law`` for ``quad``; LMI results cached in ``cache_dir`` (default ./.uvpilot-cache)."""
    factory = QUAD_CONTROLLERS.get(law)
    if factory is None:
        raise ValueError(f"quadrotor control law must be one of {', '.join(QUAD_CONTROLLERS)}, got {law!r}")
    return factory(quad, SynthesisCache(cache_dir))
