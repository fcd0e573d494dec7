"""Compiled twins of the quadrotor's inner laws, chosen by the engine: :func:`make_inner_controller`.

:class:`CompiledQuadBaseline` (``quad-baseline``, Theorem 5's tracker (95)), :class:`CompiledQuadNormal`
(``quad-normal``, the 4.2 normal controller (121)), :class:`CompiledQuadAdaptive` (``quad-aftc``, the 4.2
adaptive FTTC (139)-(152)) and :class:`CompiledQuadLpv` (``quad-lpv`` and ``quad-lqr``, the 4.4.5 law on
its filter and observer) are the reference
classes with their ``step`` on :mod:`uvpilot.kernels.quad_control`, and
:class:`~uvpilot.vehicles.quadrotor.compiled_fuzzy.CompiledQuadFuzzy` (``quad-fuzzy``, the 4.1 learning-based
FTTC) on :mod:`uvpilot.kernels.quad_fuzzy`: the design, ``reset`` (the bumpless start) and every property are
the reference's own, and the step advances the reference's state arrays in place, to the bit.
:func:`compiled_law_refusal` names a law without a twin, for which :func:`make_inner_controller` builds the
reference and logs it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_aftc import QuadAdaptiveController, QuadNormalController, design_quad_aftc
from uvpilot.control.quad_baseline import QuadBaseline, baseline_problem
from uvpilot.control.quad_lpv import NOMINAL_VERTEX, QuadLpvController, QuadLpvParams, lpv_problem
from uvpilot.control.quad_tracking import QuadInnerController, ScheduledQuadController, make_quad_controller
from uvpilot.control.synthesis_cache import SynthesisCache
from uvpilot.kernels import quad_control_layout as kc
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.vehicles.quadrotor.compiled_fuzzy import CompiledQuadFuzzy
from uvpilot.vehicles.quadrotor.compiled_kernels import quad_kernels
from uvpilot.vehicles.quadrotor.schema import QUAD_ENGINES

__all__ = ["COMPILED_QUAD_LAWS", "COMPILED_CONTROLLERS", "CompiledQuadBaseline", "CompiledQuadNormal",
           "CompiledQuadAdaptive", "CompiledQuadLpv", "compiled_law_refusal", "make_inner_controller"]

log = logging.getLogger(__name__)

#: the laws with a compiled step
COMPILED_QUAD_LAWS = ("quad-baseline", "quad-fuzzy", "quad-normal", "quad-aftc", "quad-lpv", "quad-lqr")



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


def _kernel_gain(K: np.ndarray) -> np.ndarray:
    """A writable copy of a design's gain in its own memory order, the reference law's (the BLAS call, hence
    the sums, stay the reference's): C, as every design's arrays are (:func:`uvpilot.control.synthesis._frozen`),
    the one order the kernels are warmed for."""
    return np.array(K, dtype=np.float64, order="K")


def _check_dt(dt_s: float) -> float:
    if not (dt_s > 0 and dt_s < float("inf")):
        raise ValueError(f"dt_s must be a finite number > 0, got {dt_s!r}")
    return float(dt_s)


class CompiledQuadBaseline(QuadBaseline):
    """:class:`QuadBaseline` with its step compiled (:func:`uvpilot.kernels.quad_control.baseline_step`)."""

    engine = "compiled"

    def __init__(self, quad: QuadrotorParams, gain: Any, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
        super().__init__(quad, gain)
        self._k = quad_kernels() if kernels is None else kernels
        self._lp = kc.limit_params(quad)
        self._K_kernel = _kernel_gain(self._K)
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(16)

    def kernel_arrays(self) -> tuple:
        """The arguments of :func:`uvpilot.kernels.quad_control.baseline_step` before the state and reference, in
        its order; the kernel advances the integrals and the PWM in place."""
        return (self._lp, self._K_kernel, self._C, self._trim, *self.live_state())

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        x, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        self._k.baseline_step(*self.kernel_arrays(), x, r, _check_dt(dt_s), o, d)
        self._diag = {"wrench": d[0:4].copy(), "pwm_unclipped": d[4:8].copy(), "error": d[8:12].copy(),
                      "integral": d[12:16].copy(), "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0}
        return o[0:4].copy(), dict(self._diag)


class CompiledQuadNormal(QuadNormalController):
    """:class:`QuadNormalController` with its step compiled (:func:`uvpilot.kernels.quad_control.normal_step`)."""

    engine = "compiled"

    def __init__(self, design: Any, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
        super().__init__(design)
        self._k = quad_kernels() if kernels is None else kernels
        self._lp = kc.limit_params(design.quad)
        self._K_kernel = _kernel_gain(design.K)
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(12)

    def kernel_arrays(self) -> tuple:
        """The arguments of :func:`uvpilot.kernels.quad_control.normal_step` before the state and reference, in its
        order; the kernel advances the integrals, the motors' thrust and the PWM in place."""
        return self._lp, self._K_kernel, self._C, self._xi, self._dF, self._pwm

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        x, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        self._k.normal_step(*self.kernel_arrays(), x, r, _check_dt(dt_s), o, d)
        self._diag = {"pwm_unclipped": d[0:4].copy(), "error": d[4:8].copy(), "integral": d[8:12].copy(),
                      "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0, "f_hat": np.zeros(4)}
        return o[0:4].copy(), dict(self._diag)


class CompiledQuadAdaptive(QuadAdaptiveController):
    """:class:`QuadAdaptiveController` with its step compiled (:func:`uvpilot.kernels.quad_control.aftc_step`);
    its estimator's f_hat and e(k-1) are advanced in place.

    The kernel flies the thesis's design (healthy motors in the design model); once an online re-design
    for a motor loss is adopted (:meth:`adopt_resynthesis`), whose motor states and trim the kernel does
    not have, the law steps on the reference's step instead, from the state the kernel left."""

    engine = "compiled"

    def __init__(self, design: Any, cache_dir: str | Path | None = None, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
        super().__init__(design, cache_dir)
        self._k = quad_kernels() if kernels is None else kernels
        self._lp = kc.limit_params(design.quad)
        self._K_kernel, self._gamma_kernel = _kernel_gain(design.K), _kernel_gain(design.Gamma)
        self._bpe = _kernel_gain(self._bpe)
        # the thesis design's estimator: the kernel flies only that one (kernel_flies), as its gains above
        self._est_p = np.concatenate(self.estimator.channel_params())
        self._pe = np.ascontiguousarray(self.estimator.error_weights)
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(kc.N_AFTC_DIAG)

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        super().reset(state, pwm)
        self._e_prev = np.zeros(20)
        self._flags = np.zeros(2)  # e(k-1) known, the target model started
        self._target_s = np.zeros(20)

    def _discretize(self, dt_s: float) -> None:
        """The reference's ZOH, held C-contiguous for the kernels (slices of one exponential otherwise)."""
        if self._dt_cached != dt_s:
            super()._discretize(dt_s)
            self._phi, self._gam = np.ascontiguousarray(self._phi), np.ascontiguousarray(self._gam)

    def kernel_arrays(self, dt_s: float) -> tuple:
        """The arguments of :func:`uvpilot.kernels.quad_control.aftc_step` before the state and reference, in its
        order (the ZOH for ``dt_s`` made first)."""
        self._discretize(dt_s)
        return (self._lp, self._K_kernel, self._C, self._gamma_kernel, self._bpe, self._phi, self._gam, self._pe,
                self._est_p, self.estimator.live_estimate(), self._e_prev, self._flags, self._target_s, self._xi,
                self._dF, self._pwm)

    def kernel_done(self) -> None:
        """The reference's views of the state after kernel steps: e(k-1) and the target model, once started."""
        if self._flags[0]:
            self.estimator.continue_from(self._e_prev)
        if self._flags[1]:
            self._target = self._target_s

    @property
    def kernel_flies(self) -> bool:
        """Whether the kernel steps this law: the thesis's design (not a re-design for a motor loss)."""
        return self._design.effectiveness is None

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        if not self.kernel_flies:
            return super().step(dt_s, state, reference)
        x, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        self._k.aftc_step(*self.kernel_arrays(_check_dt(dt_s)), x, r, float(dt_s), o, d)
        self.kernel_done()
        self._last_reference = r.copy()
        pwm_raw, u_n = d[8:12].copy(), d[4:8].copy()
        f_hat = d[0:4].copy()
        self._diag = {"pwm_unclipped": pwm_raw, "error": d[12:16].copy(), "integral": d[16:20].copy(),
                      "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0, "f_hat": f_hat,
                      "u_n": u_n, "u_ad": pwm_raw - u_n, "error_norm": float(d[20]),
                      "projection_active": bool(d[21])}
        return o[0:4].copy(), dict(self._diag)


class CompiledQuadLpv(QuadLpvController):
    """:class:`QuadLpvController` with its step compiled (:func:`uvpilot.kernels.quad_control.lpv_step`); the
    observer's estimate and the filter's output are advanced in place."""

    engine = "compiled"

    def __init__(self, quad: QuadrotorParams, gain: Any, params: QuadLpvParams = QuadLpvParams(),
                 fixed_vertex: tuple[float, float] | None = None, kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
        self._k = quad_kernels() if kernels is None else kernels
        self._lp = kc.limit_params(quad)
        self._out, self._diag_values = np.zeros(kc.N_OUT), np.zeros(kc.N_LPV_DIAG)
        self._maps_dt: float | None = None
        super().__init__(quad, gain, params, fixed_vertex)

    def _refresh(self) -> None:
        super()._refresh()
        self._K_kernel = _kernel_gain(self._gain)
        self._fp = np.array([self._params.filter_bandwidth_rad_s, self._obs_trim, self._trim])
        self._maps_dt = None  # the observer's B moved

    def kernel_arrays(self, dt_s: float) -> tuple:
        """The arguments of :func:`uvpilot.kernels.quad_control.lpv_step` before the measurement, in its order
        (the observer's ZOH for ``dt_s`` made first, held C-contiguous); the kernel advances the observer's
        estimate and the filter's output in place (their ``live_*`` arrays)."""
        obs = self._observer
        if self._maps_dt != dt_s:
            phi, gamma = obs.transition(dt_s)
            self._phi_c, self._gamma_c = np.ascontiguousarray(phi), np.ascontiguousarray(gamma)
            self._L_c, self._B_c = np.ascontiguousarray(obs.gain), np.ascontiguousarray(self._obs_B)
            self._maps_dt = dt_s
        return (self._lp, self._K_kernel, self._C, self._phi_c, self._gamma_c, self._L_c, self._B_c, self._fp,
                obs.live_estimate(), self._filter.live_output(), self._integral, self._pwm)

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        y, r = _vector(state, 12), _vector(reference, 4)
        o, d = self._out, self._diag_values
        self._k.lpv_step(*self.kernel_arrays(_check_dt(dt_s)), y, r, float(dt_s), o, d)
        self._diag = {"estimate": d[0:12].copy(), "filtered": d[12:18].copy(), "mu": self._mu.copy(),
                      "trim_pwm": self._trim, "pwm_unclipped": d[18:22].copy(), "error": d[22:26].copy(),
                      "integral": d[26:30].copy(), "saturated": o[4:8] != 0.0, "rate_saturated": o[8:12] != 0.0}
        return o[0:4].copy(), dict(self._diag)


def _compiled_baseline(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    return CompiledQuadBaseline(quad, cache.tracking(baseline_problem(quad)), kernels=kernels)


def _compiled_fuzzy(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    # K_min is quad-baseline's design
    return CompiledQuadFuzzy(quad, cache.tracking(baseline_problem(quad)), kernels=kernels)


def _compiled_normal(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    return CompiledQuadNormal(design_quad_aftc(quad, cache=cache), kernels=kernels)


def _compiled_aftc(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    return CompiledQuadAdaptive(design_quad_aftc(quad, cache=cache), cache.directory, kernels=kernels)


def _compiled_lpv(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    return CompiledQuadLpv(quad, cache.polytopic(lpv_problem(quad)), kernels=kernels)


def _compiled_lqr(quad: QuadrotorParams, cache: SynthesisCache, kernels: Any) -> QuadInnerController:
    return CompiledQuadLpv(quad, cache.polytopic(lpv_problem(quad)), QuadLpvParams(), fixed_vertex=NOMINAL_VERTEX,
                           kernels=kernels)


#: law -> factory of its compiled twin (airframe, designs, the kernels it steps: None for
#: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`), as
#: :data:`uvpilot.control.quad_tracking.QUAD_CONTROLLERS` builds the reference
COMPILED_CONTROLLERS: dict[str, Callable[[QuadrotorParams, SynthesisCache, Any], QuadInnerController]] = {
    "quad-baseline": _compiled_baseline,
    "quad-fuzzy": _compiled_fuzzy,
    "quad-normal": _compiled_normal,
    "quad-aftc": _compiled_aftc,
    "quad-lpv": _compiled_lpv,
    "quad-lqr": _compiled_lqr,
}


def make_inner_controller(law: str, quad: QuadrotorParams, cache_dir: str | Path | None = None,
                          schedule: tuple[float, float] | None = None,
                          engine: str = "compiled", kernels: Any = None) -> QuadInnerController:
    """The inner law ``law`` (:func:`uvpilot.control.quad_tracking.make_quad_controller`), compiled when
    ``engine`` is ``compiled`` and the law has a twin (else the reference, and the log says why), stepping
    ``kernels`` (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
    if engine not in QUAD_ENGINES:
        raise ValueError(f"engine must be one of {QUAD_ENGINES}, got {engine!r}")
    reason = compiled_law_refusal(law) if engine == "compiled" else None
    if engine != "compiled" or reason is not None:
        if reason is not None:
            log.warning("quadrotor inner law: reference engine: %s", reason)
        return make_quad_controller(law, quad, cache_dir, schedule)
    ctl = COMPILED_CONTROLLERS[law](quad, SynthesisCache(cache_dir), quad_kernels() if kernels is None else kernels)
    if isinstance(ctl, ScheduledQuadController):  # as make_quad_controller schedules the reference
        mass_kg, eta = (quad.mass_kg, 1.0) if schedule is None else schedule
        ctl.schedule(float(mass_kg), float(eta))
    return ctl
