"""Compiled twin of the fixed-wing plant: :class:`uvpilot.models.fixedwing.FixedWingSim` and what
:class:`uvpilot.vehicles.fixedwing.plant.SimulatedFixedWing` adds (the envelope, the navigation).

The surfaces (rate limit, amplitude limit (238), the faults (234) in list order), the sampled linear
model (232) (``x+ = Ad x + Bd u``, the matrices of the reference's zero-order hold passed in), the
kinematics (229) over the step as an arc (:func:`uvpilot.models.fixedwing.planar_step`) and the
altitude, each operation in the reference's order. A fault is a row of a table
(:func:`fault_table`); a stuck fault keeps the value it froze in its row.
"""

from __future__ import annotations

import math

import numpy as np

# the layout (fw_plant_layout.py), read as fw_plant's by these kernels and by their callers
from uvpilot.kernels.fw_plant_layout import (  # noqa: F401
    fault_table, BELOW_GROUND, F_END, F_FROZEN, F_FROZEN_VALUE, F_KIND, F_START, F_SURFACE, F_VALUE, FLOATING, LOE,
    N_FAULT_COLUMNS, NO_CRASH, OUTAGE, POS_E, POS_N, POS_UP, STUCK, TRUTH_COLUMNS)
from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import clip, f32, wrap_pi

__all__ = ["F_SURFACE", "F_KIND", "F_START", "F_END", "F_VALUE", "F_FROZEN", "F_FROZEN_VALUE", "N_FAULT_COLUMNS",
           "STUCK", "FLOATING", "OUTAGE", "LOE", "POS_N", "POS_E", "POS_UP", "NO_CRASH", "BELOW_GROUND",
           "fault_table", "fault_active", "surfaces_step", "model_step", "crash_code", "nav_values", "plant_step", "TRUTH_COLUMNS", "truth_row", "warm"]

_I_V, _I_ALPHA, _I_Q, _I_THETA, _I_BETA, _I_P, _I_R, _I_PHI, _I_PSI = range(9)


@njit(cache=True)
def fault_active(row: np.ndarray, t_s: float) -> bool:
    """:meth:`SurfaceFault.active`."""
    return row[F_START] <= t_s < row[F_END]


@njit(cache=True)
def surfaces_step(rate_rad_s: np.ndarray, limits: np.ndarray, position: np.ndarray, delivered: np.ndarray,
                  faults: np.ndarray, dt_s: float, t_s: float, command: np.ndarray) -> bool:
    """:meth:`uvpilot.models.fixedwing.Surfaces.step`: ``position`` and ``delivered`` advanced in place.

    Returns False (nothing changed) for a command that is not finite, which the reference refuses.
    """
    n = position.shape[0]
    for j in range(n):
        if not math.isfinite(command[j]):
            return False
    before = position.copy()
    for j in range(n):
        slew = rate_rad_s[j] * dt_s
        position[j] = clip(position[j] + clip(command[j] - position[j], -slew, slew), -limits[j], limits[j])
    for j in range(n):
        delivered[j] = position[j]
    for k in range(faults.shape[0]):
        row = faults[k]
        if not fault_active(row, t_s):
            continue
        j = int(row[F_SURFACE])
        kind = int(row[F_KIND])
        if kind == STUCK:
            if row[F_FROZEN] == 0.0:
                row[F_FROZEN_VALUE] = before[j] if math.isnan(row[F_VALUE]) else clip(row[F_VALUE], -limits[j],
                                                                                      limits[j])
                row[F_FROZEN] = 1.0
            delivered[j] = row[F_FROZEN_VALUE]
        elif kind == LOE:
            delivered[j] = (1.0 - row[F_VALUE]) * delivered[j]
        else:  # floating, outage: sigma = 1, u_bar = 0 about trim
            delivered[j] = 0.0
    return True


@njit(cache=True)
def _planar_step(north_m: float, east_m: float, chi_rad: float, speed_mps: float, omega_rad_s: float,
                 dt_s: float) -> tuple[float, float]:
    """:func:`uvpilot.models.fixedwing.planar_step` (229)."""
    w_dt = omega_rad_s * dt_s
    if abs(w_dt) < 1e-9:
        c = chi_rad + 0.5 * w_dt
        return north_m + speed_mps * dt_s * math.cos(c), east_m + speed_mps * dt_s * math.sin(c)
    k = speed_mps / omega_rad_s
    return (north_m + k * (math.sin(chi_rad + w_dt) - math.sin(chi_rad)),
            east_m + k * (math.cos(chi_rad) - math.cos(chi_rad + w_dt)))


@njit(cache=True)
def model_step(ad: np.ndarray, bd: np.ndarray, trim_speed_mps: float, x: np.ndarray, pos: np.ndarray,
               delivered: np.ndarray, dt_s: float) -> None:
    """:meth:`uvpilot.models.fixedwing.FixedWingSim.step` after the surfaces: ``x`` and ``pos`` in place."""
    v0 = trim_speed_mps + x[_I_V]
    chi0 = x[_I_PSI] + x[_I_BETA]
    gamma0 = x[_I_THETA] - x[_I_ALPHA]
    x_next = ad @ x + bd @ delivered
    x[:] = x_next
    v1 = trim_speed_mps + x[_I_V]
    chi1 = x[_I_PSI] + x[_I_BETA]
    gamma1 = x[_I_THETA] - x[_I_ALPHA]
    v = 0.5 * (v0 + v1)
    gamma = 0.5 * (gamma0 + gamma1)
    pos[POS_N], pos[POS_E] = _planar_step(pos[POS_N], pos[POS_E], chi0, v * math.cos(gamma), (chi1 - chi0) / dt_s,
                                          dt_s)
    pos[POS_UP] += v * math.sin(gamma) * dt_s


