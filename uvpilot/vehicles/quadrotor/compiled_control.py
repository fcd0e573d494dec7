"""Compiled twins of the quadrotor's inner laws, chosen by the engine: :func:`make_inner_controller`.

:class:`CompiledQuadBaseline` (``quad-baseline``, Theorem 5's tracker (95)) and
:class:`CompiledQuadNormal` (``quad-normal``, the 4.2 normal controller (121)) are the reference
classes with their ``step`` on :mod:`uvpilot.kernels.quad_control`: the design, ``reset`` (the
bumpless start) and every property are the reference's own, and the step advances the reference's
state arrays in place, to the bit. The other laws have no compiled twin yet;
:func:`compiled_law_refusal` says so and :func:`make_inner_controller` builds the reference and logs it.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_aftc import QuadNormalController
from uvpilot.control.quad_baseline import QuadBaseline
from uvpilot.control.quad_tracking import QuadInnerController, make_quad_controller
from uvpilot.kernels import quad_control as kc
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.vehicles.quadrotor.schema import QUAD_ENGINES
from uvpilot.vehicles.usv.kernel_warmup import warm_announced

__all__ = ["COMPILED_QUAD_LAWS", "CompiledQuadBaseline", "CompiledQuadNormal", "compiled_law_refusal",
           "make_inner_controller"]

log = logging.getLogger(__name__)

#: the laws with a compiled step
COMPILED_QUAD_LAWS = ("quad-baseline", "quad-normal")


def compiled_law_refusal(law: str) -> str | None:
    """Why inner law ``law`` cannot fly compiled, or None when it can."""
    if law not in COMPILED_QUAD_LAWS:
        return f"control law {law} has no compiled twin (only {', '.join(COMPILED_QUAD_LAWS)} have)"
    return None


def _vector(value: ArrayLike, size: int) -> np.ndarray:
    """``value`` as a C-contiguous float64 (size,) array (a kernel argument), ValueError for another shape."""
    arr = np.ascontiguousarray(value, dtype=np.float64)
    if arr.shape != (size,):
        raise ValueError(f"expected shape ({size},), got {arr.shape}")
    return arr


def _check_dt(dt_s: float) -> float:
    if not (dt_s > 0 and dt_s < float("inf")):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    return float(dt_s)


class CompiledQuadBaseline(QuadBaseline):
    """:class:`QuadBaseline` with its step compiled (:func:`uvpilot.kernels.quad_control.baseline_step`)."""

    engine = "compiled"

    def __init__(self, quad: QuadrotorParams, gain: Any) -> None:
        super().__init__(quad, gain)
        self._lp = kc.limit_params(quad)
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(16)

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        x, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        kc.baseline_step(self._lp, self._K, self._C, self._trim, self._integral, self._pwm, x, r, _check_dt(dt_s),
                         o, d)
        self._diag = {"wrench": d[0:4].copy(), "pwm_unclipped": d[4:8].copy(), "error": d[8:12].copy(),
                      "integral": d[12:16].copy(), "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0}
        return o[0:4].copy(), dict(self._diag)


class CompiledQuadNormal(QuadNormalController):
    """:class:`QuadNormalController` with its step compiled (:func:`uvpilot.kernels.quad_control.normal_step`)."""

    engine = "compiled"

    def __init__(self, design: Any) -> None:
        super().__init__(design)
        self._lp = kc.limit_params(design.quad)
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(12)

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        x, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        kc.normal_step(self._lp, self._design.K, self._C, self._xi, self._dF, self._pwm, x, r, _check_dt(dt_s), o, d)
        self._diag = {"pwm_unclipped": d[0:4].copy(), "error": d[4:8].copy(), "integral": d[8:12].copy(),
                      "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0, "f_hat": np.zeros(4)}
        return o[0:4].copy(), dict(self._diag)


def make_inner_controller(law: str, quad: QuadrotorParams, cache_dir: str | Path | None = None,
                          schedule: tuple[float, float] | None = None,
                          engine: str = "compiled") -> QuadInnerController:
    """The inner law ``law`` (:func:`uvpilot.control.quad_tracking.make_quad_controller`), compiled when
    ``engine`` is ``compiled`` and the law has a twin (else the reference, and the log says why)."""
    if engine not in QUAD_ENGINES:
        raise ValueError(f"engine must be one of {QUAD_ENGINES}, got {engine!r}")
    ref = make_quad_controller(law, quad, cache_dir, schedule)
    if engine != "compiled":
        return ref
    reason = compiled_law_refusal(law)
    if reason is not None:
        log.warning("quadrotor inner law: reference engine: %s", reason)
        return ref
    warm_announced(log)
    if isinstance(ref, QuadBaseline):
        return CompiledQuadBaseline(quad, ref.gain)
    assert isinstance(ref, QuadNormalController)
    return CompiledQuadNormal(ref.design)
