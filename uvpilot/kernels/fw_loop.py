"""A whole in-process fixed-wing run in one compiled call: :func:`fly` (``uvpilot sim`` of a fixed-wing mission).

Each step is :func:`uvpilot.sitl.inprocess._lockstep`'s with
:class:`uvpilot.vehicles.fixedwing.compiled_pipeline.CompiledFixedWingPipeline` and
:class:`uvpilot.vehicles.fixedwing.compiled_plant.CompiledFixedWing`: the navigation (float32, as on the
wire: :func:`uvpilot.kernels.fw_plant.nav_values`), the LOS waypoint guidance
(:func:`uvpilot.kernels.fw_guidance.guidance_step`), the pipeline's few lines around it (the loiter
circle's course about a point held or the last waypoint, the leg's speed within the airframe's band, the
altitude held from the first step), the inner law (``fw-lqr``: :func:`uvpilot.kernels.fw_lqr.lqr_step`;
``fw-mrac``/``fw-mrac-classic``: :func:`uvpilot.kernels.fw_mrac.mrac_step`), the trace row (the truth,
then the decision: :data:`COLUMNS`), then the plant's step (:func:`uvpilot.kernels.fw_plant.plant_step`;
the surface faults are rows of its table, their onsets in simulated time, so none needs Python).

The run stops where the reference's does: the guidance finished (the last waypoint passed, or a held
route end reached: after that step's row), a crash (below the ground or out of the envelope: a last
truth row, and the crash code for the caller's message), or ``n_steps``. Every state array is advanced
in place, so the pipeline and the plant stand where the run ended; the pipeline's own numbers are
``pipe_s`` (the ``P_*`` indices).
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels import follower as kf
from uvpilot.kernels import fw_lqr as kl
from uvpilot.kernels import fw_mrac as km
from uvpilot.kernels import fw_plant as kp
from uvpilot.kernels.fw_guidance import guidance_step
from uvpilot.kernels.jit import njit
from uvpilot.kernels.path import cross_track, project
from uvpilot.kernels.scalar import py_max, py_min, wrap_pi

__all__ = ["COLUMNS", "DECISION_COLUMNS", "LQR", "MRAC", "P_CRUISE", "P_ALTITUDE", "P_LOITER", "P_LOITER_N",
           "P_LOITER_E", "P_FINISHED", "P_DIAG_SET", "N_PIPE", "RUNNING", "COMPLETED", "CRASHED", "BAD_COMMAND",
           "pipeline_state", "mrac_placeholder", "fly", "warm"]

#: the fixed-wing trace's columns after the truth's (uvpilot.vehicles.fixedwing.run_summary)
DECISION_COLUMNS = ("speed_cmd_mps", "course_cmd_rad", "xtrack_m", "target_index", "cmd_elevator", "cmd_throttle",
                    "cmd_aileron", "cmd_rudder")
COLUMNS = kp.TRUTH_COLUMNS + DECISION_COLUMNS
_SPEED, _COURSE, _XTRACK, _TARGET, _CMD = range(len(kp.TRUTH_COLUMNS), len(kp.TRUTH_COLUMNS) + 5)
#: the inner laws
LQR, MRAC = 0, 1
#: the pipeline's state: the speed flown where the route gives none, the altitude held (NaN: not yet),
#: whether a loiter circle is flown and its centre, whether the route is finished, whether a law step
#: has written ``last_diag``
P_CRUISE, P_ALTITUDE, P_LOITER, P_LOITER_N, P_LOITER_E, P_FINISHED, P_DIAG_SET = range(7)
N_PIPE = 7
#: :func:`fly`'s status
RUNNING, COMPLETED, CRASHED, BAD_COMMAND = 0, 1, 2, 3
_N_NAV = 13


def pipeline_state(cruise_mps: float, altitude_m: float | None, loiter_ne: np.ndarray | None,
                   finished: bool) -> np.ndarray:
    """``pipe_s`` from the pipeline's attributes (``_cruise_mps``, ``_altitude_m``, ``_loiter_ne``, ``_finished``)."""
    s = np.zeros(N_PIPE)
    s[P_CRUISE] = cruise_mps
    s[P_ALTITUDE] = math.nan if altitude_m is None else altitude_m
    if loiter_ne is not None:
        s[P_LOITER], s[P_LOITER_N], s[P_LOITER_E] = 1.0, loiter_ne[0], loiter_ne[1]
    s[P_FINISHED] = 1.0 if finished else 0.0
    return s


