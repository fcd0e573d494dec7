"""The quadrotor pipeline on the compiled engine: :class:`CompiledQuadGncPipeline`.

It is :class:`uvpilot.vehicles.quadrotor.pipeline.QuadGncPipeline` (every mode's step: the carrot in
Python, the inner law compiled by :mod:`uvpilot.vehicles.quadrotor.compiled_control`) plus :meth:`fly`,
which flies a whole in-process run (``uvpilot sim``, :func:`uvpilot.sitl.inprocess.run_mission`) in one
call of :func:`uvpilot.kernels.quad_loop.fly` on a :class:`CompiledQuadrotor`, to the same rows,
points reached and end state as the step-by-step loop, and leaves the pipeline, its carrot and its
inner law where that loop would have left them.
"""

from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from uvpilot.kernels import quad_fuzzy_layout as kz
from uvpilot.guidance.quad_reference import CarrotState
from uvpilot.models.quadrotor import from_nav_state
from uvpilot.models.signals import MotorCommand
from uvpilot.vehicles.quadrotor.compiled_control import (CompiledQuadAdaptive, CompiledQuadBaseline, CompiledQuadLpv,
                                                         CompiledQuadNormal)
from uvpilot.vehicles.quadrotor.compiled_fuzzy import CompiledQuadFuzzy
from uvpilot.vehicles.quadrotor.compiled_plant import CompiledQuadrotor
from uvpilot.vehicles.quadrotor.pipeline import QuadGncPipeline
from uvpilot.vehicles.kernel_warmup import warm_announced

__all__ = ["CompiledQuadGncPipeline"]

log = logging.getLogger(__name__)

#: the inner laws :meth:`CompiledQuadGncPipeline.fly` flies in the kernel
COMPILED = (CompiledQuadBaseline, CompiledQuadFuzzy, CompiledQuadNormal, CompiledQuadAdaptive, CompiledQuadLpv)


