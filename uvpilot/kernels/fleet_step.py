"""One world period of many compiled USVs in one call: each boat's navigation, its GNC step
(:func:`uvpilot.kernels.gnc.gnc_step`), its trace row and its plant step
(:func:`uvpilot.kernels.usv_plant.plant_step`), boat after boat.

This is :func:`uvpilot.sitl.world.run_fleet`'s per-vehicle step of a route-flying boat
(``CompiledGncPipeline.step`` on ``CompiledUsv.nav()``, the USV's trace row, ``CompiledUsv.step``)
over stacked state: row ``b`` of every ``(B, ...)`` array is boat ``b``'s, and what differs in
length between boats (its route's points and pieces, its actuators' fault tables) is concatenated,
boat ``b``'s rows running from ``offsets[b]`` to ``offsets[b + 1]``. The boats do not interact
within a period (each decides on its own navigation), so stepping them one after the other is the
world's step, and each boat meets exactly the operations it meets alone.

A boat flies while ``active[b]`` (its route not finished); an idle boat gets the neutral command
and writes no row, as an inactive pipeline does. The waypoints reached go into ``reached_log`` as
(boat, path point, navigation time) rows; ``done_t[b]`` is set (from NaN) to the navigation time of
the step whose guidance first says finished (the route's end passed, or a held end reached).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import follower as kf
from uvpilot.kernels import gnc as kg
from uvpilot.kernels import usv_loop as kl
from uvpilot.kernels import usv_plant as kp
from uvpilot.kernels.jit import njit

__all__ = ["fleet_tick", "N_NAV"]

N_NAV = 7  # t, n, e, vn, ve, yaw, yaw rate: usv_plant.nav_values


@njit(cache=True)
def _decision(status: int, o: np.ndarray, row: np.ndarray) -> None:
    """``decision_columns(out.command, out.guidance, out.tau_r_nm)`` of a ``CompiledGncOutput`` (its target
    index is an int, so the column is ``float(int(...))``)."""
    row[kl.STEERING], row[kl.THROTTLE], row[kl.TAU_R] = o[kg.O_STEERING], o[kg.O_THROTTLE], o[kg.O_TAU_R]
    if status == kf.FOLLOWING:
        row[kl.PSI_D], row[kl.XTRACK], row[kl.GAMMA] = o[kf.G_PSI_D], o[kf.G_EPS], o[kf.G_GAMMA]
        row[kl.LOOKAHEAD], row[kl.BETA], row[kl.TARGET] = o[kf.G_DELTA], o[kf.G_BETA], float(int(o[kf.G_TARGET]))
    elif o[kf.G_ST_FINISHED] == 0.0:  # keeping station: the station's guidance (no cross-track, lookahead)
        row[kl.PSI_D], row[kl.XTRACK], row[kl.GAMMA] = o[kf.G_PSI_D], 0.0, o[kf.G_GAMMA]
        row[kl.LOOKAHEAD], row[kl.BETA], row[kl.TARGET] = 0.0, 0.0, float(int(o[kf.G_TARGET]))


@njit(cache=True)
def fleet_tick(kind: np.ndarray, point_off: np.ndarray, piece_off: np.ndarray, pts: np.ndarray, chords: np.ndarray,
               lengths: np.ndarray, coef: np.ndarray, radius: np.ndarray, target_of_piece: np.ndarray,
               speed_of_piece: np.ndarray, need: np.ndarray, sradius: np.ndarray, last_index: np.ndarray,
               station_speed: np.ndarray, station_p: np.ndarray, law: np.ndarray, law_p: np.ndarray,
               look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: np.ndarray, ctrl_p: np.ndarray,
               pipe_s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, ctrl_s: np.ndarray, out: np.ndarray,
               last_cmd: np.ndarray, active: np.ndarray, vp: np.ndarray, x: np.ndarray, rudder_p: np.ndarray,
               rudder_s: np.ndarray, rudder_off: np.ndarray, rudder_f: np.ndarray, thrust_p: np.ndarray,
               thrust_s: np.ndarray, thrust_off: np.ndarray, thrust_f: np.ndarray, current_ne: np.ndarray,
               substeps: np.ndarray, step_index: int, dt_ms: int, rows: np.ndarray, n_rows: np.ndarray,
               reached_log: np.ndarray, done_t: np.ndarray, gnc_steps: np.ndarray, nav_next: np.ndarray,
               positions_ned_m: np.ndarray, slots: np.ndarray, reached: np.ndarray, work: np.ndarray) -> int:
    """Advance every boat one period from ``step_index``; returns the rows written into ``reached_log``.

    Per boat: ``rows[b, n_rows[b]]`` gets its row (then ``n_rows[b]`` counts it); after its plant
    step, ``nav_next[b]`` holds its next navigation (what ``CompiledUsv.nav()`` then reports) and
    ``positions_ned_m[slots[b]]`` its position in the world's order (down 0, on the surface);
    ``gnc_steps[b]`` counts its GNC steps (a step on a non-finite navigation is none).
    ``reached`` (longer than any route's points) and ``work`` ((5, 6)) are scratch.
    """
    nav = np.zeros(N_NAV)
    no_forces = np.zeros((0, kp.N_DISTURBANCE_COLUMNS))  # a batch's boats have no disturbances (batch_refusal)
    dt_s = dt_ms / 1000.0
    t_s = step_index * dt_ms / 1000.0
    n_reached = 0
    for b in range(x.shape[0]):
        xb = x[b]
        rs, ts = rudder_s[b], thrust_s[b]
        steering, throttle = 0.0, 0.0  # an idle boat: ActuatorCommand.neutral()
        if active[b] != 0:
            kp.nav_values(xb, t_s, nav)
            row = rows[b, n_rows[b]]
            kl._truth_row(xb, t_s, rs, ts, row)
            n_rows[b] += 1
            finite = True
            for i in range(N_NAV):
                if not math.isfinite(nav[i]):
                    finite = False
            if not finite:  # CompiledGncPipeline.step: the last command held, no guidance
                steering, throttle = last_cmd[b, 0], last_cmd[b, 1]
                row[kl.STEERING], row[kl.THROTTLE], row[kl.TAU_R] = steering, throttle, math.nan
            else:
                p0, p1 = point_off[b], point_off[b + 1]
                q0, q1 = piece_off[b], piece_off[b + 1]
                o = out[b]
                gnc_steps[b] += 1
                status = kg.gnc_step(kind[b], pts[p0:p1], chords[q0:q1], lengths[q0:q1], coef[q0:q1], radius[p0:p1],
                                     target_of_piece[q0:q1], speed_of_piece[q0:q1], need[p0:p1], sradius[p0:p1],
                                     last_index[p0:p1], station_speed[p0:p1], station_p[b], law[b], law_p[b],
                                     look_p[b], switch_p[b], min_speed_mps[b], ctrl_p[b], pipe_s[b], fol_s[b],
                                     law_s[b], ctrl_s[b], nav[0], dt_s, nav[1], nav[2], nav[3], nav[4], nav[5],
                                     nav[6], o, reached)
                for i in range(int(o[kf.G_N_REACHED])):
                    reached_log[n_reached, 0] = b
                    reached_log[n_reached, 1] = reached[i]
                    reached_log[n_reached, 2] = nav[0]
                    n_reached += 1
                if status == kf.FINISHED:  # the route's end passed: neutral from now on, the pipeline idle
                    row[kl.STEERING], row[kl.THROTTLE], row[kl.TAU_R] = 0.0, 0.0, 0.0
                    active[b] = 0
                    finished = True
                else:
                    steering, throttle = o[kg.O_STEERING], o[kg.O_THROTTLE]
                    _decision(status, o, row)
                    finished = status != kf.FOLLOWING and o[kf.G_ST_FINISHED] != 0.0
                last_cmd[b, 0], last_cmd[b, 1] = steering, throttle
                if finished and math.isnan(done_t[b]):
                    done_t[b] = nav[0]
        kp.plant_step(vp[b], xb, rudder_p[b], rs, rudder_f[rudder_off[b]:rudder_off[b + 1]], thrust_p[b], ts,
                      thrust_f[thrust_off[b]:thrust_off[b + 1]], current_ne[b], no_forces, step_index, dt_ms,
                      substeps[b], steering, throttle, work)
        kp.nav_values(xb, (step_index + 1) * dt_ms / 1000.0, nav_next[b])
        k = slots[b]
        positions_ned_m[k, 0], positions_ned_m[k, 1], positions_ned_m[k, 2] = xb[0], xb[1], 0.0
    return n_reached
