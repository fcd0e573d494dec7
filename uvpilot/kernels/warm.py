"""Compile (or load from the cache) the kernels before a loop needs them: :func:`warm_kernels` (all),
or one process's share: :func:`warm_gnc_kernels` (a USV daemon's GNC step), :func:`warm_plant_kernels`
(a USV SITL's plant), :func:`warm_loop_kernel` (``uvpilot sim``'s whole USV run),
:func:`warm_fleet_kernels` (a world's batch and separations), :func:`warm_fixedwing_kernels` (the
fixed-wing twin's step kernels), :func:`warm_fixedwing_loop_kernel` (``uvpilot sim``'s whole fixed-wing
run) and :func:`warm_quad_kernels` (the quadrotor's). A new kernel goes into the part of the process that
steps it (and so into :func:`warm_kernels`).

A kernel is compiled on its first call; a daemon calls this while it starts, so its first GNC step
never waits on a compile. With a warm cache (:mod:`uvpilot.kernels.cache`) it loads in well under
a second; a cold one compiles for some seconds, which :func:`part_cached` lets a caller announce.

:func:`warm_part` warms one part by name (:data:`PART_NAMES`) and then leaves a mark for it in the cache
directory, named for the kernels' sources (:func:`uvpilot.kernels.cache.kernel_sources_digest`):
:func:`part_cached` is whether that mark is there, so a process that steps only the fixed-wing kernels
is not told the cache is cold because the fleet's were never compiled.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np

from uvpilot.kernels import aot
from uvpilot.kernels.cache import IDLE_DAYS, kernel_cache_dir, kernel_sources_digest, remove_idle_kernel_dirs

__all__ = ["AHEAD_OF_TIME", "PART_NAMES", "warm_kernels", "warm_part", "part_cached", "warm_gnc_kernels",
           "warm_plant_kernels", "warm_loop_kernel", "warm_fleet_kernels", "warm_fixedwing_kernels",
           "warm_fixedwing_loop_kernel", "warm_quad_kernels", "kernels_cached", "kernels_loaded"]

_log = logging.getLogger(__name__)


def kernels_loaded() -> bool:
    """Whether this process has already compiled or loaded the loops' entry kernels (numba keeps them per
    process), so a second warm-up has nothing to do."""
    from uvpilot.kernels import gnc as kg
    from uvpilot.kernels import usv_loop
    from uvpilot.kernels import usv_plant as kp

    entries = (kg.gnc_step, kg.aftc_gnc_step, kg.lpv_gnc_step, kg.sf_gnc_step, kp.plant_step, kp.lpv_plant_step, kp.nav_values,
               usv_loop.fly)
    return all(getattr(k, "signatures", None) for k in entries)


def _mark(part: str) -> Path:
    from uvpilot.kernels.cache_locator import KernelCacheLocator

    directory = Path(KernelCacheLocator.directory or kernel_cache_dir())
    return directory / f"warmed-{part}-{kernel_sources_digest()}"


def part_cached(part: str) -> bool:
    """Whether ``part``'s kernels (:data:`PART_NAMES`) were warmed into numba's cache directory from these
    sources (its warm-up will load, not compile): the mark :func:`warm_part` leaves, and for a part of
    :data:`AHEAD_OF_TIME` its extension built (or its build failed: :func:`uvpilot.kernels.aot.settled`).
    numba itself still checks each function when it loads it; this is the quick look a caller needs to
    announce a compile."""
    if part in AHEAD_OF_TIME:
        if not aot.settled(AHEAD_OF_TIME[part]):
            return False
    return _mark(part).is_file()


def kernels_cached() -> bool:
    """Whether every part's kernels are in the cache (:func:`part_cached`)."""
    return all(part_cached(part) for part in PART_NAMES)


