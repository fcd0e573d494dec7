"""The quadrotor's inner controllers by name (``control.law`` of a quadrotor mission or config).

Every inner controller follows :class:`uvpilot.control.quad_baseline.QuadBaseline`'s
interface: ``reset(state=None, pwm=None)`` and ``step(dt_s, state(12), reference [x, y,
z, psi]) -> (pwm(4), diag)`` with ``diag["saturated"]`` and
``diag["rate_saturated"]`` per motor. A factory builds one for an airframe; it gets
the synthesis cache so an LMI design is solved once per machine. Adding a
controller is one entry in :data:`QUAD_CONTROLLERS`.

The laws:

- ``quad-baseline``: Theorem 5 tracker (93)-(96) (:class:`~uvpilot.control.quad_baseline.QuadBaseline`);
- ``quad-fuzzy``: 4.1 learning-based FTTC, the baseline gain regulated online (113)
  (:class:`~uvpilot.control.quad_fuzzy.QuadFuzzy`);
- ``quad-normal`` and ``quad-aftc``: 4.2 normal controller (121) and adaptive FTTC
  (139)-(152) on the actuator-augmented model (125)
  (:mod:`uvpilot.control.quad_aftc`);
- ``quad-lpv`` and ``quad-lqr``: 4.4.5 LPV controller (185), (194), (227) and its fixed
  comparison K_lqr (the vertex (1.4 kg, 100 %)) (:class:`~uvpilot.control.quad_lpv.QuadLpvController`).

Every law reads the state it is given as a measurement: in the pipeline that is the
NavState turned into the 12-state (:func:`uvpilot.models.quadrotor.from_nav_state`),
which carries the sensor noise when the world has some. ``quad-lpv`` and ``quad-lqr``
read only its pose and estimate the rates themselves (filter (228) and observer).

Scheduling. ``quad-lpv`` is scheduled on delta = (mass, thrust effectiveness), which
the thesis takes as known (4.4.5, item 72 of docs/thesis-deviations.md). The pipeline
passes one constant delta: the ``control.lpv: {mass_kg, effectiveness}`` of the
mission or config, or the airframe's own mass and a full battery (1.0) when absent;
:func:`make_quad_controller` applies it to every controller that has ``schedule``.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_aftc import QuadAdaptiveController, QuadNormalController, design_quad_aftc
from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.quad_fuzzy import QuadFuzzy
from uvpilot.control.quad_laws import (DEFAULT_QUAD_LAW, QUAD_CONTROL_LAWS, QUAD_RESYNTHESIS_LAWS,
                                       SCHEDULED_QUAD_LAWS)
from uvpilot.control.quad_lpv import NOMINAL_VERTEX, QuadLpvController, QuadLpvParams, lpv_problem
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.models.quadrotor import QuadrotorParams

__all__ = ["QuadInnerController", "ScheduledQuadController", "QUAD_CONTROLLERS", "QUAD_CONTROL_LAWS",
           "SCHEDULED_QUAD_LAWS", "QUAD_RESYNTHESIS_LAWS", "DEFAULT_QUAD_LAW", "make_quad_controller"]


class QuadInnerController(Protocol):
    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None: ...

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, Any]]: ...


@runtime_checkable
class ScheduledQuadController(Protocol):
    """An inner controller scheduled on delta = (mass, effectiveness) (4.4.5)."""

    def schedule(self, mass_kg: float, effectiveness: float) -> None: ...


def _baseline(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadBaseline(quad, cache.tracking(baseline_problem(quad)))


def _fuzzy(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    # K_min is the Theorem 5 gain itself (4.1.3): the same cached design as quad-baseline
    return QuadFuzzy(quad, cache.tracking(baseline_problem(quad)))


def _normal(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadNormalController(design_quad_aftc(quad, cache=cache))


def _aftc(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadAdaptiveController(design_quad_aftc(quad, cache=cache), cache.directory)


def _lpv(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadLpvController(quad, cache.polytopic(lpv_problem(quad)))


def _lqr(quad: QuadrotorParams, cache: SynthesisCache) -> QuadInnerController:
    return QuadLpvController(quad, cache.polytopic(lpv_problem(quad)), QuadLpvParams(), fixed_vertex=NOMINAL_VERTEX)


#: name -> factory(airframe, synthesis cache)
QUAD_CONTROLLERS: dict[str, Callable[[QuadrotorParams, SynthesisCache], QuadInnerController]] = {
    "quad-baseline": _baseline,
    "quad-fuzzy": _fuzzy,
    "quad-normal": _normal,
    "quad-aftc": _aftc,
    "quad-lpv": _lpv,
    "quad-lqr": _lqr,
}
if tuple(QUAD_CONTROLLERS) != QUAD_CONTROL_LAWS:  # the names configurations are checked against
    raise ImportError(f"quad_laws.QUAD_CONTROL_LAWS {QUAD_CONTROL_LAWS} must name QUAD_CONTROLLERS "
                      f"{tuple(QUAD_CONTROLLERS)}, in order")


def make_quad_controller(law: str, quad: QuadrotorParams, cache_dir: str | Path | None = None,
                         schedule: tuple[float, float] | None = None) -> QuadInnerController:
    """The inner controller ``law`` for ``quad``; LMI results cached in ``cache_dir`` (default the user's cache).

    ``schedule`` is delta = (mass_kg, effectiveness) for a scheduled law (None: the
    airframe's mass and 1.0); a fixed law (``quad-lqr``) ignores it.
    """
    factory = QUAD_CONTROLLERS.get(law)
    if factory is None:
        raise ValueError(f"quadrotor control law must be one of {', '.join(QUAD_CONTROLLERS)}, got {law!r}")
    ctl = factory(quad, SynthesisCache(cache_dir))
    if isinstance(ctl, ScheduledQuadController):
        mass_kg, eta = (quad.mass_kg, 1.0) if schedule is None else schedule
        ctl.schedule(float(mass_kg), float(eta))
    return ctl
