"""Compiled twin of the fixed-wing inner loop ``fw-lqr`` as the pipeline flies it.

:func:`lqr_step` is, operation for operation, :func:`uvpilot.vehicles.fixedwing.pipeline.state_from_nav`
(the ten tracked states from the navigation), :meth:`uvpilot.control.fixedwing_tracking.TrackingClip.apply`
(psi and h measured from their commands, the errors clipped), :meth:`uvpilot.control.fixedwing_lqr.FwLqrServo.step`
(u = -K_s [z; x~] of (233), conditional integration, the limits (238)) and
:meth:`uvpilot.vehicles.fixedwing.command.SurfaceCommand.from_rad` with its wire rounding. The gain
is designed in Python (the discrete LQR of the augmented model) and passed in as ``-K``; the
integrals ``z`` are the reference law's own array, advanced in place.
"""

from __future__ import annotations

import math

import numpy as np

# the layout (fw_lqr_layout.py), read as fw_lqr's by these kernels and by their callers
from uvpilot.kernels.fw_lqr_layout import (  # noqa: F401
    clip_params, D_ALTITUDE_CLIPPED, D_ALTITUDE_ERROR, D_COURSE_CLIPPED, D_COURSE_ERROR, D_SATURATED, D_Z_CHI, D_Z_H,
    D_Z_V, DIAG_KEYS, N_DIAG)
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import f32, py_max, py_min, wrap_pi

__all__ = ["D_Z_V", "D_Z_CHI", "D_Z_H", "D_COURSE_ERROR", "D_ALTITUDE_ERROR", "D_SATURATED", "D_COURSE_CLIPPED",
           "D_ALTITUDE_CLIPPED", "N_DIAG", "DIAG_KEYS", "clip_params", "state_from_nav", "clip_state", "wire_command", "lqr_step",
           "warm"]

_I_V, _I_ALPHA, _I_Q, _I_THETA, _I_BETA, _I_P, _I_R, _I_PHI, _I_PSI, _I_H = range(10)
_N_Z = 3


@njit(cache=True)
def state_from_nav(vn: float, ve: float, vd: float, roll: float, pitch: float, yaw: float, p: float, q: float,
                   r: float, down: float, trim_speed_mps: float, x: np.ndarray) -> None:
    """:func:`uvpilot.vehicles.fixedwing.pipeline.state_from_nav` into ``x`` (ten states)."""
    v = math.sqrt(vn ** 2 + ve ** 2 + vd ** 2)
    chi = math.atan2(ve, vn)
    gamma = math.asin(py_max(-1.0, py_min(1.0, -vd / v))) if v > 0 else 0.0
    x[_I_V] = v - trim_speed_mps
    x[_I_ALPHA] = pitch - gamma
    x[_I_Q] = q
    x[_I_THETA] = pitch
    x[_I_BETA] = wrap_pi(chi - yaw)
    x[_I_P] = p
    x[_I_R] = r
    x[_I_PHI] = roll
    x[_I_PSI] = yaw
    x[_I_H] = -down


@njit(cache=True)
def clip_state(clip_p: np.ndarray, speed_ref: float, course_ref: float, altitude_ref: float,
               x: np.ndarray) -> tuple[float, float, float, float, float, bool, bool]:
    """:meth:`uvpilot.control.fixedwing_tracking.TrackingClip.apply` with ``x`` turned into its ``x`` in place:
    (e_v, e_chi, e_h clipped, e_chi and e_h raw, course clipped, altitude clipped)."""
    e_chi_raw = wrap_pi(course_ref - (x[_I_PSI] + x[_I_BETA]))
    e_h_raw = altitude_ref - x[_I_H]
    lim_chi, lim_h, lim_v = clip_p[0], clip_p[1], clip_p[2]
    e_chi = py_min(py_max(e_chi_raw, -lim_chi), lim_chi)
    e_h = py_min(py_max(e_h_raw, -lim_h), lim_h)
    e_v = py_min(py_max(speed_ref - x[_I_V], -lim_v), lim_v)
    x[_I_PSI] = -e_chi - x[_I_BETA]
    x[_I_H] = -e_h
    return e_v, e_chi, e_h, e_chi_raw, e_h_raw, abs(e_chi_raw) > lim_chi, abs(e_h_raw) > lim_h