def warm_part(part: str) -> None:
    """Compile or load ``part``'s kernels (a name of :data:`PART_NAMES`), build them ahead of time when
    :data:`AHEAD_OF_TIME` names the part (:func:`uvpilot.kernels.aot.build`; nothing when built), then
    mark them warm (a mark already there is touched: its time is the part's last use). The first part
    warmed into a new directory also removes other versions' directories no process has used for a while
    (:func:`uvpilot.kernels.cache.remove_idle_kernel_dirs`)."""
    if part not in _PARTS:
        raise ValueError(f"kernel part must be one of {', '.join(PART_NAMES)}, got {part!r}")
    mark = _mark(part)
    new_directory = not mark.parent.is_dir() or not any(mark.parent.glob("warmed-*"))
    _PARTS[part]()
    if part in AHEAD_OF_TIME:  # from the signatures just warmed, once per version of the sources
        aot.build(AHEAD_OF_TIME[part])
    try:
        mark.parent.mkdir(parents=True, exist_ok=True)
        mark.touch()
    except OSError:  # a cache directory this user cannot write: numba could not keep the code either
        return
    if new_directory:
        for gone in remove_idle_kernel_dirs(mark.parent, time.time()):
            _log.info("removed %s: the compiled kernels of another uvpilot version, unused for %g days",
                      gone, IDLE_DAYS)


def warm_kernels() -> None:
    """Every part's kernels (``make install``, a test session), each marked warm (:func:`warm_part`).

    Each kernel runs on a small made-up route and vessel (a fraction of a millisecond once compiled).
    The types match the pipeline's and the plant's calls exactly (C-contiguous float64 arrays, Python
    ints and floats), so those calls find the compiled code.
    """
    for part in PART_NAMES:
        warm_part(part)


def _route() -> tuple:
    """A made-up two-leg route and the pipeline's parameter arrays, as the pipeline packs them:
    (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed,
    station_p, law_p, look_p, switch_p, ctrl_p)."""
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    chords = np.array(np.diff(pts, axis=0), order="C")
    lengths = np.hypot(chords[:, 0], chords[:, 1])
    coef = np.zeros((2, 8))
    coef[:, 0:2], coef[:, 2:4] = pts[:-1], chords
    radius = np.full(3, math.nan)
    need = np.array([0.0, 0.0, math.inf])
    sradius = np.full(3, 3.0)
    last_index = np.array([-1.0, 0.0, 1.0])
    station_speed = np.ones(3)
    station_p = np.array([0.5, 0.5])
    targets = np.array([0.0, 1.0])
    speeds = np.array([1.0, 1.0])
    law_p = np.array([0.2, 100.0, 2.1, -0.3, 0.3])
    look_p = np.array([1.0, 4.0, 2.0, 6.0, 4.0, 1.0])
    switch_p = np.array([0.0, 2.0, 3.0])
    ctrl_p = np.array([1.0, 1.0, 0.1, 1.0, 0.1, 0.8, 0.2, 1.0, 10.0, 5.0, 0.5, 10.0, -5.0, 10.0, 1.0, -0.5, 0.5,
                       -5.0, 10.0])
    return (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p,
            law_p, look_p, switch_p, ctrl_p)


def _vessel() -> tuple:
    """A made-up vessel and world as the plant packs them: (vp, act_p, act_s, faults, current, work)."""
    from uvpilot.kernels import usv_plant as kp

    vp = np.array([10.0, 20.0, 1.0, 5.0, 10.0, 1.0, 1.0, -0.5, 0.5, -5.0, 10.0])
    act_p = np.array([-0.5, 0.5, 5.0, 5.0, 1.0])
    act_s = np.zeros(kp.N_ACTUATOR_STATE)
    faults = np.zeros((1, kp.N_FAULT_COLUMNS))
    faults[0, kp.FAULT_KIND], faults[0, kp.FAULT_END], faults[0, kp.FAULT_VALUE] = kp.LOE, math.inf, 0.5
    return vp, act_p, act_s, faults, np.array([0.1, 0.2]), np.zeros((5, kp.N_STATE))


def _lpv() -> tuple:
    """A made-up LPV vessel (its parameters, payload table and extra state), as the LPV plant packs them."""
    from uvpilot.kernels import usv_plant as kp

    lp = np.array([2.0, 2.76, 0.7225, 1.9, 0.046, 1.6272])
    payload = np.array([[-math.inf, 23.8], [1.0, 30.0]])
    return lp, payload, np.zeros(kp.N_LPV_STATE)


