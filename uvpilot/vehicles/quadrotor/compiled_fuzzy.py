"""The compiled twin of ``quad-fuzzy`` (thesis 4.1's learning-based FTTC): :class:`CompiledQuadFuzzy`.

It is :class:`uvpilot.control.quad_fuzzy.QuadFuzzy` (the K_max rule, ``reset``, the properties ``membership``,
``ekf``, ``gain_max_factor`` are the reference's own) with its ``step`` on
:func:`uvpilot.kernels.quad_fuzzy.fuzzy_step`, which advances the reference's state arrays in place: the
law's integral and PWM, the scheduler's and the EKF's membership parameters, the EKF's covariance, the
reference model and its baseline twin.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uvpilot.control.quad_fuzzy import QuadFuzzy, QuadFuzzyParams, plant_zoh
from uvpilot.control.quad_pwm import check_step_args
from uvpilot.kernels import quad_control_layout as kc
from uvpilot.kernels import quad_fuzzy_layout as kz
from uvpilot.models.quadrotor import QuadrotorParams
from uvpilot.vehicles.quadrotor.compiled_kernels import quad_kernels

__all__ = ["CompiledQuadFuzzy", "fuzzy_params"]


def fuzzy_params(law: QuadFuzzy) -> np.ndarray:
    """``fp`` of :mod:`uvpilot.kernels.quad_fuzzy` for ``law``: its scale factors, gain bounds and EKF settings."""
    f, p = law.fuzzy_params, law.params
    e = p.ekf
    fp = np.zeros(kz.N_FP)
    fp[kz.F_ERROR_MAX:kz.F_ERROR_MAX + 3] = f.error_max_m
    fp[kz.F_D_ERROR_MAX:kz.F_D_ERROR_MAX + 3] = f.d_error_max_mps
    fp[kz.F_GAIN_MIN:kz.F_GAIN_MIN + 3] = f.gain_min
    fp[kz.F_GAIN_MAX:kz.F_GAIN_MAX + 3] = f.gain_max
    fp[kz.F_EKF_PERIOD] = p.ekf_period_steps
    fp[kz.F_R], fp[kz.F_Q] = e.measurement_variance, e.process_variance
    fp[kz.F_IN_HW_MIN], fp[kz.F_IN_HW_MAX] = e.input_half_width_min, e.input_half_width_max
    fp[kz.F_OUT_HW_MIN], fp[kz.F_OUT_HW_MAX] = e.output_half_width_min, e.output_half_width_max
    fp[kz.F_TWO] = 2.0
    fp[kz.F_TARGET_E_MAX], fp[kz.F_TARGET_DE_MAX] = p.error_max_m, p.d_error_max_mps
    return fp


class CompiledQuadFuzzy(QuadFuzzy):
    """:class:`QuadFuzzy` with its step compiled (:func:`uvpilot.kernels.quad_fuzzy.fuzzy_step`)."""

    engine = "compiled"

    def __init__(self, quad: QuadrotorParams, gain: Any, params: QuadFuzzyParams | None = None,
                 kernels: Any = None) -> None:
        """``kernels``: what it steps (None: :func:`~uvpilot.vehicles.quadrotor.compiled_kernels.quad_kernels`)."""
        super().__init__(quad, gain, params)
        self._k = quad_kernels() if kernels is None else kernels
        if len(self.fuzzy_params.channels) != 3:
            raise ValueError(f"the compiled quad-fuzzy has three channels, got {self.fuzzy_params.channels}")
        self._lp = kc.limit_params(quad)
        self._fp = fuzzy_params(self)
        self._cons = kz.rule_consequents()
        K = self._K_nominal  # C-ordered (a copy); the twin's gain keeps the design's order, as its BLAS calls do
        self._K = K.copy()  # scaled in place by the kernel, never the design's own array
        self._K_e, self._K_s = np.ascontiguousarray(K[:, :4]), np.ascontiguousarray(K[:, 4:])
        self._K_twin = np.array(self._twin._K, dtype=np.float64, order="K")
        self._out = np.zeros(kc.N_OUT)
        self._diag_values = np.zeros(kz.N_DIAG)

    def reset(self, state: ArrayLike | None = None, pwm: ArrayLike | float | None = None) -> None:
        """As :meth:`QuadFuzzy.reset`."""
        super().reset(state, pwm)
        self._fs = np.array([0.0, 1.0, 1.0, 1.0])  # steps, kappa in force

    def _zoh(self, dt_s: float) -> None:
        """The reference model's ZOH for ``dt_s`` (as :meth:`QuadFuzzy._model_step` makes it), C-contiguous."""
        if dt_s != self._zoh_dt:
            self._phi, self._gam = plant_zoh(self._quad, dt_s)
            self._zoh_dt = dt_s
            self._phi_c, self._gam_c = np.ascontiguousarray(self._phi), np.ascontiguousarray(self._gam)

    def kernel_arrays(self, dt_s: float) -> tuple:
        """The arguments of :func:`uvpilot.kernels.quad_fuzzy.fuzzy_step` before the state and reference, in its
        order (the model's ZOH for ``dt_s`` made first)."""
        self._zoh(dt_s)
        ekf_theta, ekf_p = self._ekf.live_state()
        twin_integral, twin_pwm = self._twin.live_state()
        return (self._lp, self._K_nominal, self._C, self._trim, self._integral, self._pwm, self._K, self._K_twin,
                self._K_e, self._K_s, self._phi_c, self._gam_c, self._fp, self._cons, self._fs,
                self._scheduler.live_membership(), ekf_theta, ekf_p, twin_integral, twin_pwm, self._model)

    def kernel_done(self) -> None:
        """The reference's step count and gain factors after kernel steps."""
        self._steps = int(self._fs[kz.S_STEPS])
        self._kappa = self._fs[kz.S_KAPPA:kz.S_KAPPA + 3].copy()

    def step(self, dt_s: float, state: ArrayLike, reference: ArrayLike) -> tuple[np.ndarray, dict[str, object]]:
        """As :meth:`QuadFuzzy.step`."""
        x, r = check_step_args(dt_s, state, reference)
        x, r = np.ascontiguousarray(x), np.ascontiguousarray(r)
        o, d = self._out, self._diag_values
        self._k.fuzzy_step(*self.kernel_arrays(dt_s), x, r, float(dt_s), o, d)
        self.kernel_done()
        self._diag = {"wrench": d[kz.D_WRENCH:kz.D_WRENCH + 4].copy(),
                      "pwm_unclipped": d[kz.D_PWM_RAW:kz.D_PWM_RAW + 4].copy(),
                      "error": d[kz.D_ERROR:kz.D_ERROR + 4].copy(),
                      "integral": d[kz.D_INTEGRAL:kz.D_INTEGRAL + 4].copy(),
                      "saturated": o[kc.O_SAT:kc.O_SAT + 4] != 0.0,
                      "rate_saturated": o[kc.O_RATE_SAT:kc.O_RATE_SAT + 4] != 0.0,
                      "gain_factor": d[kz.D_GAIN_FACTOR:kz.D_GAIN_FACTOR + 3].copy(),
                      "regulation": d[kz.D_REGULATION:kz.D_REGULATION + 3].copy(),
                      "fallback": d[kz.D_FALLBACK:kz.D_FALLBACK + 3] != 0.0,
                      "ekf_updated": d[kz.D_EKF_UPDATED:kz.D_EKF_UPDATED + 3] != 0.0,
                      "ekf_target": d[kz.D_EKF_TARGET:kz.D_EKF_TARGET + 3].copy(),
                      "model_error": d[kz.D_MODEL_ERROR:kz.D_MODEL_ERROR + 3].copy()}
        return o[kc.O_PWM:kc.O_PWM + 4].copy(), dict(self._diag)
