"""Compile (or load from the cache) the kernels before a loop needs them: :func:`warm_kernels` (all),
or one process's share: :func:`warm_gnc_kernels` (a USV daemon's GNC step), :func:`warm_plant_kernels`
(a USV SITL's plant), :func:`warm_loop_kernel` (``uvpilot sim``'s whole USV run),
:func:`warm_fleet_kernels` (a world's batch and separations) and :func:`warm_fixedwing_kernels` (the
fixed-wing twin's).

A kernel is compiled on its first call; a daemon calls this while it starts, so its first GNC step
never waits on a compile. With a warm cache (:mod:`uvpilot.kernels.cache`) it loads in well under
a second; a cold one compiles for some seconds, which :func:`kernels_cached` lets a caller announce.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from uvpilot.kernels.cache import kernel_cache_dir

__all__ = ["warm_kernels", "warm_gnc_kernels", "warm_plant_kernels", "warm_loop_kernel", "warm_fleet_kernels",
           "warm_fixedwing_kernels", "kernels_cached"]


def kernels_cached() -> bool:
    """Whether the cache holds every kernel module's compiled code, newer than its source (a start
    will load, not compile). numba itself checks each function's source stamp; this is the quick
    look a caller needs to announce a compile."""
    import numba

    d = Path(numba.config.CACHE_DIR or kernel_cache_dir())
    if not d.is_dir():
        return False
    indexes = list(d.rglob("*.nbi"))
    for source in Path(__file__).parent.glob("*.py"):
        if source.stem in ("__init__", "cache", "warm"):
            continue
        own = [f.stat().st_mtime for f in indexes if f.name.startswith(source.stem + ".")]
        if not own or max(own) < source.stat().st_mtime:  # stale entries of removed functions linger
            return False
    return True


def warm_kernels() -> None:
    """Every kernel (``make install``, a test session): each runs on a small made-up route and vessel
    (a fraction of a millisecond once compiled).

    The types match the pipeline's and the plant's calls exactly (C-contiguous float64 arrays,
    Python ints and floats), so those calls find the compiled code.
    """
    warm_gnc_kernels()
    warm_plant_kernels()
    warm_loop_kernel()
    warm_fleet_kernels()
    warm_fixedwing_kernels()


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


def warm_gnc_kernels() -> None:
    """The GNC step (:func:`uvpilot.kernels.gnc.gnc_step`, and :func:`~uvpilot.kernels.gnc.gnc_step_packed`
    that the pipeline calls) of each path kind and law, and the resets a route start calls: what a daemon's
    compiled pipeline steps."""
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


def warm_plant_kernels() -> None:
    """The plant step and the navigation values (:mod:`uvpilot.kernels.usv_plant`): what a SITL's compiled
    USV steps."""
    from uvpilot.kernels import usv_plant as kp

    vp, act_p, act_s, faults, current, work = _vessel()
    x = np.zeros(kp.N_STATE)
    kp.plant_step(vp, x, act_p, act_s, faults, act_p.copy(), act_s.copy(), np.zeros((0, kp.N_FAULT_COLUMNS)), current,
                  0, 20, 2, 0.5, 0.5, work)
    kp.nav_values(x, 0.02, np.zeros(7))


def warm_loop_kernel() -> None:
    """The whole-run kernel (:func:`uvpilot.kernels.usv_loop.fly`) that ``uvpilot sim`` calls once."""
    from uvpilot.kernels import control as kc
    from uvpilot.kernels import follower as kf
    from uvpilot.kernels import gnc as kg
    from uvpilot.kernels import los as klos
    from uvpilot.kernels import usv_loop
    from uvpilot.kernels import usv_plant as kp
    from uvpilot.kernels.path import HERMITE

    (pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed, station_p,
     law_p, look_p, switch_p, ctrl_p) = _route()
    vp, act_p, act_s, faults, current, work = _vessel()
    rows = np.empty((3, len(usv_loop.COLUMNS)))
    reached_log = np.zeros((8, 2))
    usv_loop.fly(HERMITE, pts, chords, lengths, coef, radius, targets, speeds, need, sradius, last_index, station_speed,
                 station_p, klos.ALOS, law_p, look_p, switch_p, 0.05, ctrl_p, np.full(kg.N_STATE, math.nan),
                 np.zeros(kf.N_STATE), klos.law_state(), kc.control_state(),
                 np.zeros(2), vp, np.zeros(kp.N_STATE), act_p, act_s, faults, act_p.copy(), act_s.copy(), faults.copy(),
                 current, 0, 20, 2, 2, rows, reached_log, work)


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