def _aftc() -> tuple:
    """The adaptive-ftc law's made-up parameters and reset states, and its fault decider's: (aftc_p, aftc_s,
    det_p, det_s)."""
    from uvpilot.kernels import adaptive_ftc as ka

    aftc_p = np.array([1.0, 2.0, 1.0, 1.0, 2.0, 1.0, 1.0, 0.5, 10.0, 1.0, 0.02, 0.0, 0.98, 1e-4, 0.01, 0.1, 0.2, 0.3,
                       30.0, 0.3, -0.5, 0.5, 0.0, 0.02])
    aftc_s = ka.aftc_state()
    ka.aftc_reset(aftc_p, aftc_s)
    det_p = np.array([0.0, 0.5, 0.25, 0.1, 1.0])
    det_s = ka.decider_state()
    ka.decider_reset(det_s)
    return aftc_p, aftc_s, det_p, det_s


def _lpv_law() -> tuple:
    """A 4.4 law's made-up parameters, gains (eight vertices over a box of three, and one fixed), observer gains,
    reset state and fault report: (lpv_p, ((kv, box), ...), ko, lpv_s, det_p, det_s, rep_s)."""
    from uvpilot.kernels import lpv_ftc as kl

    lpv_p = np.zeros(kl.N_PARAMS)
    lpv_p[:kl.L_OB_T] = [2.0, 0.5, 0.7, 2.0, 1.6, 2.0, 1.0, 1e5, 1e7, 23.8, 2.0, 2.76, 1.9, 0.046, 1.6, 23.8, 80.0,
                         5.0, 1.0, 1e4, 1e4, 0.02, 50.0, 1e-4, 0.05, 1.0]
    lpv_p[kl.L_OB_T:kl.L_OB_T + 9] = np.eye(3).ravel()
    lpv_p[kl.L_OB_BOX_LO:] = [0.0122, 23.8, 0.5, 0.0389, 80.0, 1.0]
    laws = ((np.full((8, 2, 5), -0.1), lpv_p[kl.L_OB_BOX_LO:].copy()), (np.full((1, 2, 5), -0.1), np.zeros(0)))
    lpv_s = kl.lpv_state()
    kl.lpv_reset(lpv_p, lpv_s)
    det_s, rep_s = kl.report_state()
    det_p = np.array([[1.0, 1.0, 0.25, 0.1, 1.0], [1.0, 1.0, 0.25, 0.1, 1.0]])
    return lpv_p, laws, np.zeros((8, 3, 3)), lpv_s, det_p, det_s, rep_s


def _sf_law() -> tuple:
    """A 3.2 law's made-up parameters (constrained, with the time-varying observer and the QP) and reset state:
    (sf_p, sf_s)."""
    from uvpilot.kernels import sf_control as ksf

    p = np.zeros(ksf.N_PARAMS)
    p[:ksf.SM_K] = [0.02, 0.6, 0.35, 0.12, 1.0, 1.0, 1.0, 1.0, 1.0, 1.6, 1.0, 1.0, 0.35, -0.6, 0.6, 1.0, 0.1, 0.2,
                    1e4, 0.35, 0.05, 0.6, 0.35, 1.0, 1.0, 5.0]
    p[ksf.SM_K:ksf.SM_K + 6] = [0.1, -1.0, -2.0, -1.0, -0.5, 0.0]
    for off, m in ((ksf.SM_PHI, np.eye(6)), (ksf.SM_GAM, 0.02 * np.eye(6)), (ksf.SM_L, -np.eye(6)),
                   (ksf.SM_AL, -2.0 * np.eye(6))):
        p[off:off + 36] = m.ravel()
    p[ksf.SM_B + 5] = 1.0
    p[ksf.SM_G + 6], p[ksf.SM_G + 9] = 1.0, 1.0
    p[ksf.SM_H + 3], p[ksf.SM_H + 10] = 0.25, 0.25
    p[ksf.SM_GAMMA], p[ksf.SM_GAMMA + 3] = 1.0, 1.0
    p[ksf.SM_LO:ksf.SM_LO + 2], p[ksf.SM_HI:ksf.SM_HI + 2] = -0.5, 0.5
    p[ksf.SM_S_PHI + 3] = 1.0
    s = ksf.sf_state()
    ksf.sf_reset(p, s)
    return p, s