@njit(cache=True)
def wire_command(u: np.ndarray, limits: np.ndarray, cmd: np.ndarray) -> None:
    """``SurfaceCommand.from_rad(u, limits).wire_rounded()``: normalised, clamped (0 if not finite), float32."""
    for j in range(u.shape[0]):
        c = u[j] / limits[j]
        cmd[j] = f32(py_min(1.0, py_max(-1.0, c)) if math.isfinite(c) else 0.0)


@njit(cache=True)
def lqr_step(neg_k: np.ndarray, z: np.ndarray, clip_p: np.ndarray, limits: np.ndarray, trim_speed_mps: float,
             dt_s: float, vn: float, ve: float, vd: float, roll: float, pitch: float, yaw: float, p: float, q: float,
             r: float, down: float, speed_ref: float, course_ref: float, altitude_ref: float, xa: np.ndarray,
             u: np.ndarray, cmd: np.ndarray, diag: np.ndarray) -> None:
    """One ``fw-lqr`` step of the pipeline: ``u`` the demand (rad, clipped), ``cmd`` the normalised wire
    command (elevator, throttle, aileron, rudder), ``diag`` the law's diagnostics (:data:`DIAG_KEYS`);
    ``z`` advanced in place, ``xa`` (13) the augmented state used. ``speed_ref`` is v_d - V_trim."""
    x = xa[_N_Z:]
    state_from_nav(vn, ve, vd, roll, pitch, yaw, p, q, r, down, trim_speed_mps, x)
    e_v, e_chi, e_h, e_chi_raw, e_h_raw, course_clipped, altitude_clipped = clip_state(
        clip_p, speed_ref, course_ref, altitude_ref, x)
    # FwLqrServo.step
    for i in range(_N_Z):
        xa[i] = z[i]
    demand = neg_k @ xa
    saturated = False
    for j in range(demand.shape[0]):
        if abs(demand[j]) > limits[j]:
            saturated = True
    if not (saturated or course_clipped or altitude_clipped):
        z[0] = z[0] + dt_s * e_v
        z[1] = z[1] + dt_s * e_chi
        z[2] = z[2] + dt_s * e_h
    for j in range(demand.shape[0]):
        lim = limits[j]
        d = demand[j]
        u[j] = -lim if d < -lim else lim if d > lim else d  # np.clip
    wire_command(u, limits, cmd)
    diag[D_Z_V], diag[D_Z_CHI], diag[D_Z_H] = z[0], z[1], z[2]
    diag[D_COURSE_ERROR], diag[D_ALTITUDE_ERROR] = e_chi_raw, e_h_raw
    diag[D_SATURATED] = 1.0 if saturated else 0.0
    diag[D_COURSE_CLIPPED] = 1.0 if course_clipped else 0.0
    diag[D_ALTITUDE_CLIPPED] = 1.0 if altitude_clipped else 0.0


def warm() -> None:
    """Compile (or load) :func:`lqr_step` with the types the compiled pipeline calls it with."""
    z, xa, u, cmd, diag = np.zeros(3), np.zeros(13), np.zeros(4), np.zeros(4), np.zeros(N_DIAG)
    lqr_step(np.zeros((4, 13)), z, clip_params(0.2, 10.0, 2.0), np.full(4, 0.4), 100.0, 0.02, 100.0, 1.0, 0.0, 0.0,
             0.0, 0.0, 0.0, 0.0, 0.0, -300.0, 0.0, 0.1, 300.0, xa, u, cmd, diag)