def mrac_placeholder() -> tuple[tuple, tuple]:
    """The adaptive law's design and state tuples with the types the pipeline packs (``fw-lqr`` passes these:
    one compiled signature for both laws)."""
    b_a = np.zeros((2, 2))  # its transpose only Fortran-ordered, as B_a.T is (a 1 x 1 would be both)
    design = (np.zeros(km.N_PARAMS), np.zeros(1), np.zeros(1), np.zeros(3), b_a, b_a.T, np.zeros((1, 1)),
              np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)))
    state = (np.zeros((1, 1)), np.zeros((1, 1)), np.zeros(1), np.zeros((1, 1)), np.zeros(1), np.zeros(1),
             np.zeros(km.N_FLAGS))
    return design, state


@njit(cache=True)
def _loiter_course(north_m: float, east_m: float, centre_n: float, centre_e: float, radius_m: float) -> float:
    """``FixedWingGncPipeline._loiter_course``: onto the clockwise circle of ``radius_m`` about the centre."""
    dn = north_m - centre_n
    de = east_m - centre_e
    d = np.hypot(dn, de)
    return wrap_pi(math.atan2(de, dn) + 0.5 * math.pi + math.atan((d - radius_m) / radius_m))


@njit(cache=True)
def fly(kind: int, pts: np.ndarray, chords: np.ndarray, lengths: np.ndarray, coef: np.ndarray, radius: np.ndarray,
        target_of_piece: np.ndarray, speed_of_piece: np.ndarray, need: np.ndarray, sradius: np.ndarray,
        last_index: np.ndarray, station_speed: np.ndarray, station_p: np.ndarray, glaw: int, glaw_p: np.ndarray,
        look_p: np.ndarray, switch_p: np.ndarray, min_speed_mps: float, fol_s: np.ndarray, glaw_s: np.ndarray,
        route_ne: np.ndarray, route_speeds: np.ndarray, loiter_radius_m: float, speed_min_mps: float,
        speed_max_mps: float, pipe_s: np.ndarray, last_cmd: np.ndarray, last_diag: np.ndarray,
        law: int, neg_k: np.ndarray, z: np.ndarray, clip_p: np.ndarray, law_limits: np.ndarray, mrac: tuple,
        mrac_s: tuple,
        ad: np.ndarray, bd: np.ndarray, trim_mps: float, rate_rad_s: np.ndarray, limits: np.ndarray, x: np.ndarray,
        pos: np.ndarray, position: np.ndarray, delivered: np.ndarray, faults: np.ndarray, envelope_index: np.ndarray,
        envelope_limit: np.ndarray, step_index: int, dt_ms: int, n_steps: int, rows: np.ndarray,
        reached_log: np.ndarray) -> tuple[int, int, int, int, int]:
    """Fly at most ``n_steps``; rows into ``rows`` (:data:`COLUMNS`), (path point, nav t) into ``reached_log``.

    The guidance's arguments are :func:`uvpilot.kernels.fw_guidance.guidance_step`'s (``glaw``: the LOS law),
    ``route_ne``/``route_speeds`` the route's waypoints and speeds; ``last_cmd`` the command in force
    (normalised: elevator, throttle, aileron, rudder), ``last_diag`` the last law step's diagnostics
    (:mod:`uvpilot.kernels.fw_mrac`'s for ``MRAC``, :mod:`uvpilot.kernels.fw_lqr`'s for ``LQR``). ``LQR``
    reads ``neg_k``, ``z``, ``clip_p`` and ``law_limits``, ``MRAC`` the design ``mrac`` and state ``mrac_s``
    in :func:`uvpilot.kernels.fw_mrac.mrac_step`'s order (placeholders otherwise). The plant's arguments are
    :func:`uvpilot.kernels.fw_plant.plant_step`'s. Returns (rows written, points reached, the plant's step
    index, the status: ``RUNNING`` at ``n_steps``, ``COMPLETED``, ``CRASHED`` or ``BAD_COMMAND``, the plant's
    crash code).
    """
    dt_s = dt_ms / 1000.0
    nav = np.zeros(_N_NAV)
    o = np.zeros(kf.N_OUT)
    reached = np.zeros(pts.shape[0] + 1)
    xa = np.zeros(13)
    u = np.zeros(4)
    cmd = np.zeros(4)
    u_plant = np.zeros(4)
    n_pieces = pts.shape[0] - 1
    n_route = route_ne.shape[0]
    n_rows = 0
    n_reached = 0
    for _ in range(n_steps):
        t_s = step_index * dt_ms / 1000.0
        kp.nav_values(x, pos, trim_mps, t_s, nav)
        row = rows[n_rows]
        row[:] = math.nan
        kp.truth_row(x, pos, position, delivered, limits, trim_mps, t_s, row)
        n_rows += 1
        finite = True
        for i in range(_N_NAV):
            if not math.isfinite(nav[i]):
                finite = False
        done = False
        if finite:
            north_m, east_m, vn, ve = nav[1], nav[2], nav[4], nav[5]
            guided = False
            g_xtrack = math.nan
            g_target = math.nan
            g_course = math.nan
            if pipe_s[P_FINISHED] == 0.0:  # FixedWingGncPipeline.step: the route's guidance
                guided = True
                status = guidance_step(kind, pts, chords, lengths, coef, radius, target_of_piece, speed_of_piece,
                                       need, sradius, last_index, station_speed, station_p, glaw, glaw_p, look_p,
                                       switch_p, min_speed_mps, fol_s, glaw_s, nav[0], dt_s, north_m, east_m, vn,
                                       ve, o, reached)
                for i in range(int(o[kf.G_N_REACHED])):
                    reached_log[n_reached, 0] = reached[i]
                    reached_log[n_reached, 1] = nav[0]
                    n_reached += 1
                if status == kf.FINISHED:  # the compiled follower's _finished_output: circle the last waypoint
                    k = n_pieces - 1
                    rho = project(kind, pts, chords, lengths, coef, k, north_m, east_m, 1.0)
                    g_xtrack = cross_track(kind, pts, chords, coef, k, north_m, east_m, rho)
                    g_target = n_route - 1.0
                    pipe_s[P_CRUISE] = route_speeds[n_route - 1]
                    pipe_s[P_FINISHED] = 1.0
                    pipe_s[P_LOITER], pipe_s[P_LOITER_N], pipe_s[P_LOITER_E] = 1.0, route_ne[-1, 0], route_ne[-1, 1]
                    done = True
                elif status != kf.FOLLOWING:  # keeping station: circle the point held at its leg's speed
                    g_xtrack = o[kf.G_EPS]
                    g_target = float(int(o[kf.G_TARGET]))
                    j = int(py_min(py_max(g_target, 0.0), n_route - 1.0))
                    pipe_s[P_LOITER], pipe_s[P_LOITER_N], pipe_s[P_LOITER_E] = 1.0, route_ne[j, 0], route_ne[j, 1]
                    pipe_s[P_CRUISE] = route_speeds[j]
                    done = o[kf.G_ST_FINISHED] != 0.0
                else:
                    g_xtrack = o[kf.G_EPS]
                    g_target = float(int(o[kf.G_TARGET]))
                    g_course = o[kf.G_PSI_D]
                    pipe_s[P_LOITER] = 0.0
                    pipe_s[P_CRUISE] = o[kf.G_SPEED_CMD]
            if pipe_s[P_LOITER] != 0.0:
                course = _loiter_course(north_m, east_m, pipe_s[P_LOITER_N], pipe_s[P_LOITER_E], loiter_radius_m)
            elif guided:
                course = g_course
            else:  # never started: hold the course flown
                course = math.atan2(ve, vn)
            speed = py_min(py_max(pipe_s[P_CRUISE], speed_min_mps), speed_max_mps)
            # CompiledFixedWingPipeline._fly
            if math.isnan(pipe_s[P_ALTITUDE]):
                pipe_s[P_ALTITUDE] = -nav[3]
            altitude = pipe_s[P_ALTITUDE]
            if law == LQR:
                kl.lqr_step(neg_k, z, clip_p, law_limits, trim_mps, dt_s, vn, ve, nav[6], nav[7], nav[8], nav[9],
                            nav[10], nav[11], nav[12], nav[3], speed - trim_mps, course, altitude, xa, u, cmd,
                            last_diag)
            else:
                km.mrac_step(mrac[0], mrac[1], mrac[2], mrac[3], mrac[4], mrac[5], mrac[6], mrac[7], mrac[8], mrac[9],
                             mrac[10], mrac[11], mrac_s[0], mrac_s[1], mrac_s[2], mrac_s[3], mrac_s[4], mrac_s[5],
                             mrac_s[6], trim_mps, dt_s, vn, ve, nav[6], nav[7], nav[8], nav[9], nav[10], nav[11],
                             nav[12], nav[3], speed - trim_mps, course, altitude, u, cmd, last_diag)
            pipe_s[P_DIAG_SET] = 1.0
            for i in range(4):
                last_cmd[i] = cmd[i]
            row[_SPEED], row[_COURSE], row[_XTRACK], row[_TARGET] = speed, course, g_xtrack, g_target
        for i in range(4):
            row[_CMD + i] = last_cmd[i]
        if done:
            return n_rows, n_reached, step_index, COMPLETED, kp.NO_CRASH
        # CompiledFixedWing.step: the command in rad, the surfaces, the model, the envelope
        for i in range(4):
            u_plant[i] = last_cmd[i] * limits[i]
        code = kp.plant_step(ad, bd, trim_mps, rate_rad_s, limits, x, pos, position, delivered, faults, envelope_index,
                             envelope_limit, dt_s, t_s, u_plant)
        if code == -2:
            return n_rows, n_reached, step_index, BAD_COMMAND, code
        step_index += 1
        if code != kp.NO_CRASH:  # the truth at the crash is a last row
            crash = rows[n_rows]
            crash[:] = math.nan
            kp.truth_row(x, pos, position, delivered, limits, trim_mps, step_index * dt_ms / 1000.0, crash)
            return n_rows + 1, n_reached, step_index, CRASHED, code
    return n_rows, n_reached, step_index, RUNNING, kp.NO_CRASH