def warm_gnc_kernels() -> None:
    """The GNC step (:func:`uvpilot.kernels.gnc.gnc_step`, and :func:`~uvpilot.kernels.gnc.gnc_step_packed`
    that the pipeline calls) of each path kind and law, the adaptive-ftc step
    (:func:`~uvpilot.kernels.gnc.aftc_gnc_step`), the 4.4 laws' step (:func:`~uvpilot.kernels.gnc.lpv_gnc_step`,
    scheduled and fixed gain), the 3.2 laws' step (:func:`~uvpilot.kernels.gnc.sf_gnc_step`) and the resets a route
    start calls: what a daemon's compiled pipeline steps."""
    from uvpilot.kernels import control as kc
    from uvpilot.kernels import follower as kf
    from uvpilot.kernels import gnc as kg
    from uvpilot.kernels import los as klos
    from uvpilot.kernels.path import HERMITE, STRAIGHT

    (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p,
     law_p, look_p, switch_p, ctrl_p) = _route()
    reached = np.zeros(4)
    for kind in (STRAIGHT, HERMITE):
        for law in (klos.LOS, klos.ILOS, klos.ALOS):
            pipe_s = np.full(kg.N_STATE, math.nan)
            fol_s = np.zeros(kf.N_STATE)
            law_s = klos.law_state()
            ctrl_s = kc.control_state()
            klos.law_reset(law_p, law_s)
            kc.control_reset(ctrl_s)
            out = np.zeros(kg.N_OUT)
            for north_m in (1.0, 12.0):
                kg.gnc_step(kind, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index,
                            station_speed, station_p, law, law_p, look_p, switch_p, 0.05, ctrl_p, pipe_s, fol_s,
                            law_s, ctrl_s, 0.02, 0.02, north_m, 0.5, 1.0, 0.1, 0.1, 0.0, out, reached)
            floats, starts = kg.pack_segments([pts, chords, lengths, coef, radius, targets, speeds, need, sradius,
                                               last_index, station_speed, station_p, law_p, look_p, switch_p, ctrl_p,
                                               np.array([0.05])])
            ints = np.concatenate([np.array([kind, law], dtype=np.int64), starts])
            states, state_starts = kg.pack_segments([pipe_s, fol_s, law_s, ctrl_s])
            kg.gnc_step_packed(ints, floats, states, state_starts, 0.04, 0.02, 1.0, 0.5, 1.0, 0.1, 0.1, 0.0, out,
                               reached)
    from uvpilot.kernels import adaptive_ftc as ka

    aftc_p, aftc_s, det_p, det_s = _aftc()
    out = np.zeros(kg.N_OUT)
    kg.aftc_gnc_step(HERMITE, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index,
                     station_speed, station_p, klos.ALOS, law_p, look_p, switch_p, 0.05, ctrl_p,
                     np.full(kg.N_STATE, math.nan), np.zeros(kf.N_STATE), klos.law_state(), kc.control_state(), aftc_p,
                     aftc_s, np.zeros(ka.N_DIAG), det_p, det_s, 0.02, 0.02, 1.0, 0.5, 1.0, 0.1, 0.1, 0.0, out, reached)
    from uvpilot.kernels import lpv_ftc as kl

    lpv_p, laws, ko, lpv_s, det_p2, det_s2, rep_s = _lpv_law()
    for kv, box in laws:
        kg.lpv_gnc_step(HERMITE, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index,
                        station_speed, station_p, klos.ALOS, law_p, look_p, switch_p, 0.05, ctrl_p,
                        np.full(kg.N_STATE, math.nan), np.zeros(kf.N_STATE), klos.law_state(), lpv_p, kv, box, ko,
                        lpv_s.copy(), np.zeros(kl.N_DIAG), det_p2, det_s2.copy(), rep_s.copy(), 0.02, 0.02, 1.0, 0.5,
                        1.0, 0.1, 0.1, 0.0, out, reached)
    kl.report_reset(det_s2, rep_s)
    from uvpilot.kernels import sf_control as ksf

    sf_p, sf_s = _sf_law()
    for _ in range(2):  # the second step runs the observer's propagation and (75)
        kg.sf_gnc_step(HERMITE, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index,
                       station_speed, station_p, klos.ALOS, law_p, look_p, switch_p, 0.05, ctrl_p,
                       np.full(kg.N_STATE, math.nan), np.zeros(kf.N_STATE), klos.law_state(), kc.control_state(), sf_p,
                       sf_s, np.zeros(ksf.N_DIAG), 0.02, 0.02, 1.0, 0.5, 1.0, 0.1, 0.1, 0.0, out, reached)


