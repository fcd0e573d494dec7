"""A whole in-process USV run in one compiled call: ``uvpilot sim``'s lockstep loop
(:func:`uvpilot.sitl.inprocess._lockstep`) over :func:`uvpilot.kernels.gnc.gnc_step` and
:func:`uvpilot.kernels.usv_plant.plant_step`, filling the trace rows inside the kernel.

Per step, as the reference loop: the navigation (float32, as on the wire), the GNC step, the trace
row (the truth, then the decision: :func:`uvpilot.sitl.trace.decision_columns`), then the plant step
under the command. A finished route ends the run after its row. The rows are in :data:`COLUMNS`
order (the USV's :data:`uvpilot.sitl.trace.TRACE_COLUMNS`); the path points reached go into
``reached_log`` as (row, point) pairs, from which the caller rebuilds the waypoints reached.

The heading law is the los-heading cascade, adaptive-ftc, a 4.4 law (lpv-ftc, lpv-lqr: its arrays ``lpv_*``
of :mod:`uvpilot.kernels.lpv_ftc`) or a 3.2 law (sf-controller-1..5: ``sf_*`` of :mod:`uvpilot.kernels.sf_control`;
a diverged correction gain ends the run after its row, with ``sf_d[D_DIVERGED]`` set) (``heading_law``,
:mod:`uvpilot.kernels.gnc`),
the plant's model ``3dof`` or ``lpv-178`` (``dynamics``, :mod:`uvpilot.kernels.usv_plant`). With
``probe_rows`` of one row per trace row, each step also records what a campaign observer
(:class:`uvpilot.campaign.metrics.CaseProbe`) reads after the pipeline's step: :data:`PROBE_COLUMNS` (the
los-heading and adaptive-ftc laws: a 4.4 law's estimates are not among them).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import adaptive_ftc as ka
from uvpilot.kernels import follower as kf
from uvpilot.kernels import gnc as kg
from uvpilot.kernels import lpv_ftc as klpv
from uvpilot.kernels import sf_control as ksf
from uvpilot.kernels import usv_plant as kp
from uvpilot.kernels.jit import njit

__all__ = ["COLUMNS", "PROBE_COLUMNS", "fly"]

COLUMNS = ("t_s", "north_m", "east_m", "psi_rad", "u_mps", "v_mps", "r_rad_s", "crab_rad", "psi_d_rad", "xtrack_m",
           "gamma_rad", "lookahead_m", "beta_hat_rad", "target_index", "steering_cmd", "throttle_cmd", "rudder",
           "rudder_saturated", "thrust_n", "tau_r_nm")
(T_S, NORTH, EAST, PSI, U, V, R, CRAB, PSI_D, XTRACK, GAMMA, LOOKAHEAD, BETA, TARGET, STEERING, THROTTLE, RUDDER,
 RUDDER_SAT, THRUST, TAU_R) = range(20)
#: per step: the law's f_hat diagnostic (NaN when the step gave none), the rudder's position, output and
#: rate limit, and the fault report's detection flag (NaN for a law with no fault channel)
PROBE_COLUMNS = ("f_hat_nm", "rudder_position", "rudder_output", "rudder_rate_saturated", "detected")
PR_F_HAT, PR_RUDDER_POSITION, PR_RUDDER_OUTPUT, PR_RUDDER_RATE_SAT, PR_DETECTED = range(5)


@njit(cache=True)
def _truth_row(x: np.ndarray, t_s: float, rudder_s: np.ndarray, thrust_s: np.ndarray, row: np.ndarray) -> None:
    """``UsvTruth.columns()`` of ``SimulatedUsv.truth()``; the decision columns NaN."""
    row[:] = math.nan
    u, v = x[3], x[4]
    row[T_S] = t_s
    row[NORTH], row[EAST], row[PSI], row[U], row[V], row[R] = x[0], x[1], x[2], u, v, x[5]
    row[CRAB] = math.atan2(v, u) if abs(u) + abs(v) > 1e-9 else 0.0
    row[RUDDER] = rudder_s[kp.AS_OUTPUT]
    row[RUDDER_SAT] = rudder_s[kp.AS_SATURATED]
    row[THRUST] = thrust_s[kp.AS_OUTPUT]


@njit(cache=True)
def fly(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray, radius: np.ndarray,
        target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray, sradius: np.ndarray,
        last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray, law: int, law_p: np.ndarray,
        look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float, ctrl_p: np.ndarray, pipe_s: np.ndarray,
        fol_s: np.ndarray, law_s: np.ndarray, ctrl_s: np.ndarray, heading_law: int, aftc_p: np.ndarray,
        aftc_s: np.ndarray, det_p: np.ndarray, det_s: np.ndarray, lpv_p: np.ndarray, lpv_kv: np.ndarray,
        lpv_box: np.ndarray, lpv_ko: np.ndarray, lpv_s: np.ndarray, lpv_det_p: np.ndarray, lpv_det_s: np.ndarray,
        lpv_rep_s: np.ndarray, sf_p: np.ndarray, sf_s: np.ndarray, sf_d: np.ndarray, last_cmd: np.ndarray,
        dynamics: int, vp: np.ndarray, lp: np.ndarray, payload: np.ndarray, z: np.ndarray, x: np.ndarray,
        rudder_p: np.ndarray, rudder_s: np.ndarray, rudder_f: np.ndarray, thrust_p: np.ndarray, thrust_s: np.ndarray,
        thrust_f: np.ndarray, current_ne: np.ndarray, forces: np.ndarray, step_index: int, dt_ms: int, substeps: int,
        n_steps: int, rows: np.ndarray, probe_rows: np.ndarray, reached_log: np.ndarray,
        work: np.ndarray) -> tuple[int, int, int, bool]:
    """Fly at most ``n_steps``; returns (rows written, reached pairs written, plant steps taken, completed).

    Every state array is advanced in place, so the pipeline and the plant stand where the run ended.
    """
    o = np.zeros(kg.N_OUT)
    aftc_d = np.zeros(ka.N_DIAG)
    lpv_d = np.zeros(klpv.N_DIAG)
    nav = np.zeros(7)
    reached = np.zeros(pts.shape[0] + 1)
    dt_s = dt_ms / 1000.0
    n_rows = 0
    n_reached = 0
    probing = probe_rows.shape[0] > 0
    for _ in range(n_steps):
        t_s = step_index * dt_ms / 1000.0
        kp.nav_values(x, t_s, nav)
        row = rows[n_rows]
        _truth_row(x, t_s, rudder_s, thrust_s, row)
        if probing:
            pr = probe_rows[n_rows]
            pr[PR_F_HAT] = math.nan
            pr[PR_RUDDER_POSITION] = rudder_s[kp.AS_POSITION]
            pr[PR_RUDDER_OUTPUT] = rudder_s[kp.AS_OUTPUT]
            pr[PR_RUDDER_RATE_SAT] = rudder_s[kp.AS_RATE_SATURATED]
        n_rows += 1
        finite = True
        for i in range(7):
            if not math.isfinite(nav[i]):
                finite = False
        status = kf.FOLLOWING
        if not finite:  # GncPipeline.step: the last command held, nav_valid False
            row[STEERING], row[THROTTLE], row[TAU_R] = last_cmd[0], last_cmd[1], math.nan
        else:
            if heading_law == kg.ADAPTIVE_FTC:
                status = kg.aftc_gnc_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece,
                                          need, sradius, last_index, station_speed, station_p, law, law_p, look_p,
                                          switch_p, min_speed_mps, ctrl_p, pipe_s, fol_s, law_s, ctrl_s, aftc_p,
                                          aftc_s, aftc_d, det_p, det_s, nav[0], dt_s, nav[1], nav[2], nav[3], nav[4],
                                          nav[5], nav[6], o, reached)
                if probing and status != kf.FINISHED and status != kf.COASTING:
                    probe_rows[n_rows - 1, PR_F_HAT] = aftc_d[ka.D_F_HAT]
            elif heading_law == kg.LPV_FTC:
                status = kg.lpv_gnc_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece,
                                         need, sradius, last_index, station_speed, station_p, law, law_p, look_p,
                                         switch_p, min_speed_mps, ctrl_p, pipe_s, fol_s, law_s, lpv_p, lpv_kv,
                                         lpv_box, lpv_ko, lpv_s, lpv_d, lpv_det_p, lpv_det_s, lpv_rep_s, nav[0], dt_s,
                                         nav[1], nav[2], nav[3], nav[4], nav[5], nav[6], o, reached)
            elif heading_law == kg.SF_CONTROL:
                status = kg.sf_gnc_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece,
                                        need, sradius, last_index, station_speed, station_p, law, law_p, look_p,
                                        switch_p, min_speed_mps, ctrl_p, pipe_s, fol_s, law_s, ctrl_s, sf_p, sf_s,
                                        sf_d, nav[0], dt_s, nav[1], nav[2], nav[3], nav[4], nav[5], nav[6], o, reached)
                if sf_d[ksf.D_DIVERGED] != 0.0 and status != kf.FINISHED and status != kf.COASTING:
                    return n_rows, n_reached, step_index, False
            else:
                status = kg.gnc_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                                     sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                                     min_speed_mps, ctrl_p, pipe_s, fol_s, law_s, ctrl_s, nav[0], dt_s, nav[1],
                                     nav[2], nav[3], nav[4], nav[5], nav[6], o, reached)
        if probing:
            probe_rows[n_rows - 1, PR_DETECTED] = det_s[ka.DS_DETECTED] if heading_law == kg.ADAPTIVE_FTC else math.nan
        if finite:
            for i in range(int(o[kf.G_N_REACHED])):
                reached_log[n_reached, 0] = n_rows - 1
                reached_log[n_reached, 1] = reached[i]
                n_reached += 1
            if status == kf.FINISHED:
                row[STEERING], row[THROTTLE], row[TAU_R] = 0.0, 0.0, 0.0
                last_cmd[0], last_cmd[1] = 0.0, 0.0
                return n_rows, n_reached, step_index, True
            last_cmd[0], last_cmd[1] = o[kg.O_STEERING], o[kg.O_THROTTLE]
            row[STEERING], row[THROTTLE], row[TAU_R] = last_cmd[0], last_cmd[1], o[kg.O_TAU_R]
            if o[kf.G_ST_FINISHED] != 0.0:  # a held end reached: the run is complete (no guidance columns)
                return n_rows, n_reached, step_index, True
            row[PSI_D], row[XTRACK], row[GAMMA] = o[kf.G_PSI_D], o[kf.G_EPS], o[kf.G_GAMMA]
            row[LOOKAHEAD], row[BETA], row[TARGET] = o[kf.G_DELTA], o[kf.G_BETA], o[kf.G_TARGET]
        if dynamics == kp.DYNAMICS_LPV:
            kp.lpv_plant_step(vp, lp, payload, z, x, rudder_p, rudder_s, rudder_f, thrust_p, thrust_s, thrust_f,
                              current_ne, step_index, dt_ms, substeps, last_cmd[0], last_cmd[1], work)
        else:
            kp.plant_step(vp, x, rudder_p, rudder_s, rudder_f, thrust_p, thrust_s, thrust_f, current_ne, forces,
                          step_index, dt_ms, substeps, last_cmd[0], last_cmd[1], work)
        step_index += 1
    return n_rows, n_reached, step_index, False
