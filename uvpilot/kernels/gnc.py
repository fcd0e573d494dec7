"""One USV GNC step of :meth:`uvpilot.vehicles.usv.pipeline.GncPipeline.step` with the los-heading law
(:func:`gnc_step`), the adaptive-ftc law (:func:`aftc_gnc_step`), a 4.4 law, lpv-ftc or lpv-lqr
(:func:`lpv_gnc_step`), or a 3.2 law, sf-controller-1..5 (:func:`sf_gnc_step`): the path follower
(:mod:`uvpilot.kernels.follower`), the speed override, the heading law and surge PI, and the
allocation, in one call.

Pipeline state ``s`` (``P_*``: the override of ``set_speed`` and the speed it was set on, NaN for
None), follower, law and controller states beside it; every output into ``o`` (``O_*``), the
follower's at the front (:mod:`uvpilot.kernels.follower`'s ``G_*``).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import adaptive_ftc as ka
from uvpilot.kernels import control as kc
from uvpilot.kernels import follower as kf
from uvpilot.kernels import lpv_ftc as kl
from uvpilot.kernels import sf_control as ksf
from uvpilot.kernels.jit import njit
# the layout (gnc_layout.py), read as gnc's by these kernels and by their callers
from uvpilot.kernels.gnc_layout import (  # noqa: F401
    pack_segments, views, ADAPTIVE_FTC, F_CHORDS, F_COEF, F_CTRL_P, F_LAST, F_LAW_P, F_LENGTHS, F_LOOK_P,
    F_MIN_SPEED, F_NEED, F_PTS, F_RADIUS, F_SEGMENTS, F_SPEED, F_SRADIUS, F_STATION_P, F_STATION_SPEED, F_SWITCH_P,
    F_TARGET, I_F, I_KIND, I_LAW, LOS_HEADING, LPV_FTC, N_OUT, N_STATE, O_CONTROL, O_STEERING, O_TAU_R, O_TAU_U,
    O_THROTTLE, P_OVERRIDE, P_OVERRIDE_BASE, P_PROGRAMMED, SF_CONTROL, S_SEGMENTS)

__all__ = ["gnc_step", "aftc_gnc_step", "lpv_gnc_step", "sf_gnc_step", "N_OUT"]


@njit(cache=True)
def _guide(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
           radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
           sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
           law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
           s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, t_s: float, dt_s: float, north_m: float,
           east_m: float, vn_mps: float, ve_mps: float, yaw_rad: float, o: np.ndarray,
           reached: np.ndarray) -> tuple[int, float]:
    """The follower's step and the speed override: (status, the speed to fly); on ``FINISHED`` and
    ``COASTING`` the command outputs are neutral and no control is to run."""
    status = kf.follow_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                            sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                            min_speed_mps, fol_s, law_s, t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad, o,
                            reached)
    if status == kf.FINISHED or status == kf.COASTING:
        if status == kf.COASTING:
            o[O_TAU_U] = o[O_TAU_R] = o[O_STEERING] = o[O_THROTTLE] = 0.0
        return status, 0.0
    programmed = o[kf.G_SPEED_CMD]
    speed_cmd = programmed
    if status == kf.FOLLOWING:
        # GncPipeline._update_override: an override ends when the programmed speed changes under it
        s[P_PROGRAMMED] = programmed
        if not math.isnan(s[P_OVERRIDE]):
            if math.isnan(s[P_OVERRIDE_BASE]):
                s[P_OVERRIDE_BASE] = programmed
            elif programmed != s[P_OVERRIDE_BASE]:
                s[P_OVERRIDE] = math.nan
                s[P_OVERRIDE_BASE] = math.nan
        speed_cmd = programmed if math.isnan(s[P_OVERRIDE]) else s[P_OVERRIDE]
    return status, speed_cmd


@njit(cache=True)
def _drive(ctrl_p: np.ndarray, ctrl_s: np.ndarray, dt_s: float, vn_mps: float, ve_mps: float, yaw_rad: float,
           speed_cmd: float, tau_r: float, o: np.ndarray) -> None:
    """The surge PI and the allocation of ``tau_r`` and its ``tau_u``, into ``o``."""
    surge = math.cos(yaw_rad) * vn_mps + math.sin(yaw_rad) * ve_mps  # NavState.surge_mps
    tau_u = kc.speed_step(ctrl_p, ctrl_s, dt_s, surge, speed_cmd, o[O_CONTROL:])
    steering, throttle = kc.allocate(ctrl_p, tau_u, tau_r)
    o[O_TAU_U] = tau_u
    o[O_TAU_R] = tau_r
    o[O_STEERING] = steering
    o[O_THROTTLE] = throttle


@njit(cache=True)
def gnc_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
             radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
             sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
             law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
             ctrl_p: np.ndarray, s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, ctrl_s: np.ndarray,
             t_s: float, dt_s: float, north_m: float, east_m: float, vn_mps: float, ve_mps: float,
             yaw_rad: float, yaw_rate_rad_s: float, o: np.ndarray, reached: np.ndarray) -> int:
    """Guidance, override, control and allocation of one step on a finite navigation state.

    Returns the follower's status; on ``FINISHED`` and ``COASTING`` no control ran (the command is
    neutral; coasting resets the controller, as no integral is carried across a coast).
    """
    status, speed_cmd = _guide(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                               sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                               min_speed_mps, s, fol_s, law_s, t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad,
                               o, reached)
    if status == kf.FINISHED:
        return status
    if status == kf.COASTING:
        kc.control_reset(ctrl_s)
        return status
    tau_r = kc.heading_step(ctrl_p, ctrl_s, dt_s, yaw_rad, yaw_rate_rad_s, o[kf.G_PSI_D], o[O_CONTROL:])
    _drive(ctrl_p, ctrl_s, dt_s, vn_mps, ve_mps, yaw_rad, speed_cmd, tau_r, o)
    return status


@njit(cache=True)
def aftc_gnc_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                  radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
                  sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
                  law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                  ctrl_p: np.ndarray, s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, ctrl_s: np.ndarray,
                  aftc_p: np.ndarray, aftc_s: np.ndarray, aftc_d: np.ndarray, det_p: np.ndarray, det_s: np.ndarray,
                  t_s: float, dt_s: float, north_m: float, east_m: float, vn_mps: float, ve_mps: float,
                  yaw_rad: float, yaw_rate_rad_s: float, o: np.ndarray, reached: np.ndarray) -> int:
    """:func:`gnc_step` with the adaptive-ftc heading law (:func:`uvpilot.kernels.adaptive_ftc.aftc_step`,
    diagnostics into ``aftc_d``) in place of the heading cascade, and the fault report's detection
    (:func:`uvpilot.kernels.adaptive_ftc.decider_step` on f_hat) after each step the law ran."""
    status, speed_cmd = _guide(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                               sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                               min_speed_mps, s, fol_s, law_s, t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad,
                               o, reached)
    if status == kf.FINISHED:
        return status
    if status == kf.COASTING:
        kc.control_reset(ctrl_s)
        ka.aftc_reset(aftc_p, aftc_s)
        return status
    tau_r = ka.aftc_step(aftc_p, aftc_s, dt_s, yaw_rad, yaw_rate_rad_s, o[kf.G_PSI_D], aftc_d)
    _drive(ctrl_p, ctrl_s, dt_s, vn_mps, ve_mps, yaw_rad, speed_cmd, tau_r, o)
    ka.decider_step(det_p, det_s, dt_s, aftc_d[ka.D_F_HAT])
    return status


@njit(cache=True)
def lpv_gnc_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                 radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
                 sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
                 law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                 ctrl_p: np.ndarray, s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, lpv_p: np.ndarray,
                 kv: np.ndarray, box: np.ndarray, ko: np.ndarray, lpv_s: np.ndarray, lpv_d: np.ndarray,
                 det_p: np.ndarray, det_s: np.ndarray, rep_s: np.ndarray, t_s: float, dt_s: float, north_m: float,
                 east_m: float, vn_mps: float, ve_mps: float, yaw_rad: float, yaw_rate_rad_s: float, o: np.ndarray,
                 reached: np.ndarray) -> int:
    """:func:`gnc_step` with a 4.4 law (:func:`uvpilot.kernels.lpv_ftc.lpv_step`, diagnostics into ``lpv_d``) in
    place of the heading cascade and the surge PI: it commands the surge force and the rudder; then the
    allocation, and the fault report's decisions on its two effectiveness estimates
    (:func:`uvpilot.kernels.lpv_ftc.report_step`) after each step the law ran."""
    status, speed_cmd = _guide(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                               sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                               min_speed_mps, s, fol_s, law_s, t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad,
                               o, reached)
    if status == kf.FINISHED:
        return status
    if status == kf.COASTING:
        kl.lpv_reset(lpv_p, lpv_s)
        return status
    surge = math.cos(yaw_rad) * vn_mps + math.sin(yaw_rad) * ve_mps  # NavState.surge_mps
    tau_u, tau_r = kl.lpv_step(lpv_p, kv, box, ko, lpv_s, dt_s, surge, yaw_rad, yaw_rate_rad_s, speed_cmd,
                               o[kf.G_PSI_D], lpv_d)
    steering, throttle = kc.allocate(ctrl_p, tau_u, tau_r)
    o[O_TAU_U] = tau_u
    o[O_TAU_R] = tau_r
    o[O_STEERING] = steering
    o[O_THROTTLE] = throttle
    kl.report_step(det_p, det_s, rep_s, dt_s, lpv_d)
    return status


@njit(cache=True)
def sf_gnc_step(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray,
                radius: np.ndarray, target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray,
                sradius: np.ndarray, last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray,
                law: int, law_p: np.ndarray, look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float,
                ctrl_p: np.ndarray, s: np.ndarray, fol_s: np.ndarray, law_s: np.ndarray, ctrl_s: np.ndarray,
                sf_p: np.ndarray, sf_s: np.ndarray, sf_d: np.ndarray, t_s: float, dt_s: float, north_m: float,
                east_m: float, vn_mps: float, ve_mps: float, yaw_rad: float, yaw_rate_rad_s: float, o: np.ndarray,
                reached: np.ndarray) -> int:
    """:func:`gnc_step` with a 3.2 law (:func:`uvpilot.kernels.sf_control.sf_step`, diagnostics into ``sf_d``) in
    place of the heading cascade: it steers from the cross-track error and the path angle (0 and the station's
    bearing while keeping station, as the reference's guidance output gives them); the surge PI as ever.
    A diverged correction gain (``sf_d[D_DIVERGED]``) returns before the surge PI and the allocation."""
    status, speed_cmd = _guide(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece, need,
                               sradius, last_index, station_speed, station_p, law, law_p, look_p, switch_p,
                               min_speed_mps, s, fol_s, law_s, t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad,
                               o, reached)
    if status == kf.FINISHED:
        return status
    if status == kf.COASTING:
        kc.control_reset(ctrl_s)
        ksf.sf_reset(sf_p, sf_s)
        return status
    xtrack = o[kf.G_EPS] if status == kf.FOLLOWING else 0.0
    tau_r = ksf.sf_step(sf_p, sf_s, dt_s, xtrack, o[kf.G_GAMMA], yaw_rad, yaw_rate_rad_s, vn_mps, ve_mps, sf_d)
    if sf_d[ksf.D_DIVERGED] != 0.0:
        return status
    _drive(ctrl_p, ctrl_s, dt_s, vn_mps, ve_mps, yaw_rad, speed_cmd, tau_r, o)
    return status


@njit(cache=True)
def _seg(f: np.ndarray, ints: np.ndarray, k: int) -> np.ndarray:
    return f[ints[I_F + k]:ints[I_F + k + 1]]


@njit(cache=True)
def gnc_step_packed(ints: np.ndarray, f: np.ndarray, s: np.ndarray, s_starts: np.ndarray, t_s: float, dt_s: float,
                    north_m: float, east_m: float, vn_mps: float, ve_mps: float, yaw_rad: float,
                    yaw_rate_rad_s: float, o: np.ndarray, reached: np.ndarray) -> int:
    """:func:`gnc_step` on its arrays packed end to end (``F_SEGMENTS`` into ``f``, ``S_SEGMENTS`` into
    ``s``): the same arithmetic on views of the same numbers, in five arrays instead of twenty-two, which
    is what a call from Python pays for (each array argument is checked at the call)."""
    pts = _seg(f, ints, F_PTS)
    chords = _seg(f, ints, F_CHORDS)
    coef = _seg(f, ints, F_COEF)
    return gnc_step(ints[I_KIND], pts.reshape((pts.size // 2, 2)), chords.reshape((chords.size // 2, 2)),
                    _seg(f, ints, F_LENGTHS), coef.reshape((coef.size // 8, 8)), _seg(f, ints, F_RADIUS),
                    _seg(f, ints, F_TARGET), _seg(f, ints, F_SPEED), _seg(f, ints, F_NEED),
                    _seg(f, ints, F_SRADIUS), _seg(f, ints, F_LAST), _seg(f, ints, F_STATION_SPEED),
                    _seg(f, ints, F_STATION_P), ints[I_LAW], _seg(f, ints, F_LAW_P), _seg(f, ints, F_LOOK_P),
                    _seg(f, ints, F_SWITCH_P), f[ints[I_F + F_MIN_SPEED]], _seg(f, ints, F_CTRL_P),
                    s[s_starts[0]:s_starts[1]], s[s_starts[1]:s_starts[2]], s[s_starts[2]:s_starts[3]],
                    s[s_starts[3]:s_starts[4]], t_s, dt_s, north_m, east_m, vn_mps, ve_mps, yaw_rad,
                    yaw_rate_rad_s, o, reached)