def warm_plant_kernels() -> None:
    """The plant steps (3-DOF and LPV), the navigation values and the LPV helpers
    (:mod:`uvpilot.kernels.usv_plant`): what a SITL's compiled USV steps."""
    from uvpilot.kernels import usv_plant as kp

    vp, act_p, act_s, faults, current, work = _vessel()
    x = np.zeros(kp.N_STATE)
    forces = np.array([[1.0, -0.4, 0.0, 0.0, math.inf, 20.0], [2.0, 0.1, 0.5, 0.0, 1.0, 5.0]])  # sway, yaw sine
    kp.plant_step(vp, x, act_p, act_s, faults, act_p.copy(), act_s.copy(), np.zeros((0, kp.N_FAULT_COLUMNS)), current,
                  forces, 0, 20, 2, 0.5, 0.5, work)
    kp.nav_values(x, 0.02, np.zeros(7))
    lp, payload, z = _lpv()
    kp.lpv_plant_step(vp, lp, payload, z, x, act_p, act_s, faults, act_p.copy(), act_s.copy(), faults.copy(), current,
                      0, 20, 2, 0.5, 0.5, work)
    kp.lpv_sync(z, current, x)
    kp.mass_at(payload, 0.5)


def warm_loop_kernel() -> None:
    """The whole-run kernel (:func:`uvpilot.kernels.usv_loop.fly`) that ``uvpilot sim`` calls once, for each
    heading law and plant it flies (the 3.2 laws on the 3-DOF plant), with and without probe rows."""
    from uvpilot.kernels import control as kc
    from uvpilot.kernels import follower as kf
    from uvpilot.kernels import gnc as kg
    from uvpilot.kernels import los as klos
    from uvpilot.kernels import usv_loop
    from uvpilot.kernels import sf_control as ksf
    from uvpilot.kernels import usv_plant as kp
    from uvpilot.kernels.path import HERMITE

    (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p,
     law_p, look_p, switch_p, ctrl_p) = _route()
    vp, act_p, act_s, faults, current, work = _vessel()
    lp, payload, z = _lpv()
    aftc_p, aftc_s, det_p, det_s = _aftc()
    lpv_p, laws, ko, lpv_s, det_p2, det_s2, rep_s = _lpv_law()
    sf_p, sf_s = _sf_law()
    for heading_law, dynamics in ((kg.LOS_HEADING, kp.DYNAMICS_3DOF), (kg.ADAPTIVE_FTC, kp.DYNAMICS_LPV),
                                  (kg.LPV_FTC, kp.DYNAMICS_LPV), (kg.SF_CONTROL, kp.DYNAMICS_3DOF)):
        rows = np.empty((3, len(usv_loop.COLUMNS)))
        for probe_rows in (np.empty((3, len(usv_loop.PROBE_COLUMNS))), np.empty((0, len(usv_loop.PROBE_COLUMNS)))):
            reached_log = np.zeros((8, 2))
            usv_loop.fly(HERMITE, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index,
                         station_speed, station_p, klos.ALOS, law_p, look_p, switch_p, 0.05, ctrl_p,
                         np.full(kg.N_STATE, math.nan), np.zeros(kf.N_STATE), klos.law_state(), kc.control_state(),
                         heading_law, aftc_p, aftc_s.copy(), det_p, det_s.copy(), lpv_p, laws[0][0], laws[0][1], ko,
                         lpv_s.copy(), det_p2, det_s2.copy(), rep_s.copy(), sf_p, sf_s.copy(), np.zeros(ksf.N_DIAG),
                         np.zeros(2), dynamics, vp, lp,
                         payload, z.copy(), np.zeros(kp.N_STATE), act_p, act_s.copy(), faults.copy(), act_p.copy(),
                         act_s.copy(), faults.copy(), current, np.zeros((0, kp.N_DISTURBANCE_COLUMNS)), 0, 20, 2, 2,
                         rows, probe_rows, reached_log, work)