@njit(cache=True)
def crash_code(x: np.ndarray, pos: np.ndarray, envelope_index: np.ndarray, envelope_limit: np.ndarray) -> int:
    """:meth:`SimulatedFixedWing.step`'s check after a step: below the ground first, then the first
    envelope limit crossed (1 + its index in the envelope), else :data:`NO_CRASH`."""
    if pos[POS_UP] < 0.0:
        return BELOW_GROUND
    for k in range(envelope_index.shape[0]):
        if abs(x[int(envelope_index[k])]) > envelope_limit[k]:
            return 1 + k
    return NO_CRASH


@njit(cache=True)
def nav_values(x: np.ndarray, pos: np.ndarray, trim_speed_mps: float, t_s: float, out: np.ndarray) -> None:
    """``SimulatedFixedWing.nav()`` without noise, wire rounded: the thirteen fields of a NavState in order."""
    v = trim_speed_mps + x[_I_V]
    gamma = x[_I_THETA] - x[_I_ALPHA]
    chi = x[_I_PSI] + x[_I_BETA]
    vh = v * math.cos(gamma)
    out[0] = round(t_s * 1000.0) / 1000.0
    out[1] = f32(pos[POS_N])
    out[2] = f32(pos[POS_E])
    out[3] = f32(-pos[POS_UP])
    out[4] = f32(vh * math.cos(chi))
    out[5] = f32(vh * math.sin(chi))
    out[6] = f32(-v * math.sin(gamma))
    out[7] = f32(x[_I_PHI])
    out[8] = f32(x[_I_THETA])
    out[9] = f32(wrap_pi(x[_I_PSI]))
    out[10] = f32(x[_I_P])
    out[11] = f32(x[_I_Q])
    out[12] = f32(x[_I_R])


@njit(cache=True)
def plant_step(ad: np.ndarray, bd: np.ndarray, trim_speed_mps: float, rate_rad_s: np.ndarray, limits: np.ndarray,
               x: np.ndarray, pos: np.ndarray, position: np.ndarray, delivered: np.ndarray, faults: np.ndarray,
               envelope_index: np.ndarray, envelope_limit: np.ndarray, dt_s: float, t_s: float,
               command: np.ndarray) -> int:
    """One period of :meth:`SimulatedFixedWing.step` from ``t_s`` with ``command`` (rad) held: the surfaces,
    the model, then :func:`crash_code`; -2 (nothing changed) for a command that is not finite."""
    if not surfaces_step(rate_rad_s, limits, position, delivered, faults, dt_s, t_s, command):
        return -2
    model_step(ad, bd, trim_speed_mps, x, pos, delivered, dt_s)
    return crash_code(x, pos, envelope_index, envelope_limit)


@njit(cache=True)
def truth_row(x: np.ndarray, pos: np.ndarray, position: np.ndarray, delivered: np.ndarray, limits: np.ndarray,
              trim_speed_mps: float, t_s: float, row: np.ndarray) -> None:
    """``FixedWingTruth.columns()`` of the state into ``row`` in :data:`TRUTH_COLUMNS` order."""
    row[0] = t_s
    row[1] = pos[POS_N]
    row[2] = pos[POS_E]
    row[3] = pos[POS_UP]
    row[4] = trim_speed_mps + x[_I_V]
    row[5] = wrap_pi(x[_I_PSI] + x[_I_BETA])
    for i in range(1, 8):  # alpha, q, theta, beta, p, r, phi
        row[5 + i] = x[i]
    row[13] = wrap_pi(x[_I_PSI])
    saturated = False
    for j in range(4):
        row[14 + j] = delivered[j]
        if abs(position[j]) >= limits[j] - 1e-12:
            saturated = True
    row[18] = 1.0 if saturated else 0.0


def warm() -> None:
    """Compile (or load) these kernels with the types :class:`CompiledFixedWing` calls them with."""
    ad, bd = np.eye(9), np.zeros((9, 4))
    faults = np.zeros((1, N_FAULT_COLUMNS))
    faults[0, F_KIND], faults[0, F_END], faults[0, F_VALUE] = STUCK, math.inf, math.nan
    x, pos, nav = np.zeros(9), np.array([0.0, 0.0, 100.0]), np.zeros(13)
    position, delivered, limits = np.zeros(4), np.zeros(4), np.full(4, 0.4)
    plant_step(ad, bd, 100.0, np.ones(4), limits, x, pos, position, delivered, faults, np.array([7.0, 4.0, 1.0]),
               np.full(3, 0.5), 0.02, 0.0, np.full(4, 0.1))
    nav_values(x, pos, 100.0, 0.02, nav)
    surfaces_step(np.ones(4), limits, position, delivered, faults, 0.02, 0.0, np.full(4, 0.1))  # CompiledSurfaces.step
    truth_row(x, pos, position, delivered, limits, 100.0, 0.02, np.zeros(len(TRUTH_COLUMNS) + 9))
