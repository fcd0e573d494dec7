"""The compiled twin of :class:`uvpilot.vehicles.fixedwing.pipeline.FixedWingGncPipeline` for its inner laws.

:class:`CompiledFixedWingPipeline` is the reference pipeline with its inner loop on a kernel: each
step's states from the navigation, the error clips, the law and the normalised command are one call
of :func:`uvpilot.kernels.fw_lqr.lqr_step` (``fw-lqr``: the LQR servo (233), the reference law
:class:`uvpilot.control.fixedwing_lqr.FwLqrServo` designing the gain and holding the integrals the
kernel advances) or :func:`uvpilot.kernels.fw_mrac.mrac_step` (``fw-mrac``, ``fw-mrac-classic``: the
direct adaptive FTC of 5.2.2, designed by :class:`uvpilot.control.fixedwing_mrac.FwMracServo`, its
estimates and reference model in this pipeline's arrays). The LOS waypoint guidance is the compiled
path follower (:class:`uvpilot.vehicles.fixedwing.compiled_guidance.CompiledPathFollower`); the
loiter circle's course and formation following's course reference are the reference's own few lines
of Python around them. Outputs are
:class:`CompiledFixedWingOutput`: the diagnostics mapping and the demand array are built only when read
(the adaptive laws' fault report reads them every step).

:func:`compiled_pipeline_refusal` says why a configuration cannot be compiled (a law without a twin);
:func:`make_fixedwing_pipeline` then builds the reference and logs the reason.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.control.fixedwing_lqr import FwLqrServo
from uvpilot.control.fixedwing_mrac import FwMracServo
from uvpilot.kernels import fw_lqr_layout as kl
from uvpilot.kernels import fw_mrac_layout as km
from uvpilot.models.discretisation import zoh
from uvpilot.models.signals import NavState
from uvpilot.vehicles.fixedwing.command import SurfaceCommand
from uvpilot.vehicles.fixedwing.compiled_guidance import CompiledPathFollower
from uvpilot.vehicles.fixedwing.compiled_kernels import fixedwing_kernels
from uvpilot.vehicles.fixedwing.pipeline import FixedWingGncParams, FixedWingGncPipeline

from uvpilot.vehicles.kernel_warmup import warm_announced
from uvpilot.vehicles.engine import on_engine

__all__ = ["CompiledFixedWingOutput", "CompiledFixedWingPipeline", "compiled_pipeline_refusal",
           "make_fixedwing_pipeline", "COMPILED_LAWS"]

log = logging.getLogger(__name__)

#: the inner laws with a compiled twin
COMPILED_LAWS = ("fw-lqr", "fw-mrac", "fw-mrac-classic")
#: the adaptive laws' diagnostics in the order of :mod:`uvpilot.kernels.fw_mrac`'s D_ indices
MRAC_DIAG_KEYS = ("z_v_m", "z_chi_rad_s", "z_h_m_s", "course_error_rad", "altitude_error_m", "course_clipped",
                  "altitude_clipped", "e_norm", "deficiency_norm", "saturated", "du_0", "du_1", "du_2", "du_3")


def compiled_pipeline_refusal(params: FixedWingGncParams) -> str | None:
    """Why ``params`` cannot fly on the compiled pipeline, or None when it can."""
    if params.law not in COMPILED_LAWS:
        return f"inner law {params.law} has no compiled twin (only {', '.join(COMPILED_LAWS)} have)"
    return None


def make_fixedwing_pipeline(params: FixedWingGncParams, engine: str = "compiled") -> FixedWingGncPipeline:
    """The compiled pipeline when ``engine`` is ``compiled`` and it supports ``params``, else the reference
    (the log says why when compiled was asked for)."""
    return on_engine(engine, lambda: compiled_pipeline_refusal(params), lambda: CompiledFixedWingPipeline(params),
                     lambda: FixedWingGncPipeline(params), log, "fixed-wing GNC pipeline")


class CompiledFixedWingOutput:
    """One compiled step's decision, read as a :class:`FixedWingGncOutput` is; ``diag`` and ``u_rad``
    are built when first read."""

    __slots__ = ("command", "guidance", "nav_valid", "speed_cmd_mps", "course_cmd_rad", "altitude_cmd_m",
                 "tau_u_n", "tau_r_nm", "_u", "_diag_keys", "_diag_values", "_diag")

    def __init__(self, command: SurfaceCommand, guidance: Any, speed_cmd_mps: float, course_cmd_rad: float,
                 altitude_cmd_m: float, u: np.ndarray, diag_keys: tuple[str, ...], diag_values: np.ndarray) -> None:
        self.command = command
        self.guidance = guidance
        self.nav_valid = True
        self.speed_cmd_mps = speed_cmd_mps
        self.course_cmd_rad = course_cmd_rad
        self.altitude_cmd_m = altitude_cmd_m
        self.tau_u_n = math.nan  # a boat's, kept so logs and the daemon read every output
        self.tau_r_nm = math.nan
        self._u = u
        self._diag_keys = diag_keys
        self._diag_values = diag_values
        self._diag: dict[str, float] | None = None

    @property
    def u_rad(self) -> np.ndarray:
        return self._u

    @property
    def diag(self) -> dict[str, float]:
        if self._diag is None:
            self._diag = {"nav_valid": 1.0, **dict(zip(self._diag_keys, self._diag_values.tolist()))}
        return self._diag


class CompiledFixedWingPipeline(FixedWingGncPipeline):
    """:class:`FixedWingGncPipeline`'s interface and numbers with the inner loop on a kernel.

    Refuses (``ValueError``) parameters :func:`compiled_pipeline_refusal` refuses; use
    :func:`make_fixedwing_pipeline` to fall back instead.
    """

    engine = "compiled"

    def __init__(self, params: FixedWingGncParams, kernels: Any = None) -> None:
        """``kernels``: what it and its follower step (None: :func:`~uvpilot.vehicles.fixedwing.compiled_kernels.fixedwing_kernels`;
        ``aot.jit_kernels("fixedwing")`` is numba's)."""
        reason = compiled_pipeline_refusal(params)
        if reason is not None:
            raise ValueError(f"no compiled fixed-wing GNC pipeline: {reason}")
        super().__init__(params)
        self._k = fixedwing_kernels() if kernels is None else kernels
        self.follower = CompiledPathFollower(params.guidance, self.follower.station,  # type: ignore[assignment]
                                             kernels=self._k)
        a = params.airframe
        self._limits = np.ascontiguousarray(a.input_limits, dtype=np.float64)
        self._trim_mps = float(a.trim_speed_mps)
        self._packed_for: Any = None  # the reference law whose design is packed
        self._lqr: tuple[np.ndarray, np.ndarray] | None = None  # -K and the clips
        self._mrac: tuple[np.ndarray, ...] | None = None  # the adaptive law's design (mrac_step's order)
        self._mrac_state: tuple[np.ndarray, ...] = ()
        self._xa = np.zeros(13)

    def _pack(self, law: Any) -> None:
        """The design of ``law`` (just made by the reference) as the kernels read it."""
        c = law.params.clip if isinstance(law, FwLqrServo) else law.clip
        clip_p = kl.clip_params(c.course_error_limit_rad, c.altitude_error_limit_m, c.speed_error_limit_mps)
        if isinstance(law, FwLqrServo):
            self._lqr = (np.ascontiguousarray(-law.K, dtype=np.float64), clip_p)
        else:
            assert isinstance(law, FwMracServo)
            d, p = law.design, law.params
            u_max = np.array(p.u_max, dtype=np.float64)
            v_max = u_max - np.array(p.delta_v, dtype=np.float64)
            ad, bd = zoh(d.A_m, np.eye(d.A_m.shape[0]), law.dt_s)  # DirectAdaptiveFtc's, for the same period
            scalars = np.array([p.mu, float(p.mu_modification), p.gamma_s, p.gamma_1, p.gamma_2, p.gamma_3,
                                math.inf if p.gain_bound is None else p.gain_bound])
            # C-ordered writable copies (one compiled signature); B_a.T the transposed view the reference
            # multiplies by (the same BLAS call, so the same rounding)
            b_a, p_m, g_a, c_m, k_s0 = (np.array(a, dtype=np.float64, order="C") for a in (d.B_a, d.P, d.G_a, d.C,
                                                                                            d.K_s0))
            self._mrac = (scalars, u_max, v_max, clip_p, b_a, b_a.T, p_m, g_a, c_m, np.array(ad, order="C"),
                          np.array(bd, order="C"), k_s0)
            self._reset_mrac()
        self._packed_for = law

    def _reset_mrac(self) -> None:
        """``FwMracServo.reset``: the estimates at their healthy values, the integrals and reference model unset."""
        assert self._mrac is not None
        k_s0 = self._mrac[-1]
        m, n_a = k_s0.shape
        q = self._mrac[7].shape[1]
        self._mrac_state = (k_s0.copy(), np.zeros((m, q)), np.zeros(m), np.eye(m), np.zeros(q), np.zeros(n_a),
                            np.zeros(km.N_FLAGS))

    def resume_controllers(self) -> None:
        """After a gap in the loop: the integrals (and the adaptive law's state) start again."""
        super().resume_controllers()
        if self._mrac is not None and self._packed_for is self.law:
            self._reset_mrac()

    def _fly(self, nav: NavState, dt_s: float, speed_mps: float, course_rad: float, g: object) -> Any:
        """The inner loop on [v_d, chi_d, h_d] for the next ``dt_s`` (:meth:`FixedWingGncPipeline._fly`)."""
        if self._altitude_m is None:
            self._altitude_m = -nav.down_m
        law = self._law_for(dt_s)
        if law is not self._packed_for:  # designed anew (the first step, or another period)
            self._pack(law)
        u, cmd = np.empty(4), np.empty(4)
        if isinstance(law, FwLqrServo):
            assert self._lqr is not None
            neg_k, clip_p = self._lqr
            diag, keys = np.empty(kl.N_DIAG), kl.DIAG_KEYS
            self._k.lqr_step(neg_k, law.z, clip_p, self._limits, self._trim_mps, dt_s, nav.vn_mps, nav.ve_mps,
                             nav.vd_mps, nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s,
                             nav.pitch_rate_rad_s, nav.yaw_rate_rad_s, nav.down_m, speed_mps - self._trim_mps,
                             course_rad, self._altitude_m, self._xa, u, cmd, diag)
        else:
            assert self._mrac is not None
            diag, keys = np.empty(km.N_DIAG), MRAC_DIAG_KEYS
            self._k.mrac_step(*self._mrac, *self._mrac_state, self._trim_mps, dt_s, nav.vn_mps, nav.ve_mps,
                              nav.vd_mps, nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s,
                              nav.pitch_rate_rad_s, nav.yaw_rate_rad_s, nav.down_m, speed_mps - self._trim_mps,
                              course_rad, self._altitude_m, u, cmd, diag)
        e, t, a, r = cmd.tolist()
        command = SurfaceCommand(e, t, a, r)
        self._last = command
        out = CompiledFixedWingOutput(command, g, speed_mps, course_rad, self._altitude_m, u, keys, diag)
        if self.faults.estimates:  # the adaptive laws' input deficiency (the reference steps it every step)
            self.faults.step(dt_s, out.diag)
        return out

    def fly(self, plant: Any, route: Any, trace: Any, n_steps: int) -> tuple[bool, list[tuple[int, float]]] | None:
        """A whole lockstep run (``uvpilot sim``) in one kernel call (:func:`uvpilot.kernels.fw_loop.fly`),
        rows into ``trace``.

        The same steps, rows and waypoints reached as :func:`uvpilot.sitl.inprocess._lockstep` gives with
        this pipeline and ``plant``, and both stand where that loop leaves them. None (nothing flown, the
        step loop flies it) unless ``plant`` is a :class:`uvpilot.vehicles.fixedwing.compiled_plant.CompiledFixedWing`
        that has not crashed, the trace has the fixed-wing's columns, the route is on the compiled follower
        (it has a leg) and the law's fault report makes no decisions (a decider needs every step's
        estimates; the shipped laws' report none). Returns (completed, the (waypoint, t_s) reached).
        """
        from uvpilot.kernels import fw_loop

        kernel_state = getattr(plant, "kernel_state", None)  # a CompiledFixedWing's (its module imports the kind)
        if (kernel_state is None or plant.crashed() or tuple(trace.names) != fw_loop.COLUMNS
                or any(e.channel is not None for e in self.faults.estimates)):
            return None
        nav = plant.nav()
        self.start(route, nav)
        packed = self.follower.kernel_route()
        if packed is None:
            return None
        warm_announced(log, "fixedwing-loop")  # loaded (or compiled, said so) before the run, as the step kernels were
        r, (station_p, glaw, glaw_p, look_p, switch_p, min_speed), fol_s, glaw_s = packed
        law = self._law_for(plant.dt_s)
        if law is not self._packed_for:
            self._pack(law)
        if isinstance(law, FwLqrServo):
            assert self._lqr is not None
            code, (neg_k, clip_p), z = fw_loop.LQR, self._lqr, law.z
            mrac, mrac_s = fw_loop.mrac_placeholder()
        else:
            assert self._mrac is not None
            code, neg_k, clip_p, z = fw_loop.MRAC, np.zeros((4, 13)), self._mrac[3], np.zeros(3)
            mrac, mrac_s = self._mrac, self._mrac_state
        a = self.params.airframe
        pipe_s = fw_loop.pipeline_state(self._cruise_mps, self._altitude_m, self._loiter_ne, self._finished)
        last = np.array([self._last.elevator, self._last.throttle, self._last.aileron, self._last.rudder])
        last_diag = np.zeros(km.N_DIAG)
        rows = np.empty((n_steps + 1, len(fw_loop.COLUMNS)))
        reached_log = np.zeros((len(r.pts) + 2, 2))  # each path point is reached once at most
        n, n_reached, step_index, status, crash = fw_loop.fly(
            r.kind, *r.path_arrays, *r.tables, station_p, glaw, glaw_p, look_p, switch_p, min_speed, fol_s, glaw_s,
            np.array(route.waypoints_ne, dtype=np.float64, order="C"),  # a writable copy: one compiled signature
            np.array(route.speeds_mps, dtype=np.float64), float(self.params.loiter_radius_m),
            float(a.speed_min_mps), float(a.speed_max_mps), pipe_s, last, last_diag, code, neg_k, z, clip_p,
            self._limits, mrac, mrac_s, *kernel_state(), n_steps, rows, reached_log)
        plant.step_index = step_index
        if status == fw_loop.BAD_COMMAND:  # cannot happen: the wire command is finite by construction
            raise ValueError(f"the whole-run kernel gave a command that is not finite: {last!r}")
        plant.record_crash(crash)
        trace.append_rows(rows[:n])
        # the pipeline where the step loop leaves it
        self._cruise_mps = float(pipe_s[fw_loop.P_CRUISE])
        self._altitude_m = None if math.isnan(pipe_s[fw_loop.P_ALTITUDE]) else float(pipe_s[fw_loop.P_ALTITUDE])
        self._loiter_ne = (np.array([pipe_s[fw_loop.P_LOITER_N], pipe_s[fw_loop.P_LOITER_E]])
                           if pipe_s[fw_loop.P_LOITER] != 0.0 else None)
        self._finished = pipe_s[fw_loop.P_FINISHED] != 0.0
        if self._finished:
            self.follower.kernel_finished()
        self._last = SurfaceCommand(*last.tolist())
        if self.faults.estimates and pipe_s[fw_loop.P_DIAG_SET] != 0.0:  # the last law step's estimates
            self.faults.step(plant.dt_s, dict(zip(MRAC_DIAG_KEYS, last_diag.tolist())))
        reached = [(i, nav.t_s) for i in self.follower.take_pending()] if n else []
        for point, t_s in reached_log[:n_reached].tolist():
            reached.extend((i, t_s) for i in r.route_of_point[int(point)])
        return status == fw_loop.COMPLETED, reached