def warm_fleet_kernels() -> None:
    """A world's compiled separations and one boat of its batch (:mod:`uvpilot.kernels.fleet_separation`,
    :func:`uvpilot.kernels.fleet_step.fleet_tick`, as :mod:`uvpilot.vehicles.usv.fleet_batch` calls it)."""
    from uvpilot.kernels import control as kc
    from uvpilot.kernels import fleet_separation, fleet_step
    from uvpilot.kernels import follower as kf
    from uvpilot.kernels import gnc as kg
    from uvpilot.kernels import los as klos
    from uvpilot.kernels import usv_loop
    from uvpilot.kernels import usv_plant as kp
    from uvpilot.kernels.path import HERMITE

    (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p,
     law_p, look_p, switch_p, ctrl_p) = _route()
    vp, act_p, act_s, faults, current, work = _vessel()
    reached = np.zeros(4)
    positions = np.zeros((2, 3))
    fleet_separation.closest_pair(positions)
    fleet_separation.closest_to_obstacle(positions, 1.0, 1.0, 0.5)
    # one boat of a world's batch (uvpilot.vehicles.usv.fleet_batch), on the route above
    i64 = np.int64
    fleet_step.fleet_tick(
        np.array([HERMITE], dtype=i64), np.array([0, 3], dtype=i64), np.array([0, 2], dtype=i64), pts, chords, lengths,
        coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p[None], np.array([klos.ALOS]),
        law_p[None], look_p[None], switch_p[None], np.array([0.05]), ctrl_p[None],
        np.full((1, kg.N_STATE), math.nan), np.zeros((1, kf.N_STATE)), klos.law_state()[None],
        kc.control_state()[None], np.zeros((1, kg.N_OUT)), np.zeros((1, 2)), np.ones(1, dtype=i64), vp[None],
        np.zeros((1, kp.N_STATE)), act_p[None], act_s[None].copy(), np.array([0, 1], dtype=i64), faults.copy(),
        act_p[None], act_s[None].copy(), np.array([0, 0], dtype=i64), np.zeros((0, kp.N_FAULT_COLUMNS)), current[None],
        np.array([2], dtype=i64), 0, 20, np.empty((1, 2, len(usv_loop.COLUMNS))), np.zeros(1, dtype=i64),
        np.zeros((8, 3)), np.full(1, math.nan), np.zeros(1, dtype=i64), np.zeros((1, fleet_step.N_NAV)),
        np.zeros((1, 3)), np.zeros(1, dtype=i64), reached, work)


def warm_fixedwing_kernels() -> None:
    """The compiled fixed-wing twin's kernels (guidance, plant, fw-lqr, fw-mrac): each module's own ``warm()``."""
    from uvpilot.kernels import fw_guidance, fw_lqr, fw_mrac, fw_plant

    fw_guidance.warm()
    fw_plant.warm()
    fw_lqr.warm()
    fw_mrac.warm()