def warm() -> None:
    """Compile (or load) :func:`fly` with the types the compiled pipeline calls it with: a made-up two-leg
    route flown for a few steps by each law (one signature: ``fw-lqr`` passes :func:`mrac_placeholder`)."""
    from uvpilot.kernels import los as klos
    from uvpilot.kernels.path import STRAIGHT

    pts = np.array([[0.0, 0.0], [1000.0, 0.0], [1000.0, 1000.0]])
    chords = np.array(np.diff(pts, axis=0), order="C")
    lengths = np.hypot(chords[:, 0], chords[:, 1])
    law_p = np.array([0.2, 100.0, 2.1, -0.3, 0.3])
    look_p = np.array([1.0, 400.0, 200.0, 600.0, 400.0, 1.0])
    n_a, m, q = 13, 4, 3
    b_a = np.zeros((n_a, m))
    mrac = (np.array([1.0, 1.0, 0.1, 0.1, 0.1, 0.1, 10.0]), np.full(m, 0.4), np.full(m, 0.3),
            kl.clip_params(0.2, 10.0, 2.0), b_a, b_a.T, np.eye(n_a), np.zeros((n_a, q)), np.zeros((q, 10)),
            np.eye(n_a), np.eye(n_a), np.zeros((m, n_a)))
    mrac_s = (np.zeros((m, n_a)), np.zeros((m, q)), np.zeros(m), np.eye(m), np.zeros(q), np.zeros(n_a),
              np.zeros(km.N_FLAGS))
    placeholder, placeholder_s = mrac_placeholder()
    envelope_index, envelope_limit = np.array([7.0, 4.0, 1.0]), np.full(3, 0.5)
    for law in (LQR, MRAC):
        fol_s = np.zeros(kf.N_STATE)
        kf.start_route(fol_s, 0.0)
        law_s = klos.law_state()
        klos.law_reset(law_p, law_s)
        design, state = (placeholder, placeholder_s) if law == LQR else (mrac, mrac_s)
        fly(STRAIGHT, pts, chords, lengths, np.zeros((2, 8)), np.full(3, math.nan), np.array([0.0, 1.0]),
            np.array([100.0, 100.0]), np.zeros(3), np.full(3, 400.0), np.array([-1.0, 0.0, 1.0]), np.ones(3),
            np.array([0.5, 0.5]), klos.LOS, law_p, look_p, np.array([0.0, 60.0, 3.0]), 0.05, fol_s, law_s,
            pts[1:].copy(), np.array([100.0, 100.0]), 400.0, 80.0, 120.0, pipeline_state(100.0, None, None, False),
            np.zeros(4), np.zeros(km.N_DIAG), law, np.zeros((4, 13)), np.zeros(3), kl.clip_params(0.2, 10.0, 2.0),
            np.full(4, 0.4), design, state, np.eye(9), np.zeros((9, 4)), 100.0, np.ones(4), np.full(4, 0.4),
            np.zeros(9), np.array([0.0, 0.0, 100.0]), np.zeros(4), np.zeros(4), np.zeros((0, kp.N_FAULT_COLUMNS)),
            envelope_index, envelope_limit, 0, 20, 3, np.empty((4, len(COLUMNS))), np.zeros((8, 2)))
