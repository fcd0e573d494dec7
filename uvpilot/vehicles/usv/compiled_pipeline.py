"""The compiled twin of :class:`uvpilot.vehicles.usv.pipeline.GncPipeline` for the los-heading, adaptive-ftc,
lpv-ftc, lpv-lqr and sf-controller-1..5 laws.

:class:`CompiledGncPipeline` has the reference's public interface and flies the same numbers: each
step is one call of :func:`uvpilot.kernels.gnc.gnc_step` (path, LOS law, lookahead, switching,
heading cascade or the adaptive-ftc law with its fault detection, surge PI, allocation; or
:func:`~uvpilot.kernels.gnc.lpv_gnc_step` for a 4.4 law with its estimators and fault decisions, or
:func:`~uvpilot.kernels.gnc.sf_gnc_step` for a 3.2 law with its observer and QP) over flat
state packed when a route starts; adaptive-ftc's designs (K, F, P) and the 4.4 laws' (vertex gains, box,
observer gains) are the reference controller's. A 4.4 law's online re-design
(``control.resynthesis``) is watched and handed over here as the reference pipeline does it; the
bumpless retarget itself is the reference law's (:meth:`uvpilot.control.lpv_ftc.LpvFtcController.retarget`),
run on the kernel's state and read back. The reference
pipeline inside it keeps the parameters (``follower``, ``controller``, ``retune``) and flies what the
kernels do not: a route with no leg (every waypoint on the start) and formation following
(``start_follow``); the log says so when a route goes to it. Station keeping (loiters, a held end)
is compiled. Outputs are
:class:`CompiledGncOutput`: the guidance record and the diagnostics mapping are built only when read.

:func:`compiled_pipeline_refusal` says why a configuration cannot be compiled (another control law);
:func:`make_usv_pipeline` then builds the reference and logs the reason.

The step and reset kernels it calls are :func:`pipeline_kernels`: built ahead of time (:mod:`uvpilot.kernels.aot`,
part ``usv-gnc``) where they are, so that a daemon imports no numba, else numba's. It reads and fills their
arrays through the kernels' layout modules (``uvpilot.kernels.*_layout``), which need no numba, and owns every
array it passes them (C-contiguous float64, the exports' types: tests/test_aot_gnc_kernels.py).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from uvpilot.guidance.follower import GuidanceOutput
from uvpilot.guidance.params import GuidanceParams
from uvpilot.guidance.route import Route
from uvpilot.guidance.switching import along_track_distance
from uvpilot.control.params import SF_CONTROL_LAWS, ControlParams
from uvpilot.kernels import adaptive_ftc_layout as ka
from uvpilot.kernels import control_layout as kc
from uvpilot.kernels import follower_layout as kf
from uvpilot.kernels import gnc_layout as kg
from uvpilot.kernels import los_layout as klos
from uvpilot.kernels import lpv_ftc_layout as kl
from uvpilot.kernels import sf_control_layout as ksf
from uvpilot.kernels.path_layout import PackedRoute
from uvpilot.control.angles import wrap_pi
from uvpilot.errors import SynthesisError
from uvpilot.models.signals import ActuatorCommand, NavState
from uvpilot.vehicles.kernel_warmup import built_or_jit_kernels, warm_announced
from uvpilot.vehicles.usv.pipeline import GncOutput, GncParams, GncPipeline
from uvpilot.vehicles.usv.schema import ENGINES
from uvpilot.vehicles.engine import on_engine
from uvpilot.vehicles.resynthesis import ResynthesisRequest

__all__ = ["ENGINES", "CompiledGncOutput", "CompiledGncPipeline", "PipelineBatchState", "compiled_pipeline_refusal",
           "make_usv_pipeline"]

log = logging.getLogger(__name__)

_LAW_DIAG = {
    klos.LOS: (("psi_rel_rad", klos.D_PSI_REL),),
    klos.ILOS: (("psi_rel_rad", klos.D_PSI_REL), ("y_int_s", klos.D_Y_INT),
                ("integral_offset_m", klos.D_INTEGRAL_OFFSET)),
    klos.ALOS: (("psi_rel_rad", klos.D_PSI_REL), ("beta_hat_rad", klos.D_BETA_HAT), ("eps_hat_m", klos.D_EPS_HAT),
                ("eps_tilde_m", klos.D_EPS_TILDE), ("alpha_m", klos.D_ALPHA), ("omega_m", klos.D_OMEGA),
                ("projection_active", klos.D_PROJECTED)),
}


#: the control laws with a compiled twin, and their heading law's kernel
_HEADING_LAWS = {"los-heading": kg.LOS_HEADING, "adaptive-ftc": kg.ADAPTIVE_FTC, "lpv-ftc": kg.LPV_FTC,
                 "lpv-lqr": kg.LPV_FTC, **{law: kg.SF_CONTROL for law in SF_CONTROL_LAWS}}


def compiled_pipeline_refusal(params: GncParams) -> str | None:
    """Why ``params`` cannot fly on the compiled pipeline, or None when it can."""
    if params.control.law not in _HEADING_LAWS:
        return f"control law {params.control.law} has no compiled twin ({', '.join(_HEADING_LAWS)} have)"
    if params.guidance.law not in klos.LAW_CODES:
        return f"guidance law {params.guidance.law} has no compiled twin"
    if params.guidance.path not in ("straight", "hermite"):
        return f"path {params.guidance.path} has no compiled twin"
    return None


def pipeline_kernels() -> Any:
    """What :class:`CompiledGncPipeline` steps: the GNC entry kernels built ahead of time
    (:mod:`uvpilot.kernels.aot`, part ``usv-gnc``) when they are, else numba's under the same names
    (:func:`uvpilot.kernels.aot.jit_kernels`), compiled or loaded now (a cold cache is logged; that warm-up
    also builds them for the processes after this one)."""
    return built_or_jit_kernels("usv-gnc", "gnc", log)


def make_usv_pipeline(params: GncParams, engine: str = "compiled") -> GncPipeline | CompiledGncPipeline:
    """The compiled pipeline when ``engine`` is ``compiled`` and it supports ``params``, else the reference
    (the log says why when compiled was asked for)."""
    return on_engine(engine, lambda: compiled_pipeline_refusal(params), lambda: CompiledGncPipeline(params),
                     lambda: GncPipeline(params), log, "GNC pipeline")


class CompiledGncOutput:
    """What one compiled step decided, read as a :class:`GncOutput` is: ``command``, ``guidance``,
    ``nav_valid``, ``diag``, ``tau_u_n``, ``tau_r_nm``; ``guidance`` and ``diag`` are built when first read."""

    __slots__ = ("command", "nav_valid", "tau_u_n", "tau_r_nm", "_values", "_reached", "_law", "_status",
                 "_guidance", "_diag", "_aftc", "_lpv", "_sf")

    def __init__(self, command: ActuatorCommand, values: list[float], reached: tuple[int, ...], law: int,
                 status: int, aftc: list[float] | None = None, lpv: list[float] | None = None,
                 sf: list[float] | None = None) -> None:
        self.command = command
        self.nav_valid = True
        self.tau_u_n = values[kg.O_TAU_U]
        self.tau_r_nm = values[kg.O_TAU_R]
        self._values = values
        self._reached = reached
        self._law = law
        self._status = status
        self._guidance: GuidanceOutput | None = None
        self._diag: dict[str, float] | None = None
        self._aftc = aftc  # the adaptive-ftc law's diagnostics (ka.DIAG_KEYS order), None for los-heading
        self._lpv = lpv  # a 4.4 law's (kl.DIAG_KEYS order), None for the others
        self._sf = sf  # a 3.2 law's (ksf.DIAG_KEYS order), None for the others

    @property
    def guidance(self) -> GuidanceOutput:
        if self._guidance is None and self._status != kf.FOLLOWING:
            o = self._values  # PathFollower._station_step's output
            self._guidance = GuidanceOutput(
                heading_cmd_rad=o[kf.G_PSI_D], xtrack_m=0.0, path_angle_rad=o[kf.G_GAMMA], lookahead_m=0.0,
                sideslip_est_rad=0.0, target_index=int(o[kf.G_TARGET]), reached=self._reached,
                finished=o[kf.G_ST_FINISHED] != 0.0, speed_cmd_mps=o[kf.G_SPEED_CMD], wp_dist_m=o[kf.G_WP_DIST],
                along_track_remaining_m=o[kf.G_REMAINING], curvature_per_m=0.0,
                diag={"station_point": o[kf.G_ST_POINT], "station_radius_m": o[kf.G_ST_RADIUS],
                      "loiter_left_s": o[kf.G_ST_LEFT]},
                keeping_station=True, thrust_off=self._status == kf.COASTING)
        if self._guidance is None:
            o = self._values
            law_o = kf.G_LAW
            diag = {"piece": o[kf.G_PIECE], "rho": o[kf.G_RHO], "eps_dot_mps": o[kf.G_EPS_DOT],
                    "speed_used_mps": o[kf.G_SPEED_USED], "heading_error_rad": o[kf.G_HEADING_ERROR]}
            for key, i in _LAW_DIAG[self._law]:
                diag[key] = o[law_o + i]
            self._guidance = GuidanceOutput(
                heading_cmd_rad=o[kf.G_PSI_D], xtrack_m=o[kf.G_EPS], path_angle_rad=o[kf.G_GAMMA],
                lookahead_m=o[kf.G_DELTA], sideslip_est_rad=o[kf.G_BETA], target_index=int(o[kf.G_TARGET]),
                reached=self._reached, finished=False, speed_cmd_mps=o[kf.G_SPEED_CMD], wp_dist_m=o[kf.G_WP_DIST],
                along_track_remaining_m=o[kf.G_REMAINING], curvature_per_m=o[kf.G_CURVATURE], diag=diag)
        return self._guidance

    @property
    def diag(self) -> dict[str, float]:
        if self._diag is None:
            o = self._values
            if self._status == kf.COASTING:
                self._diag = {"nav_valid": 1.0}
            elif self._lpv is not None:
                self._diag = {"nav_valid": 1.0, **dict(zip(kl.DIAG_KEYS, self._lpv))}
            elif self._sf is not None:
                speed = {k: o[kg.O_CONTROL + i] for i, k in enumerate(kc.DIAG_KEYS) if i >= kc.CD_SPEED_ERROR}
                self._diag = {"nav_valid": 1.0, **dict(zip(ksf.DIAG_KEYS, self._sf)), **speed}
            elif self._aftc is not None:
                a = self._aftc
                if a[ka.D_INPUT_VALID] == 0.0:  # the law's mapping for an input it could not use
                    head = {"tau_r_nm": a[ka.D_TAU_R], "f_hat_nm": a[ka.D_F_HAT], "input_valid": 0.0}
                else:
                    head = dict(zip(ka.DIAG_KEYS, a))
                speed = {k: o[kg.O_CONTROL + i] for i, k in enumerate(kc.DIAG_KEYS) if i >= kc.CD_SPEED_ERROR}
                self._diag = {"nav_valid": 1.0, **head, **speed}
            else:
                self._diag = {"nav_valid": 1.0, **{k: o[kg.O_CONTROL + i] for i, k in enumerate(kc.DIAG_KEYS)}}
        return self._diag


@dataclass(frozen=True)
class PipelineBatchState:
    """What a world's batch (:mod:`uvpilot.vehicles.usv.fleet_batch`) flying a :class:`CompiledGncPipeline`'s
    route with the los-heading law takes: :meth:`CompiledGncPipeline.batch_state`. The route and the parameters
    are read; ``pipe_s``, ``fol_s``, ``law_s``, ``ctrl_s`` and ``out`` are the pipeline's own state arrays
    (not copies), which the batch stacks and writes back before the pipeline steps alone again."""

    route: PackedRoute
    station_p: np.ndarray
    law: int
    law_p: np.ndarray
    look_p: np.ndarray
    switch_p: np.ndarray
    min_speed_mps: float
    ctrl_p: np.ndarray
    pipe_s: np.ndarray
    fol_s: np.ndarray
    law_s: np.ndarray
    ctrl_s: np.ndarray
    out: np.ndarray
    #: the command the last step gave (held on a non-finite navigation state)
    last: ActuatorCommand
    #: the route's waypoints the first step reports (those on the start), until that step
    pending: tuple[int, ...]


class CompiledGncPipeline:
    """:class:`GncPipeline`'s interface and numbers with its law on compiled kernels.

    Refuses (``ValueError``) parameters :func:`compiled_pipeline_refusal` refuses; use
    :func:`make_usv_pipeline` to fall back instead.
    """

    engine = "compiled"

    def __init__(self, params: GncParams, kernels: Any = None) -> None:
        reason = compiled_pipeline_refusal(params)
        if reason is not None:
            raise ValueError(f"no compiled GNC pipeline: {reason}")
        # the step kernels only (the whole-run kernel loads where fly() needs it): those built ahead of time, or
        # numba's (loaded now, or compiled with a log line)
        self._k = pipeline_kernels() if kernels is None else kernels
        self._reference = GncPipeline(params)
        self._heading_law = _HEADING_LAWS[params.control.law]
        self._aftc_p = np.full(ka.N_PARAMS, math.nan)  # packed for a dt at the first step (the reference's cache)
        self._aftc_s = ka.aftc_state()
        self._aftc_d = np.zeros(ka.N_DIAG)
        self._det_p, self._det_s = self._decider()
        self._lpv_setup()
        self._sf_setup()
        self._pack_params()
        # the states live end to end in one array (the packed step's), each name a view of its part
        self._states, self._state_starts = kg.pack_segments(
            [np.full(kg.N_STATE, math.nan), np.zeros(kf.N_STATE), klos.law_state(), kc.control_state()])
        self._pipe_s, self._fol_s, self._law_s, self._ctrl_s = kg.views(self._states, self._state_starts)
        self._call: tuple[np.ndarray, np.ndarray] | None = None  # the route and parameters packed for a step
        self._out = np.zeros(kg.N_OUT)
        self._reached = np.zeros(1)
        self._packed: PackedRoute | None = None
        self._delegate = False
        self._finished = False
        self._pending: tuple[int, ...] = ()
        self._last = ActuatorCommand.neutral()
        self.reference_note: str | None = None  # why the present route flies on the reference, if it does

    def _decider(self) -> tuple[np.ndarray, np.ndarray]:
        """The fault report's decider on its one channel (adaptive-ftc's yaw-moment fault); unused otherwise."""
        report = self._reference.faults
        channels = report.decider.channels
        if self._heading_law != kg.ADAPTIVE_FTC:
            return np.zeros(ka.N_DECIDER_PARAMS), ka.decider_state()
        if len(channels) != 1 or len(report.estimates) != 1:
            raise ValueError(f"the compiled adaptive-ftc pipeline reports one estimate on one channel, "
                             f"not {len(report.estimates)} on {len(channels)}")
        return ka.decider_params(channels[0], report.decider.params), ka.decider_state()

    def _lpv_setup(self) -> None:
        """A 4.4 law's fixed numbers and its observer's gains (the reference controller's design), its present
        gains and box, the reset states, and the fault report's two deciders (thrust, rudder)."""
        self._resynthesis_request: ResynthesisRequest | None = None
        self._rs_index = 0
        if self._heading_law != kg.LPV_FTC:
            return
        tracking = self._reference.controller
        self._lpv_p = kl.lpv_params(tracking, self._reference.params.vessel)
        self._lpv_ko = np.ascontiguousarray(tracking.observer.K_o, dtype=np.float64)
        self._lpv_s = kl.lpv_state()
        self._k.lpv_reset(self._lpv_p, self._lpv_s)
        self._lpv_d = np.zeros(kl.N_DIAG)
        self._load_law_gains()
        report = self._reference.faults
        channels = report.decider.channels
        if [c.name for c in channels] != ["THR", "RUD"]:
            raise ValueError(f"the compiled 4.4 pipeline decides on THR and RUD, not {[c.name for c in channels]}")
        self._lpv_det_p = np.array([ka.decider_params(c, report.decider.params) for c in channels])
        self._lpv_det_s, self._lpv_rep_s = kl.report_arrays()
        self._k.report_reset(self._lpv_det_s, self._lpv_rep_s)
        trigger = self._reference.resynthesis
        if trigger is not None:
            self._rs_index = kl.DIAG_KEYS.index(trigger.key)

    def _sf_setup(self) -> None:
        """A 3.2 law's state (its numbers are packed per step length, :meth:`_sf_params`) and the disturbance
        estimates its fault report gives (NaN until a step ran)."""
        self._sf_p = np.full(ksf.N_PARAMS, math.nan)
        self._sf_s = ksf.sf_state()
        self._sf_d = np.zeros(ksf.N_DIAG)
        self._sf_estimates = (math.nan, math.nan)
        if self._heading_law == kg.SF_CONTROL:
            names = [e.key for e in self._reference.faults.estimates]
            if names != ["sf_w_hat_yaw", "sf_w_hat_sway"]:
                raise ValueError(f"the compiled 3.2 pipeline reports sf_w_hat_yaw and sf_w_hat_sway, not {names}")
            self._sf_p = ksf.sf_params(self._reference.controller, None)
            self._k.sf_reset(self._sf_p, self._sf_s)

    def _sf_params(self, dt_s: float) -> np.ndarray:
        """A 3.2 law's numbers for ``dt_s`` (the observer's transition over it; packed again only when dt changes)."""
        if self._sf_p[ksf.SP_DT] != dt_s:
            self._sf_p = ksf.sf_params(self._reference.controller, dt_s)
        return self._sf_p

    def _load_law_gains(self) -> None:
        """The reference law's vertex gains and box (lower corner, then upper; empty for a fixed gain)."""
        self._lpv_kv, self._lpv_box = kl.law_gains(self._reference.controller.law)

    def _lpv_arrays(self) -> tuple[np.ndarray, ...]:
        """The 4.4 law's arrays in :func:`uvpilot.kernels.gnc.lpv_gnc_step`'s order; unused placeholders of the
        same types for another law (the whole-run kernel takes every law's)."""
        if self._heading_law == kg.LPV_FTC:
            return (self._lpv_p, self._lpv_kv, self._lpv_box, self._lpv_ko, self._lpv_s, self._lpv_det_p,
                    self._lpv_det_s, self._lpv_rep_s)
        ds, rs = kl.report_arrays()
        self._k.report_reset(ds, rs)
        return (np.zeros(kl.N_PARAMS), np.zeros((1, 2, 5)), np.zeros(0), np.zeros((1, 3, 3)), kl.lpv_state(),
                np.zeros((2, ka.N_DECIDER_PARAMS)), ds, rs)

    def _sync_reference_law(self) -> None:
        """The kernel's law, estimator and observer state written into the reference controller's objects, so
        that what reads them (a retarget, a test) sees what flies."""
        from uvpilot.control.lpv_ftc import LpvLawState  # the 4.4 laws' modules: imported by a 4.4 pipeline only
        from uvpilot.control.tracking import LpvTrackingMemory
        from uvpilot.fdd.lpv_fault_observer import LpvFaultObserverState
        from uvpilot.fdd.mass_estimator import MassEstimatorState

        s, tracking = self._lpv_s, self._reference.controller
        eff = s[kl.LS_EFF:kl.LS_EFF + 2].copy()
        tracking.law.restore(LpvLawState(
            z=s[kl.LS_Z:kl.LS_Z + 2].copy(), last_cmd=s[kl.LS_LAST_CMD:kl.LS_LAST_CMD + 2].copy(),
            last_err=s[kl.LS_ERR:kl.LS_ERR + 3].copy() if s[kl.LS_ERR_SET] else None,
            gain=s[kl.LS_K:kl.LS_K + 10].reshape(2, 5).copy() if s[kl.LS_K_SET] else None))
        tracking.restore_memory(LpvTrackingMemory(
            mass_kg=float(s[kl.LS_MASS]), effectiveness=eff,
            psi_rad=float(s[kl.LS_PSI]) if s[kl.LS_PSI_SET] else None, yaw_rad=float(s[kl.LS_YAW])))
        tracking.mass_estimator.restore(MassEstimatorState(
            mass_kg=float(s[kl.LS_MASS]), covariance=float(s[kl.LS_ME_P]),
            derivative_filters=s[kl.LS_ME_XI:kl.LS_ME_XI + 2].copy() if s[kl.LS_ME_XI_SET] else None,
            regressor_filters=s[kl.LS_ME_H:kl.LS_ME_H + 4].copy()))
        tracking.observer.restore(LpvFaultObserverState(
            effectiveness=eff, x_hat=s[kl.LS_OB_XHAT:kl.LS_OB_XHAT + 3].copy() if s[kl.LS_OB_XHAT_SET] else None,
            xi=s[kl.LS_OB_XI:kl.LS_OB_XI + 3].copy(), phi_f=s[kl.LS_OB_PHIF:kl.LS_OB_PHIF + 6].reshape(3, 2).copy(),
            ax_f=s[kl.LS_OB_AXF:kl.LS_OB_AXF + 3].copy(), M=s[kl.LS_OB_M:kl.LS_OB_M + 4].reshape(2, 2).copy(),
            N=s[kl.LS_OB_N:kl.LS_OB_N + 2].copy()))

    def _aftc_params(self, dt_s: float) -> np.ndarray:
        """adaptive-ftc's numbers for ``dt_s`` (packed again only when dt changes)."""
        if self._aftc_p[ka.A_DT] != dt_s:
            self._aftc_p = ka.aftc_params(self._reference.controller.heading, dt_s)
        return self._aftc_p

    def _reset_law(self) -> None:
        self._k.control_reset(self._ctrl_s)
        if self._heading_law == kg.LPV_FTC:
            self._k.lpv_reset(self._lpv_p, self._lpv_s)
        if self._heading_law == kg.ADAPTIVE_FTC:
            self._aftc_s[:] = 0.0
            self._aftc_s[ka.S_F_HAT] = self._reference.controller.heading.estimator.estimate[0]
        if self._heading_law == kg.SF_CONTROL:
            self._k.sf_reset(self._sf_p, self._sf_s)

    def _pack_params(self) -> None:
        p = self._reference.params
        (self._station_p, self._law, self._law_p, self._look_p, self._switch_p,
         self._min_speed) = kf.follower_params(p.guidance, p.station)
        self._ctrl_p = kc.control_params(p.vessel, p.control)
        self._call = None

    def _packed_call(self, r: PackedRoute) -> tuple[np.ndarray, np.ndarray]:
        """(ints, floats) of :func:`uvpilot.kernels.gnc.gnc_step_packed` for route ``r`` and the present
        parameters (copies: rebuilt when either changes)."""
        floats, starts = kg.pack_segments([r.pts, r.chords, r.lengths, r.coef, r.radius, r.target_of_piece,
                                           r.speed_of_piece, r.need, r.sradius, r.last_index, r.station_speed,
                                           self._station_p, self._law_p, self._look_p, self._switch_p,
                                           self._ctrl_p, np.array([self._min_speed])])
        ints = np.concatenate([np.array([r.kind, self._law], dtype=np.int64), starts])
        self._call = (ints, floats)
        return self._call

    # -- what the reference holds: parameters, laws, fault report
    @property
    def params(self) -> GncParams:
        return self._reference.params

    @property
    def follower(self) -> Any:
        return self._reference.follower

    @property
    def controller(self) -> Any:
        """The reference's controller; for a 4.4 law with the kernel's present state written into it (a 3.2 law's
        state lives in the kernel only: its reference controller stays as it was built)."""
        if self._heading_law == kg.LPV_FTC and not self._delegate:
            self._sync_reference_law()
        return self._reference.controller

    @property
    def resynthesis(self) -> Any:
        """The re-design trigger (:class:`~uvpilot.vehicles.resynthesis.ResynthesisTrigger`), None when off."""
        return self._reference.resynthesis

    def take_resynthesis(self) -> ResynthesisRequest | None:
        """The re-design request of the last step (once), or None (:meth:`GncPipeline.take_resynthesis`)."""
        if self._delegate:
            return self._reference.take_resynthesis()
        req, self._resynthesis_request = self._resynthesis_request, None
        return req

    def adopt_resynthesis(self, request: ResynthesisRequest, design: object) -> None:
        """The law flies ``design`` from the next step, bumplessly (:meth:`GncPipeline.adopt_resynthesis`): the
        reference law's retarget on the kernel's state, its gains, box, integrals and gain in use read back."""
        if self._heading_law != kg.LPV_FTC or self._delegate:
            self._reference.adopt_resynthesis(request, design)
            return
        self._sync_reference_law()
        self._reference.adopt_resynthesis(request, design)  # refuses (ValueError) before changing anything
        st, s = self._reference.controller.law.state(), self._lpv_s
        self._load_law_gains()
        s[kl.LS_Z:kl.LS_Z + 2] = st.z
        if st.gain is not None:
            s[kl.LS_K:kl.LS_K + 10] = st.gain.ravel()
            s[kl.LS_K_SET] = 1.0

    @property
    def faults(self) -> Any:
        return self._reference.faults

    @property
    def active(self) -> bool:
        if self._delegate:
            return self._reference.active
        return self._packed is not None and not self._finished

    @property
    def following(self) -> bool:
        return self._delegate and self._reference.following

    @property
    def route(self) -> Route | None:
        if self._delegate:
            return self._reference.route
        return None if self._packed is None else self._packed.route

    def start(self, route: Route, nav: NavState) -> None:
        """Fly ``route``; the first leg starts where the vehicle is now (on the reference when it keeps station)."""
        self._reference.start(route, nav)
        follower = self._reference.follower
        layout = follower.layout()
        self._finished = False
        self._last = ActuatorCommand.neutral()
        if follower.path is None:
            self.reference_note = "route flown on the reference pipeline: it has no leg (every waypoint on the start)"
            log.info("GNC pipeline: %s", self.reference_note)
            self._delegate, self._packed = True, None
            return
        self.reference_note = None
        self._delegate = False
        self._packed = PackedRoute(route, follower)
        self._call = None
        self._reached = np.zeros(len(layout.points_ne) + 1)
        self._pending = layout.pending
        self._pipe_s[:] = math.nan
        kf.start_route(self._fol_s, layout.start_station)
        self._k.law_reset(self._law_p, self._law_s)
        self._reset_law()
        self._sf_estimates = (math.nan, math.nan)  # FaultReport.reset
        self._k.decider_reset(self._det_s)
        if self._heading_law == kg.LPV_FTC:
            self._k.report_reset(self._lpv_det_s, self._lpv_rep_s)

    def batch_refusal(self) -> str | None:
        """Why this pipeline cannot fly in a world's batch (:mod:`uvpilot.vehicles.usv.fleet_batch`, whose GNC
        step is the los-heading law's on a compiled route), or None when it can."""
        if self._heading_law != kg.LOS_HEADING:
            return (f"its control law is {self.params.control.law}, which the batch's GNC step (los-heading) "
                    "does not fly")
        if self.following:
            return "it follows formation references, on the reference pipeline"
        if self._packed is None or self._delegate:
            return "its route is not flown compiled: " + (self.reference_note or "no route started")
        return None

    def batch_state(self) -> PipelineBatchState:
        """The route, parameters and live state arrays of the route now flown (see :class:`PipelineBatchState`);
        hand back what the batch leaves outside those arrays with :meth:`resume_from_batch`.

        Raises ValueError when :meth:`batch_refusal` gives a reason."""
        reason = self.batch_refusal()
        if reason is not None:
            raise ValueError(reason)
        assert self._packed is not None
        return PipelineBatchState(self._packed, self._station_p, self._law, self._law_p, self._look_p,
                                  self._switch_p, self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s,
                                  self._ctrl_s, self._out, self._last, self._pending)

    def resume_from_batch(self, last: ActuatorCommand, finished: bool, pending: tuple[int, ...]) -> None:
        """After a batch wrote :meth:`batch_state`'s arrays back: the last command it gave, whether the route
        ended (a finished route stays finished), and the start's waypoints still to report."""
        self._last = last
        self._finished = self._finished or finished
        self._pending = pending

    def retune(self, guidance: GuidanceParams, control: ControlParams) -> None:
        """New guidance and loop numbers between two steps, every state kept (:meth:`GncPipeline.retune`)."""
        self._reference.retune(guidance, control)
        self._pack_params()

    def set_speed(self, speed_mps: float | None) -> None:
        """Fly the route's legs at ``speed_mps`` from now (None: the programmed speeds again)."""
        self._reference.set_speed(speed_mps)  # checks the value; flies it when the reference has the route
        s = self._pipe_s
        s[kg.P_OVERRIDE] = math.nan if speed_mps is None else float(speed_mps)
        s[kg.P_OVERRIDE_BASE] = s[kg.P_PROGRAMMED]

    @property
    def speed_cmd_mps(self) -> float | None:
        if self._delegate:
            return self._reference.speed_cmd_mps
        s = self._pipe_s
        v = s[kg.P_OVERRIDE] if not math.isnan(s[kg.P_OVERRIDE]) else s[kg.P_PROGRAMMED]
        return None if math.isnan(v) else float(v)

    def stop(self) -> None:
        """Leave the route (hold): neutral actuators from the next step."""
        self._reference.stop()
        self._packed = None
        self._delegate = False
        self._finished = False
        self._last = ActuatorCommand.neutral()

    def start_follow(self, nav: NavState) -> None:
        """Formation references fly on the reference pipeline (:meth:`GncPipeline.start_follow`)."""
        self._packed = None
        self._delegate = True
        self.reference_note = "formation following flown on the reference pipeline"
        self._reference.start_follow(nav)

    def follow(self, nav: NavState, dt_s: float, speed_mps: float, turn_rate_rad_s: float) -> GncOutput:
        if not self._delegate:
            raise RuntimeError("follow() needs start_follow() first")
        return self._reference.follow(nav, dt_s, speed_mps, turn_rate_rad_s)

    def resume_controllers(self) -> None:
        """After a gap in the loop (link loss), restart filters so no stale derivative kicks."""
        self._reference.resume_controllers()
        self._reset_law()

    def fault_estimates(self) -> dict[str, float]:
        """:meth:`GncPipeline.fault_estimates`: for adaptive-ftc its estimate and the kernel decider's flags."""
        if self._delegate or self._heading_law == kg.LOS_HEADING:
            return self._reference.fault_estimates()
        report = self._reference.faults
        if self._heading_law == kg.SF_CONTROL:  # estimates only, no channel to decide on
            return {e.name: v for e, v in zip(report.estimates, self._sf_estimates)}
        if self._heading_law == kg.LPV_FTC:  # FaultReport.values: the estimates, then each channel's flags
            ds, rs = self._lpv_det_s, self._lpv_rep_s
            out = {e.name: float(v) for e, v in zip(report.estimates, (ds[0, ka.DS_ESTIMATE], ds[1, ka.DS_ESTIMATE],
                                                                      rs[kl.R_MASS]))}
            for i, c in enumerate(report.decider.channels):
                out[f"DET_{c.name}"] = float(ds[i, ka.DS_DETECTED])
                out[f"ISO_{c.name}"] = float(rs[kl.R_ISOLATED] == i)
            return out
        channel = report.decider.channels[0].name
        detected = float(self._det_s[ka.DS_DETECTED])
        return {report.estimates[0].name: float(self._det_s[ka.DS_ESTIMATE]), f"DET_{channel}": detected,
                f"ISO_{channel}": detected}

    def step(self, nav: NavState, dt_s: float) -> GncOutput | CompiledGncOutput:
        if self._delegate:
            return self._reference.step(nav, dt_s)
        if not nav.is_finite():
            return GncOutput(self._last, None, False, {"nav_valid": 0.0}, tau_u_n=math.nan, tau_r_nm=math.nan)
        r = self._packed
        if r is None or self._finished:
            self._last = ActuatorCommand.neutral()
            return GncOutput(self._last, None, True, {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)
        if not (math.isfinite(dt_s) and dt_s > 0.0):
            raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
        o = self._out
        sf: list[float] | None = None
        if self._heading_law == kg.ADAPTIVE_FTC:
            status = self._k.aftc_gnc_step(r.kind, r.pts, r.chords, r.lengths, r.coef, r.radius, r.target_of_piece,
                                           r.speed_of_piece, r.need, r.sradius, r.last_index, r.station_speed,
                                           self._station_p, self._law, self._law_p, self._look_p, self._switch_p,
                                           self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s,
                                           self._ctrl_s, self._aftc_params(dt_s), self._aftc_s, self._aftc_d,
                                           self._det_p, self._det_s, nav.t_s, dt_s, nav.north_m, nav.east_m,
                                           nav.vn_mps, nav.ve_mps, nav.yaw_rad, nav.yaw_rate_rad_s, o, self._reached)
            aftc = None if status == kf.COASTING else self._aftc_d.tolist()
            lpv = None
        elif self._heading_law == kg.LPV_FTC:
            status = self._k.lpv_gnc_step(r.kind, r.pts, r.chords, r.lengths, r.coef, r.radius, r.target_of_piece,
                                          r.speed_of_piece, r.need, r.sradius, r.last_index, r.station_speed,
                                          self._station_p, self._law, self._law_p, self._look_p, self._switch_p,
                                          self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s,
                                          self._lpv_p, self._lpv_kv, self._lpv_box, self._lpv_ko, self._lpv_s,
                                          self._lpv_d, self._lpv_det_p, self._lpv_det_s, self._lpv_rep_s, nav.t_s,
                                          dt_s, nav.north_m, nav.east_m, nav.vn_mps, nav.ve_mps, nav.yaw_rad,
                                          nav.yaw_rate_rad_s, o, self._reached)
            aftc = None
            lpv = None if status == kf.COASTING or status == kf.FINISHED else self._lpv_d.tolist()
            if lpv is not None and self._reference.resynthesis is not None:
                self._note_resynthesis(dt_s, nav.t_s, lpv[self._rs_index])
        elif self._heading_law == kg.SF_CONTROL:
            status = self._k.sf_gnc_step(r.kind, r.pts, r.chords, r.lengths, r.coef, r.radius, r.target_of_piece,
                                         r.speed_of_piece, r.need, r.sradius, r.last_index, r.station_speed,
                                         self._station_p, self._law, self._law_p, self._look_p, self._switch_p,
                                         self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s,
                                         self._ctrl_s, self._sf_params(dt_s), self._sf_s, self._sf_d, nav.t_s, dt_s,
                                         nav.north_m, nav.east_m, nav.vn_mps, nav.ve_mps, nav.yaw_rad,
                                         nav.yaw_rate_rad_s, o, self._reached)
            aftc = lpv = None
            if status != kf.COASTING and status != kf.FINISHED:
                if self._sf_d[ksf.D_DIVERGED] != 0.0:
                    raise SynthesisError("the correction gain L0 of (75) diverged; lower the adaptation gain or "
                                         "raise the observer rate")
                sf = self._sf_d[:len(ksf.DIAG_KEYS)].tolist()
                self._sf_estimates = (sf[ksf.D_W_YAW], sf[ksf.D_W_SWAY])
        else:
            ints, floats = self._call or self._packed_call(r)
            status = self._k.gnc_step_packed(ints, floats, self._states, self._state_starts, nav.t_s, dt_s, nav.north_m,
                                             nav.east_m, nav.vn_mps, nav.ve_mps, nav.yaw_rad, nav.yaw_rate_rad_s, o,
                                             self._reached)
            aftc = lpv = None
        values = o.tolist()
        reached = self._pending
        self._pending = ()
        n_reached = int(values[kf.G_N_REACHED])
        if n_reached:
            for j in self._reached[:n_reached].tolist():
                reached += r.route_of_point[int(j)]
        if status == kf.FINISHED:
            self._finished = True
            self._last = ActuatorCommand.neutral()
            g = self._finished_output(np.array([nav.north_m, nav.east_m]), reached)
            return GncOutput(self._last, g, True, {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)
        cmd = ActuatorCommand(values[kg.O_STEERING], values[kg.O_THROTTLE])
        self._last = cmd
        return CompiledGncOutput(cmd, values, reached, self._law, status, aftc, lpv, sf)

    def _note_resynthesis(self, dt_s: float, t_s: float, estimate: float) -> None:
        """:meth:`GncPipeline._note_resynthesis` on the law's watched estimate of this step."""
        trigger = self._reference.resynthesis
        req = trigger.step(dt_s, t_s, {trigger.key: estimate}, self._reference.controller.resynthesis_solve)
        if req is not None:
            self._resynthesis_request = req

    def fly(self, plant: Any, route: Route, trace: Any, n_steps: int) -> tuple[bool, list[tuple[int, float]]] | None:
        """A whole lockstep run (``uvpilot sim``) in one kernel call, rows into ``trace``.

        The same steps, rows and waypoints reached as :func:`uvpilot.sitl.inprocess._lockstep` gives
        with this pipeline and ``plant``. None (nothing flown) unless ``plant`` is a
        :class:`CompiledUsv`, the trace has the USV's columns and the route compiles.
        Returns (completed, the (waypoint, t_s) reached).
        """
        return self._fly(plant, route, trace, n_steps, None)

    def fly_observed(self, plant: Any, route: Route, trace: Any, n_steps: int,
                     probe: Any) -> tuple[bool, list[tuple[int, float]]] | None:
        """:meth:`fly` for an observer that reads columns: after the run, ``probe.take_columns(plant, self,
        columns)`` gets what it would have read step by step, one value per trace row
        (``t_s`` and :data:`uvpilot.kernels.usv_loop.PROBE_COLUMNS` by name)."""
        return self._fly(plant, route, trace, n_steps, probe)

    def _fly(self, plant: Any, route: Route, trace: Any, n_steps: int,
             probe: Any) -> tuple[bool, list[tuple[int, float]]] | None:
        from uvpilot.kernels import usv_loop

        kernel_state = getattr(plant, "kernel_state", None)  # a CompiledUsv's (its module imports this one)
        if kernel_state is None or tuple(trace.names) != usv_loop.COLUMNS:
            return None
        if self._heading_law == kg.LPV_FTC and (probe is not None or self._reference.resynthesis is not None):
            return None  # a 4.4 law's estimates are no probe column, and a re-design is solved between two steps
        if self._heading_law == kg.SF_CONTROL and probe is not None:
            return None  # nor are a 3.2 law's
        self.start(route, plant.nav())
        r = self._packed
        if self._delegate or r is None:
            return None
        warm_announced(log, "loop")  # loaded (or compiled, said so) before the run, as the step kernels were
        rows = np.empty((n_steps + 1, len(usv_loop.COLUMNS)))
        probe_rows = np.empty((n_steps + 1 if probe is not None else 0, len(usv_loop.PROBE_COLUMNS)))
        reached_log = np.zeros((2 * len(r.pts) + 2, 2))  # each path point is reached once at most
        last = np.array([self._last.steering, self._last.throttle])
        aftc_p = self._aftc_params(plant.dt_s) if self._heading_law == kg.ADAPTIVE_FTC else self._aftc_p
        lpv = self._lpv_arrays()
        sf_p = self._sf_params(plant.dt_s) if self._heading_law == kg.SF_CONTROL else self._sf_p
        self._sf_d[:] = math.nan  # a law step writes every entry: NaN left in D_U_C is no step of a 3.2 law
        n, n_reached, step_index, completed = usv_loop.fly(
            r.kind, r.pts, r.chords, r.lengths, r.coef, r.radius, r.target_of_piece, r.speed_of_piece, r.need,
            r.sradius, r.last_index, r.station_speed, self._station_p, self._law, self._law_p, self._look_p,
            self._switch_p, self._min_speed, self._ctrl_p, self._pipe_s, self._fol_s, self._law_s, self._ctrl_s,
            self._heading_law, aftc_p, self._aftc_s, self._det_p, self._det_s, *lpv, sf_p, self._sf_s, self._sf_d, last,
            *kernel_state(), n_steps, rows, probe_rows, reached_log, np.zeros((5, 6)))
        plant.step_index = step_index
        trace.append_rows(rows[:n])
        if self._heading_law == kg.SF_CONTROL:
            if self._sf_d[ksf.D_DIVERGED] == 1.0:  # the run ended on that step
                raise SynthesisError("the correction gain L0 of (75) diverged; lower the adaptation gain or raise "
                                     "the observer rate")
            if not math.isnan(self._sf_d[ksf.D_U_C]):
                self._sf_estimates = (float(self._sf_d[ksf.D_W_YAW]), float(self._sf_d[ksf.D_W_SWAY]))
        if probe is not None:
            columns = {"t_s": rows[:n, usv_loop.T_S], **{k: probe_rows[:n, i] for i, k in
                                                          enumerate(usv_loop.PROBE_COLUMNS)}}
            probe.take_columns(plant, self, columns)
        self._last = ActuatorCommand(float(last[0]), float(last[1]))
        # a held end completes the run but the pipeline keeps station, as the reference's does
        self._finished = completed and self._fol_s[kf.F_STATION] == 0.0
        reached = [(i, float(rows[0, usv_loop.T_S])) for i in self._pending] if n else []
        self._pending = ()
        for row, point in reached_log[:n_reached].tolist():
            t_s = float(rows[int(row), usv_loop.T_S])
            reached.extend((i, t_s) for i in r.route_of_point[int(point)])
        return completed, reached

    def _finished_output(self, pos: np.ndarray, reached: tuple[int, ...]) -> GuidanceOutput:
        """``PathFollower._finished_output``: after the last waypoint, the path angle at the end of the last piece."""
        r = self._packed
        assert r is not None
        path, route = r.path, r.route
        k = path.n_pieces - 1
        rho = path.project(k, pos, 1.0)
        gamma_end = wrap_pi(path.gamma(k, 1.0))
        target = len(route) - 1
        wp = r.pts[-1]
        a, b = r.pts[k], r.pts[k + 1]
        remaining = math.hypot(b[0] - a[0], b[1] - a[1]) - along_track_distance(pos, a, b)
        return GuidanceOutput(
            heading_cmd_rad=gamma_end, xtrack_m=path.cross_track(k, pos, rho), path_angle_rad=gamma_end,
            lookahead_m=self._reference.follower.lookahead.step(0.0, 0.0), sideslip_est_rad=0.0,
            target_index=target, reached=reached, finished=True, speed_cmd_mps=route.speeds_mps[target],
            wp_dist_m=math.hypot(pos[0] - wp[0], pos[1] - wp[1]), along_track_remaining_m=remaining,
            curvature_per_m=path.curvature(k, 1.0), diag={"piece": float(k), "rho": rho})