def warm_fixedwing_loop_kernel() -> None:
    """The fixed-wing whole-run kernel (:func:`uvpilot.kernels.fw_loop.fly`) that ``uvpilot sim`` calls once,
    with each inner law (:func:`uvpilot.kernels.fw_loop.warm`): a daemon or a SITL never steps it."""
    from uvpilot.kernels import fw_loop

    fw_loop.warm()


def warm_quad_kernels() -> None:
    """The compiled quadrotor's kernels (:func:`_warm_quad`)."""
    from uvpilot.kernels import usv_plant as kp

    _warm_quad(kp)


def _warm_quad(kp: object) -> None:
    """The quadrotor's kernels on a made-up airframe, route and 0.5 s of flight, for the gains as they come
    from the designs (C-ordered: :func:`uvpilot.control.synthesis._frozen`)."""
    from uvpilot.kernels import quad_control as qc
    from uvpilot.kernels import quad_fuzzy as qz
    from uvpilot.kernels import quad_loop as ql
    from uvpilot.kernels import quad_plant as qp
    from uvpilot.kernels import quad_reference as qr

    p = np.array([1.4, 9.81, 0.03, 0.03, 0.04, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.0, 0.05, math.inf, 0.7, 0.5,
                  0.5, 1e-9, 100.0, 0.0343, 15.0, 0.2, 0.02])
    mixer = np.eye(4)
    motor_p = np.array([0.0, 5.0, 15.0, 1500.0, 5.0])
    motor_s = np.zeros((4, kp.N_ACTUATOR_STATE))  # type: ignore[attr-defined]
    faults = np.zeros((0, kp.N_FAULT_COLUMNS))  # type: ignore[attr-defined]
    rows4 = np.zeros(5)
    battery = np.array([qp.B_NONE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    payload = np.zeros((0, 2))
    forces = np.zeros((0, 5))
    work = np.zeros((qp.N_WORK, 12))
    qp.effectiveness(battery, 0.0)
    qp.mass_kg(p, payload, 0.0)
    lp = np.array([0.0, 0.05, math.inf, 100.0, 0.0343, 0.2, 0.02, 15.0])
    C = np.zeros((4, 12))
    pts = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0]])
    one = np.ones(2)
    rp = np.array([2.0, 0.5, 0.03, 1.0, math.nan])
    go = np.zeros(qr.N_GUIDANCE)
    qr.carrot_step(pts, one, one, one, np.zeros(2), rp, qr.carrot_state(0, 0.0, False, 0.0, False, np.zeros(3),
                                                                         np.zeros(3), 0.0), 0.01, np.zeros(3), go)
    from uvpilot.kernels import quad_fault_decision as qd

    dp, ds = np.array([0.25, 0.1, 1.0, 0.0, 0.0, 0.0, 0.0, 0.05, 0.05, 0.05, 0.05]), np.zeros(13)
    ds[12] = -1.0
    qd.decide(dp, ds, 0.01, np.zeros(4))
    for law, width in ((ql.BASELINE, 16), (ql.NORMAL, 20), (ql.AFTC, 20), (ql.LPV, 16), (ql.FUZZY, 16)):
        K = np.zeros((4, width))
        fz = qz.placeholders()
        ax = (np.zeros((4, 20)), np.zeros((4, 4)), np.eye(20), np.zeros((20, 12)), np.zeros((20, 4)),
              np.concatenate([np.full(4, 1e-4), np.zeros(4), np.full(4, -0.01), np.full(4, 0.05)]), np.zeros(4),
              np.zeros(20), np.zeros(2), np.zeros(20))
        out, diag = np.zeros(qc.N_OUT), np.zeros(qc.N_LPV_DIAG)
        x, r = np.zeros(12), np.zeros(4)
        if law == ql.BASELINE:
            qc.baseline_step(lp, K, C, np.zeros(4), np.zeros(4), np.zeros(4), x, r, 0.01, out, diag)
        elif law == ql.NORMAL:
            qc.normal_step(lp, K, C, np.zeros(4), np.zeros(4), np.zeros(4), x, r, 0.01, out, diag)
        elif law == ql.AFTC:
            qc.aftc_step(lp, K, C, *ax, np.zeros(4), np.zeros(4), np.zeros(4), x, r, 0.01, out, diag)
            ax[8][:] = 0.0
        elif law == ql.FUZZY:
            fz = _quad_fuzzy(qz)
            qz.fuzzy_step(lp, K, C, np.zeros(4), np.zeros(4), np.zeros(4), *fz, x, r, 0.01, out,
                          np.zeros(qz.N_DIAG))
            fz = _quad_fuzzy(qz)
        else:
            ax = (np.eye(18), np.zeros((18, 18)), np.zeros((18, 6)), np.zeros((18, 4)), ax[4],
                  np.array([30.0, 0.03, 0.03]), np.zeros(18), np.zeros(6), np.zeros(4), np.zeros(20))
            qc.lpv_step(lp, K, C, ax[0], ax[1], ax[2], ax[3], ax[5], ax[6], ax[7], np.zeros(4), np.zeros(4), x, r,
                        0.01, out, diag)
        ps = qp.plant_state()
        ps[qp.P_X + 2] = 1.0
        qp.plant_step(p, mixer, motor_p, motor_s, faults, rows4, battery, payload, forces, ps, 0.03, 0.03, 0.03,
                      0.03, 0.01, work)
        cs = qr.carrot_state(0, 0.0, False, 0.0, False, np.zeros(3), np.zeros(3), 0.0)
        rows = np.empty((51, len(ql.COLUMNS)))
        ql.fly(pts, one, one, one, np.zeros(2), False, rp, cs, law, lp, K, C, np.zeros(4), np.zeros(4),
               np.zeros(4), np.zeros(4), ax, fz, law == ql.AFTC, dp, ds, np.zeros(9), p, mixer, motor_p, motor_s,
               faults, rows4, battery, payload, forces, ps, 0, 10, np.zeros(ql.N_NAV), np.zeros((51, 12)), 0.01,
               np.array([-1.0, 0.0]), 50, rows, np.zeros((51, 2)))


