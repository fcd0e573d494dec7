"""The compiled twin of :class:`uvpilot.vehicles.fixedwing.pipeline.FixedWingGncPipeline` for ``fw-lqr``.

:class:`CompiledFixedWingPipeline` is the reference pipeline with its inner loop on a kernel: each
step's states from the navigation, the error clips, the LQR servo (233) and the normalised command
are one call of :func:`uvpilot.kernels.fw_lqr.lqr_step`, the gain designed in Python by the reference
law (:class:`uvpilot.control.fixedwing_lqr.FwLqrServo`, whose integrals the kernel advances). The LOS
waypoint guidance, the loiters and formation following are the reference's own code (the path
follower in Python). Outputs are :class:`CompiledFixedWingOutput`: the diagnostics mapping and the
demand array are built only when read.

:func:`compiled_pipeline_refusal` says why a configuration cannot be compiled (the adaptive laws
``fw-mrac`` and ``fw-mrac-classic`` have no twin yet); :func:`make_fixedwing_pipeline` then builds
the reference and logs the reason.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.control.fixedwing_lqr import FwLqrServo
from uvpilot.kernels import fw_lqr as kl
from uvpilot.models.signals import NavState
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline
from uvpilot.vehicles.fixedwing.schema import ENGINES
from uvpilot.vehicles.usv.kernel_warmup import warm_announced

__all__ = ["CompiledFixedWingOutput", "CompiledFixedWingPipeline", "compiled_pipeline_refusal",
           "make_fixedwing_pipeline", "COMPILED_LAWS"]

log = logging.getLogger(__name__)

#: the inner laws with a compiled twin
COMPILED_LAWS = ("fw-lqr",)


def compiled_pipeline_refusal(params: FixedWingGncParams) -> str | None:
    """Why ``params`` cannot fly on the compiled pipeline, or None when it can."""
    if params.law not in COMPILED_LAWS:
        return f"inner law {params.law} has no compiled twin (only {', '.join(COMPILED_LAWS)} has)"
    return None


def make_fixedwing_pipeline(params: FixedWingGncParams, engine: str = "compiled") -> FixedWingGncPipeline:
    """The compiled pipeline when ``engine`` is ``compiled`` and it supports ``params``, else the reference
    (the log says why when compiled was asked for)."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if engine == "compiled":
        reason = compiled_pipeline_refusal(params)
        if reason is None:
            return CompiledFixedWingPipeline(params)
        log.warning("fixed-wing GNC pipeline: reference engine: %s", reason)
    return FixedWingGncPipeline(params)


class CompiledFixedWingOutput:
    """One compiled step's decision, read as a :class:`FixedWingGncOutput` is; ``diag`` and ``u_rad``
    are built when first read."""

    __slots__ = ("command", "guidance", "nav_valid", "speed_cmd_mps", "course_cmd_rad", "altitude_cmd_m",
                 "tau_u_n", "tau_r_nm", "_u", "_diag_values", "_diag")

    def __init__(self, command: SurfaceCommand, guidance: Any, speed_cmd_mps: float, course_cmd_rad: float,
                 altitude_cmd_m: float, u: np.ndarray, diag_values: np.ndarray) -> None:
        self.command = command
        self.guidance = guidance
        self.nav_valid = True
        self.speed_cmd_mps = speed_cmd_mps
        self.course_cmd_rad = course_cmd_rad
        self.altitude_cmd_m = altitude_cmd_m
        self.tau_u_n = math.nan  # a boat's, kept so logs and the daemon read every output
        self.tau_r_nm = math.nan
        self._u = u
        self._diag_values = diag_values
        self._diag: dict[str, float] | None = None

    @property
    def u_rad(self) -> np.ndarray:
        return self._u

    @property
    def diag(self) -> dict[str, float]:
        if self._diag is None:
            self._diag = {"nav_valid": 1.0, **dict(zip(kl.DIAG_KEYS, self._diag_values.tolist()))}
        return self._diag


class CompiledFixedWingPipeline(FixedWingGncPipeline):
    """:class:`FixedWingGncPipeline`'s interface and numbers with the ``fw-lqr`` inner loop on a kernel.

    Refuses (``ValueError``) parameters :func:`compiled_pipeline_refusal` refuses; use
    :func:`make_fixedwing_pipeline` to fall back instead.
    """

    engine = "compiled"

    def __init__(self, params: FixedWingGncParams) -> None:
        reason = compiled_pipeline_refusal(params)
        if reason is not None:
            raise ValueError(f"no compiled fixed-wing GNC pipeline: {reason}")
        super().__init__(params)
        a = params.airframe
        self._limits = np.ascontiguousarray(a.input_limits, dtype=np.float64)
        self._trim_mps = float(a.trim_speed_mps)
        self._gain_of: FwLqrServo | None = None  # the law whose gain and clips are packed
        self._neg_k = np.zeros((4, 13))
        self._clip_p = np.zeros(3)
        self._xa = np.zeros(13)
        warm_announced(log)

    def _packed_law(self, dt_s: float) -> FwLqrServo:
        law = self._law_for(dt_s)
        assert isinstance(law, FwLqrServo)
        if law is not self._gain_of:  # designed anew (the first step, or another period)
            self._neg_k = np.ascontiguousarray(-law.K, dtype=np.float64)
            c = law.params.clip
            self._clip_p = kl.clip_params(c.course_error_limit_rad, c.altitude_error_limit_m, c.speed_error_limit_mps)
            self._gain_of = law
        return law

    def _fly(self, nav: NavState, dt_s: float, speed_mps: float, course_rad: float, g: object) -> Any:
        """The inner loop on [v_d, chi_d, h_d] for the next ``dt_s`` (:meth:`FixedWingGncPipeline._fly`)."""
        if self._altitude_m is None:
            self._altitude_m = -nav.down_m
        law = self._packed_law(dt_s)
        u, cmd, diag = np.empty(4), np.empty(4), np.empty(kl.N_DIAG)
        kl.lqr_step(self._neg_k, law.z, self._clip_p, self._limits, self._trim_mps, dt_s, nav.vn_mps, nav.ve_mps,
                    nav.vd_mps, nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s, nav.pitch_rate_rad_s,
                    nav.yaw_rate_rad_s, nav.down_m, speed_mps - self._trim_mps, course_rad, self._altitude_m,
                    self._xa, u, cmd, diag)
        e, t, a, r = cmd.tolist()
        command = SurfaceCommand(e, t, a, r)
        self._last = command
        return CompiledFixedWingOutput(command, g, speed_mps, course_rad, self._altitude_m, u, diag)