class CompiledQuadGncPipeline(QuadGncPipeline):
    """:class:`QuadGncPipeline` with a compiled inner law and a whole run in one kernel call (:meth:`fly`)."""

    engine = "compiled"

    def _law_arrays(self, dt_s: float) -> tuple | None:
        """The inner law's arguments of :func:`uvpilot.kernels.quad_loop.fly` (None: it has no compiled step)."""
        from uvpilot.kernels import quad_loop as kl  # numba's: only a whole run steps it, never a daemon

        ctl = self.controller  # swap_controller may have put another law in
        fz = kz.placeholders()
        if type(ctl) is CompiledQuadAdaptive:
            a = ctl.kernel_arrays(dt_s)
            return (kl.AFTC, a[0], a[1], a[2], np.zeros(4), a[13], a[14], a[15], a[3:13], fz)
        placeholders = (np.zeros((4, 20)), np.zeros((4, 4)), np.zeros((20, 20)), np.zeros((20, 12)), np.zeros((20, 4)),
                        np.zeros(16), np.zeros(4), np.zeros(20), np.zeros(2), np.zeros(20))
        if type(ctl) is CompiledQuadFuzzy:
            a = ctl.kernel_arrays(dt_s)
            return kl.FUZZY, a[0], a[1], a[2], a[3], a[4], np.zeros(4), a[5], placeholders, a[6:21]
        if type(ctl) is CompiledQuadLpv:
            a = ctl.kernel_arrays(dt_s)
            ax = (a[3], a[4], a[5], a[6], np.zeros((4, 20)), a[7], a[8], a[9], np.zeros(4), np.zeros(20))
            return kl.LPV, a[0], a[1], a[2], np.zeros(4), a[10], np.zeros(4), a[11], ax, fz
        if type(ctl) is CompiledQuadBaseline:
            lp, K, C, trim, integral, pwm = ctl.kernel_arrays()
            return kl.BASELINE, lp, K, C, trim, integral, np.zeros(4), pwm, placeholders, fz
        if type(ctl) is CompiledQuadNormal:
            lp, K, C, xi, dF, pwm = ctl.kernel_arrays()
            return kl.NORMAL, lp, K, C, np.zeros(4), xi, dF, pwm, placeholders, fz
        return None

    def fly(self, plant: Any, route: Any, trace: Any, n_steps: int) -> tuple[bool, list[tuple[int, float]]] | None:
        """A whole lockstep run in one kernel call, rows into ``trace``; (completed, the (point, t_s) reached).

        None, with nothing done, unless ``plant`` is a :class:`CompiledQuadrotor` that has not crashed, the
        inner law is compiled (and estimates the faults the pipeline reports, if it reports any) and ``trace``
        has the quadrotor's columns; and for a run that may re-design online (``control.resynthesis``), whose
        step loop (on the compiled inner law) hands the new design over between two steps.
        """
        # numba's kernels: only a whole run steps them (a daemon steps the inner law, on its kernels built
        # ahead of time); the quadrotor part's warm-up holds the whole-run kernel
        from uvpilot.kernels import quad_fault_decision as kd
        from uvpilot.kernels import quad_loop as kl
        from uvpilot.kernels import quad_reference as kr

        if (not isinstance(plant, CompiledQuadrotor) or plant.crashed()
                or type(self.controller) not in COMPILED
                or tuple(trace.names) != kl.COLUMNS):
            return None
        if self.resynthesis is not None or not getattr(self.controller, "kernel_flies", True):
            return None  # a re-design is solved and handed over between two steps: the step loop flies it
        if self.faults.decider.channels and type(self.controller) is not CompiledQuadAdaptive:
            return None  # quad-aftc's report over another law (a fallback): the step-by-step loop decides on NaNs
        nav = plant.nav()
        self.start(route, nav)
        if nav.is_finite() and self._reengage:  # the first step's bumpless start, as QuadGncPipeline.step does it
            self.controller.reset(from_nav_state(nav), self._last_pwm if self._engaged else None)
            self.faults.reset()
            self._engaged, self._reengage = True, False
        warm_announced(log, "quadrotor")  # loaded (or compiled, said so) before the run
        law = self._law_arrays(plant.dt_s)
        assert law is not None
        decider = self.faults.decider
        reports = len(decider.channels) == kd.N_CHANNELS
        dp, ds = kd.decider_arrays(decider) if reports else (np.zeros(11), np.zeros(13))
        ref = self.reference
        qroute = ref.route
        assert qroute is not None
        pts, kinds, speeds, radii, hover = kr.route_arrays(qroute, ref.points_neu, ref.params)
        c = ref.state()
        cs = kr.carrot_state(c.target, c.s_m, c.arrived, c.hover_clock_s, c.finished, c.leg_start_neu, c.carrot_neu,
                             c.yaw_rad)
        rp = kr.reference_params(ref.params, ref.speed_override_mps)
        last = np.array([*self._last.values(), *self._last_pwm.tolist(), float(self._engaged)])
        nav_v = np.array([nav.t_s, nav.north_m, nav.east_m, nav.down_m, nav.vn_mps, nav.ve_mps, nav.vd_mps,
                          nav.roll_rad, nav.pitch_rad, nav.yaw_rad, nav.roll_rate_rad_s, nav.pitch_rate_rad_s,
                          nav.yaw_rate_rad_s])
        noise, period_s, noise_index = plant.noise_ahead(n_steps)
        rows = np.empty((n_steps + 1, len(kl.COLUMNS)))
        reached_log = np.zeros((n_steps + 1, 2))
        n, n_reached, step_index, status = kl.fly(
            pts, kinds, speeds, radii, hover, qroute.lands, rp, cs, *law, reports, dp, ds, last,
            *plant.kernel_state(), nav_v, noise,
            period_s, noise_index, n_steps, rows, reached_log)
        plant.noise_taken(noise, noise_index)
        if type(self.controller) in (CompiledQuadAdaptive, CompiledQuadFuzzy):
            self.controller.kernel_done()
        if reports:
            kd.decider_update(decider, ds)
            f_hat = self.controller.estimator.estimate  # the last step's f_hat, as the report took it
            self.faults.hold_estimates(f_hat.tolist())
        plant.step_index = step_index
        if status == 2:
            plant.crashed_now()
        # the carrot, the pipeline and the law where the step-by-step loop leaves them
        ref.restore(CarrotState(target=int(cs[kr.C_TARGET]), s_m=float(cs[kr.C_S]), arrived=bool(cs[kr.C_ARRIVED]),
                                hover_clock_s=float(cs[kr.C_HOVER_CLOCK]), finished=bool(cs[kr.C_FINISHED]),
                                leg_start_neu=cs[kr.C_LEG_START:kr.C_LEG_START + 3],
                                carrot_neu=cs[kr.C_CARROT:kr.C_CARROT + 3], yaw_rad=float(cs[kr.C_YAW])))
        self._last = MotorCommand(*last[0:4].tolist())
        self._last_pwm = last[4:8].copy()
        if last[8] == 0.0 and self._engaged:  # landed: the inner law restarts at a later start
            self._engaged, self._reengage = False, True
        block = rows[:n]
        tau = 2 * math.pi
        block[:, kl.PSI] = [math.remainder(v, tau) for v in block[:, kl.PSI].tolist()]
        trace.append_rows(block)
        reached = [(int(p), t) for p, t in reached_log[:n_reached].tolist()]
        return status == 1, reached
