"""A whole in-process quadrotor run in one call: :func:`fly` (``uvpilot sim`` of a quadrotor mission).

Each step is :func:`uvpilot.sitl.inprocess._lockstep`'s with
:class:`uvpilot.vehicles.quadrotor.pipeline.QuadGncPipeline` flying a compiled inner law (quad-baseline,
quad-fuzzy, quad-normal, quad-aftc with its fault decisions, quad-lpv or quad-lqr) and the plant
:class:`uvpilot.vehicles.quadrotor.compiled_plant.CompiledQuadrotor`:
the navigation solution at MAVLink float32 precision (sensor noise added from pre-drawn samples, one per
sample period as :class:`uvpilot.models.sensor_noise.SampledGaussianNoise` draws them), the carrot
(:func:`uvpilot.kernels.quad_reference.carrot_step`), the heading reference unwrapped about the vehicle's yaw,
the inner law (:mod:`uvpilot.kernels.quad_control`, :mod:`uvpilot.kernels.quad_fuzzy`), the motor command on
the wire, the trace row (:data:`uvpilot.sitl.trace.QUAD_TRACE_COLUMNS`, the yaw column left for the caller to wrap with
``math.remainder``), then the plant's step (:func:`uvpilot.kernels.quad_plant.plant_step`). The run stops where
the reference's does: the guidance finished (a landing: motors idle), a crash (a last truth row), or
``n_steps``.

The inner controller's first reset (the bumpless start at the vehicle's state) is done by the caller
before the call, as the pipeline's first step does.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import quad_control as kc
from uvpilot.kernels import quad_fault_decision as kd
from uvpilot.kernels import quad_fuzzy as kz
from uvpilot.kernels import quad_plant as kq
from uvpilot.kernels import quad_reference as kr
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import f32, py_max, py_min, wrap_pi

__all__ = ["COLUMNS", "BASELINE", "NORMAL", "AFTC", "LPV", "FUZZY", "fly", "nav_values"]

COLUMNS = ("t_s", "north_m", "east_m", "up_m", "vn_mps", "ve_mps", "vu_mps", "roll_rad", "pitch_rad", "psi_rad",
           "north_ref_m", "east_ref_m", "up_ref_m", "psi_d_rad", "xtrack_m", "alt_error_m", "wp_dist_m",
           "lookahead_m", "target_index", "cmd_front", "cmd_rear", "cmd_left", "cmd_right", "pwm_front", "pwm_rear",
           "pwm_left", "pwm_right", "thrust_front_n", "thrust_rear_n", "thrust_left_n", "thrust_right_n",
           "motor_saturated", "mass_kg", "effectiveness")
T_S, PSI, NORTH_REF, CMD, PWM, THRUST, MOTOR_SATURATED, MASS, EFFECTIVENESS = 0, 9, 10, 19, 23, 27, 31, 32, 33
BASELINE, NORMAL, AFTC, LPV, FUZZY = 0, 1, 2, 3, 4
N_NAV = 13  # t, north, east, down, vn, ve, vd, roll, pitch, yaw, roll rate, pitch rate, yaw rate


@njit(cache=True)
def nav_values(x: np.ndarray, t_s: float, out: np.ndarray) -> None:
    """``to_nav_state(x, t_s).wire_rounded()``: t at whole milliseconds, every field float32."""
    out[0] = round(t_s * 1000.0) / 1000.0
    out[1] = f32(x[0])
    out[2] = f32(-x[1])
    out[3] = f32(-x[2])
    out[4] = f32(x[6])
    out[5] = f32(-x[7])
    out[6] = f32(-x[8])
    out[7] = f32(x[3])
    out[8] = f32(-x[4])
    out[9] = f32(-x[5])
    out[10] = f32(x[9])
    out[11] = f32(-x[10])
    out[12] = f32(-x[11])


@njit(cache=True)
def _truth_row(qp: np.ndarray, battery: np.ndarray, payload: np.ndarray, ps: np.ndarray, t_s: float,
               row: np.ndarray) -> None:
    """``CompiledQuadrotor.truth().columns()``; the yaw column holds the NED yaw before ``math.remainder``."""
    x = ps[kq.P_X:kq.P_X + 12]
    row[T_S] = t_s
    row[1] = x[0]
    row[2] = -x[1]
    row[3] = -(-x[2])
    row[4] = x[6]
    row[5] = -x[7]
    row[6] = -(-x[8])
    row[7] = x[3]
    row[8] = -x[4]
    row[PSI] = -x[5]
    sat = False
    for i in range(4):
        row[PWM + i] = ps[kq.P_PWM + i]
        row[THRUST + i] = ps[kq.P_THRUST + i]
        if ps[kq.P_PWM_SAT + i] != 0.0 or ps[kq.P_RATE_SAT + i] != 0.0:
            sat = True
    row[MOTOR_SATURATED] = 1.0 if sat else 0.0
    row[MASS] = kq.mass_kg(qp, payload, t_s)
    row[EFFECTIVENESS] = kq.effectiveness(battery, t_s)


@njit(cache=True)
def _guidance_row(cs: np.ndarray, go: np.ndarray, row: np.ndarray) -> None:
    """``quad_decision_columns``' guidance part."""
    row[NORTH_REF] = cs[kr.C_CARROT]
    row[NORTH_REF + 1] = cs[kr.C_CARROT + 1]
    row[NORTH_REF + 2] = cs[kr.C_CARROT + 2]
    row[13] = go[kr.G_YAW]
    row[14] = go[kr.G_XTRACK]
    row[15] = go[kr.G_VERTICAL_ERROR]
    row[16] = go[kr.G_WP_DIST]
    row[17] = go[kr.G_LEAD]
    row[18] = go[kr.G_TARGET]