def _quad_fuzzy(qz: object) -> tuple:
    """quad-fuzzy's arrays after the PWM (:func:`uvpilot.kernels.quad_fuzzy.fuzzy_step`), made up: the default
    membership, a unit covariance and gain blocks."""
    from uvpilot.control.fuzzy_gain import default_membership

    fp = np.array([0.5, 0.5, 0.5, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 5.0, 1e-3, 1e-7, 0.1, 5.0, 0.02, 1.0,
                   2.0, 0.5, 1.0])
    theta = np.tile(default_membership(), (3, 1))
    return (np.zeros((4, 16)), np.zeros((4, 16)), np.eye(4), np.zeros((4, 12)), np.eye(16),
            np.zeros((16, 4)), fp, qz.rule_consequents(), np.array([0.0, 1.0, 1.0, 1.0]),  # type: ignore[attr-defined]
            theta, theta.copy(), np.tile(np.eye(42), (3, 1, 1)), np.zeros(4), np.zeros(4), np.zeros(16))


#: the parts whose entry kernels are also built ahead of time when warmed (every daemon's and SITL's):
#: part -> :data:`uvpilot.kernels.aot.PARTS`
AHEAD_OF_TIME = {"gnc": "usv-gnc", "plant": "usv-plant", "fixedwing": "fixedwing", "quadrotor": "quadrotor"}

#: what each kind of process steps -> its warm-up: a USV daemon's pipeline ``gnc``, a USV SITL's plant
#: ``plant``, ``uvpilot sim``'s whole USV run ``loop``, a world's batch ``fleet``, the fixed-wing's step
#: kernels ``fixedwing`` and whole run ``fixedwing-loop``, the quadrotor's ``quadrotor``
_PARTS = {"gnc": warm_gnc_kernels, "plant": warm_plant_kernels, "loop": warm_loop_kernel,
          "fleet": warm_fleet_kernels, "fixedwing": warm_fixedwing_kernels,
          "fixedwing-loop": warm_fixedwing_loop_kernel, "quadrotor": warm_quad_kernels}
PART_NAMES = tuple(_PARTS)