@njit(cache=True)
def fly(pts: np.ndarray, kinds: np.ndarray, speeds: np.ndarray, radii: np.ndarray, hover: np.ndarray, lands: bool,
        rp: np.ndarray, cs: np.ndarray,
        law: int, lp: np.ndarray, K: np.ndarray, C: np.ndarray, trim: np.ndarray, law_a: np.ndarray,
        law_b: np.ndarray, law_pwm: np.ndarray, ax: tuple, fz: tuple, reports: bool, dp: np.ndarray, ds: np.ndarray,
        last: np.ndarray,
        qp: np.ndarray, mixer: np.ndarray, motor_p: np.ndarray, motor_s: np.ndarray, faults: np.ndarray,
        fault_rows: np.ndarray, battery: np.ndarray, payload: np.ndarray, forces: np.ndarray, ps: np.ndarray,
        step_index: int, dt_ms: int, nav: np.ndarray,
        noise: np.ndarray, noise_period_s: float, noise_index: np.ndarray,
        n_steps: int, rows: np.ndarray, reached_log: np.ndarray) -> tuple[int, int, int, int]:
    """Fly up to ``n_steps``; rows into ``rows``, (point, nav t) into ``reached_log``.

    ``law_a``/``law_b`` are the law's state (the integrals and, for ``NORMAL`` and ``AFTC``, the motor-lag
    copy), ``law_pwm`` its last PWM, ``ax`` the arguments of :func:`uvpilot.kernels.quad_control.aftc_step`
    from Gamma to the target model (``AFTC``), or of :func:`uvpilot.kernels.quad_control.lpv_step` from phi
    to the filter's output with a placeholder after ``obs_B`` and two at the end (``LPV``; placeholders
    otherwise), ``fz`` those of :func:`uvpilot.kernels.quad_fuzzy.fuzzy_step` from the scaled gain to the
    reference model (``FUZZY``, with ``K`` the nominal gain; placeholders otherwise); with ``reports`` the fault
    decisions ``dp``/``ds`` (:mod:`uvpilot.kernels.quad_fault_decision`) take each step's f_hat, as the
    pipeline's fault report does; ``last`` the command in force (4 normalised demands, then the pipeline's last
    PWM (4) and whether the inner law is engaged); ``noise`` (draws, 12) the
    sample in force then the draws to come, with ``noise_index`` (the sample period's index, the row in force)
    advanced in place (``noise_period_s`` 0: no noise). Returns (rows, points reached, the plant's step index,
    1 when completed, 2 when crashed, else 0).
    """
    dt_s = dt_ms / 1000.0
    span = lp[kc.L_PWM_MAX] - lp[kc.L_PWM_MIN]
    pos = np.empty(3)
    x12 = np.empty(12)
    ref = np.empty(4)
    go = np.empty(kr.N_GUIDANCE)
    out = np.zeros(kc.N_OUT)
    diag = np.zeros(kc.N_LPV_DIAG)
    fuzzy_diag = np.zeros(kz.N_DIAG)
    work = np.zeros((kq.N_WORK, 12))
    meas = np.empty(12)
    n_rows = 0
    n_reached = 0
    status = 0
    for _ in range(n_steps):
        row = rows[n_rows]
        row[:] = math.nan
        t_s = step_index * dt_ms / 1000.0
        _truth_row(qp, battery, payload, ps, t_s, row)
        finite = True
        for j in range(N_NAV):
            if not math.isfinite(nav[j]):
                finite = False
        if finite:
            pos[0], pos[1], pos[2] = nav[1], nav[2], -nav[3]
            # from_nav_state
            x12[0], x12[1], x12[2] = nav[1], -nav[2], -nav[3]
            x12[3], x12[4], x12[5] = nav[7], -nav[8], -nav[9]
            x12[6], x12[7], x12[8] = nav[4], -nav[5], -nav[6]
            x12[9], x12[10], x12[11] = nav[10], -nav[11], -nav[12]
            kr.carrot_step(pts, kinds, speeds, radii, hover, rp, cs, dt_s, pos, go)
            if go[kr.G_REACHED] >= 0.0:
                reached_log[n_reached, 0] = go[kr.G_REACHED]
                reached_log[n_reached, 1] = nav[0]
                n_reached += 1
            done = go[kr.G_FINISHED] != 0.0
            _guidance_row(cs, go, row)
            if done and lands:  # landed: motors idle, the inner law restarts at a later start
                for i in range(4):
                    last[i] = 0.0
                    last[4 + i] = lp[kc.L_PWM_MIN]
                    row[CMD + i] = 0.0
                last[8] = 0.0
                n_rows += 1
                status = 1
                break
            psi = x12[5]
            ref[0], ref[1], ref[2] = cs[kr.C_CARROT], -cs[kr.C_CARROT + 1], cs[kr.C_CARROT + 2]
            ref[3] = psi + wrap_pi(-go[kr.G_YAW] - psi)
            if law == BASELINE:
                kc.baseline_step(lp, K, C, trim, law_a, law_pwm, x12, ref, dt_s, out, diag)
            elif law == NORMAL:
                kc.normal_step(lp, K, C, law_a, law_b, law_pwm, x12, ref, dt_s, out, diag)
            elif law == FUZZY:
                kz.fuzzy_step(lp, K, C, trim, law_a, law_pwm, fz[0], fz[1], fz[2], fz[3], fz[4], fz[5], fz[6], fz[7],
                              fz[8], fz[9], fz[10], fz[11], fz[12], fz[13], fz[14], x12, ref, dt_s, out, fuzzy_diag)
            elif law == LPV:
                kc.lpv_step(lp, K, C, ax[0], ax[1], ax[2], ax[3], ax[5], ax[6], ax[7], law_a, law_pwm, x12, ref, dt_s,
                            out, diag)
            else:
                kc.aftc_step(lp, K, C, ax[0], ax[1], ax[2], ax[3], ax[4], ax[5], ax[6], ax[7], ax[8], ax[9], law_a,
                             law_b, law_pwm, x12, ref, dt_s, out, diag)
                if reports:
                    kd.decide(dp, ds, dt_s, diag[0:4])
            for i in range(4):
                pwm = out[kc.O_PWM + i]
                last[4 + i] = pwm
                v = (pwm - lp[kc.L_PWM_MIN]) / span  # MotorCommand.from_pwm(...).clamped().wire_rounded()
                v = 0.0 if not math.isfinite(v) else py_min(1.0, py_max(0.0, v))
                last[i] = f32(v)
            if done:
                for i in range(4):
                    row[CMD + i] = last[i]
                n_rows += 1
                status = 1
                break
        for i in range(4):
            row[CMD + i] = last[i]
        n_rows += 1
        # the plant obeys the command in force: MotorCommand.to_pwm of the clamped demands
        u = np.empty(4)
        for i in range(4):
            c = last[i]
            c = 0.0 if not math.isfinite(c) else py_min(1.0, py_max(0.0, c))
            u[i] = lp[kc.L_PWM_MIN] + c * span
        kq.plant_step(qp, mixer, motor_p, motor_s, faults, fault_rows, battery, payload, forces, ps, u[0], u[1], u[2],
                      u[3], dt_s, work)
        step_index += 1
        if ps[kq.P_CRASHED] != 0.0:
            crash = rows[n_rows]
            crash[:] = math.nan
            _truth_row(qp, battery, payload, ps, step_index * dt_ms / 1000.0, crash)
            n_rows += 1
            status = 2
            break
        # the next navigation solution: SampledGaussianNoise.measure at the model's clock, then the wire
        for j in range(12):
            meas[j] = ps[kq.P_X + j]
        if noise_period_s > 0.0:
            k = int(math.floor(ps[kq.P_T] / noise_period_s + 1e-9))
            if k != noise_index[0]:  # a new sample period: the next draw
                noise_index[0] = k
                noise_index[1] += 1
            d = int(noise_index[1])
            for j in range(12):
                meas[j] = meas[j] + noise[d, j]
        nav_values(meas, step_index * dt_ms / 1000.0, nav)
    return n_rows, n_reached, step_index, status
