"""The simulated quadrotor of :class:`uvpilot.models.quadrotor.QuadrotorSim`, compiled: the motor bank
(PWM amplitude and rate limits, the lag (7)-(8) with its thrust limits (9)-(10) and faults (11), the
battery's effectiveness), the payload's mass, external forces, model (4), classical RK4 and the ground
contact of :class:`uvpilot.models.ground_contact.GroundContact`, in the reference's order of operations.

Flat state. Airframe parameters ``qp`` (``Q_*``) with the mixer (5) ``mixer`` (4, 4); the motors'
shared actuator row (:func:`uvpilot.kernels.usv_plant.actuator_params`), a state row per motor
``motor_s`` (4, ``AS_*``) and a fault table per motor (:func:`uvpilot.kernels.usv_plant.fault_table`,
rows ``FAULT_*``, concatenated with ``fault_rows`` (5,) saying where each motor's rows start and end);
the battery ``battery`` (``B_*``, ``B_NONE`` in the first entry for a full battery), the payload
changes ``payload`` (k, 2) of (t_s, mass_kg) sorted by time, the forces ``forces`` (k, 5) of (start_s,
end_s, fx, fy, fz); the plant state ``ps`` (``P_*``): the 12-state, the model's clock, the last PWM,
the delivered thrusts, the PWM flags and the ground contact's flags.

Matrix products go through ``np.dot`` as the reference's ``@`` does (the same BLAS routine, so the
same sums); Python's ``min``/``max`` and ``math.hypot`` are :mod:`uvpilot.kernels.scalar`'s.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
# the layout (quad_plant_layout.py), read as quad_plant's by these kernels and by their callers
from uvpilot.kernels.quad_plant_layout import (  # noqa: F401
    airframe_params, battery_params, plant_state, AS_OUTPUT, AS_POSITION, B_END_S, B_END_V, B_FULL_V, B_NONE,
    B_REF_EFF, B_REF_V, B_START_S, B_START_V, N_AIRFRAME, N_PLANT_STATE, N_WORK, P_CONTACT, P_CRASHED, P_IMPACT,
    P_LANDED, P_NORMAL, P_PWM, P_PWM_SAT, P_RATE_SAT, P_T, P_THRUST, P_X, Q_C, Q_CRASH_SPEED, Q_G, Q_HOVER_PWM, Q_IX,
    Q_IY, Q_IZ, Q_K1, Q_K2, Q_K3, Q_K4, Q_K5, Q_K6, Q_KM, Q_L, Q_LIFT_TOL, Q_MASS, Q_MU_K, Q_MU_S, Q_PWM_MAX,
    Q_PWM_MIN, Q_PWM_RATE, Q_WM)
from uvpilot.kernels.scalar import py_hypot, py_max, py_min
from uvpilot.kernels.usv_plant import actuator_step

__all__ = ["airframe_params", "battery_params", "N_PLANT_STATE", "plant_state", "effectiveness", "mass_kg",
           "derivatives", "rk4_step", "ground_step", "plant_step"]



@njit(cache=True)
def effectiveness(battery: np.ndarray, t_s: float) -> float:
    """``MotorBank.effectiveness``: ``BatteryDrain.effectiveness`` at ``t_s``, 1 without a battery."""
    if battery[0] == B_NONE:
        return 1.0
    if t_s < battery[B_START_S]:
        v = battery[B_START_V]
    elif t_s >= battery[B_END_S]:
        v = battery[B_END_V]
    else:
        frac = (t_s - battery[B_START_S]) / (battery[B_END_S] - battery[B_START_S])
        v = battery[B_START_V] + frac * (battery[B_END_V] - battery[B_START_V])
    slope = (1.0 - battery[B_REF_EFF]) / (battery[B_FULL_V] - battery[B_REF_V])
    return py_min(1.0, py_max(0.0, 1.0 - slope * (battery[B_FULL_V] - v)))


@njit(cache=True)
def mass_kg(qp: np.ndarray, payload: np.ndarray, t_s: float) -> float:
    """``QuadrotorSim.mass_kg``: the airframe's mass plus the changes made at or before ``t_s`` (summed first)."""
    added = 0.0
    for i in range(payload.shape[0]):
        if payload[i, 0] <= t_s:
            added += payload[i, 1]
    return qp[Q_MASS] + added


@njit(cache=True)
def derivatives(qp: np.ndarray, x: np.ndarray, wrench: np.ndarray, m: float, fx: float, fy: float, fz: float,
                out: np.ndarray) -> None:
    """``uvpilot.models.quadrotor.derivatives``: the right-hand side of (4) with drag."""
    u_z, u_th, u_ph, u_ps = wrench[0], wrench[1], wrench[2], wrench[3]
    sph, cph = math.sin(x[3]), math.cos(x[3])
    sth, cth = math.sin(x[4]), math.cos(x[4])
    sps, cps = math.sin(x[5]), math.cos(x[5])
    for i in range(6):
        out[i] = x[6 + i]
    out[6] = ((sps * sph + cps * sth * cph) * u_z - qp[Q_K1] * x[6] + fx) / m
    out[7] = ((sps * sth * cph - cps * sph) * u_z - qp[Q_K2] * x[7] + fy) / m
    out[8] = (cth * cph * u_z - qp[Q_K3] * x[8] + fz) / m - qp[Q_G]
    out[9] = (u_ph - qp[Q_K4] * x[9]) / qp[Q_IX]
    out[10] = (u_th - qp[Q_K5] * x[10]) / qp[Q_IY]
    out[11] = (u_ps - qp[Q_K6] * x[11]) / qp[Q_IZ]


@njit(cache=True)
def rk4_step(qp: np.ndarray, x: np.ndarray, wrench: np.ndarray, m: float, fx: float, fy: float, fz: float,
             h: float, work: np.ndarray) -> None:
    """``uvpilot.models.integrators.rk4_step`` of :func:`derivatives`, in place on ``x``."""
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * h
    derivatives(qp, x, wrench, m, fx, fy, fz, k1)
    for i in range(12):
        xt[i] = x[i] + half * k1[i]
    derivatives(qp, xt, wrench, m, fx, fy, fz, k2)
    for i in range(12):
        xt[i] = x[i] + half * k2[i]
    derivatives(qp, xt, wrench, m, fx, fy, fz, k3)
    for i in range(12):
        xt[i] = x[i] + h * k3[i]
    derivatives(qp, xt, wrench, m, fx, fy, fz, k4)
    w = h / 6.0
    for i in range(12):
        x[i] = x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def ground_step(qp: np.ndarray, ps: np.ndarray, wrench: np.ndarray, m: float, fx: float, fy: float, fz: float,
                dt_s: float, work: np.ndarray) -> None:
    """``GroundContact.step`` with the free right-hand side (4): lift-off, the supported step with Coulomb
    friction, the free RK4 step and a touchdown, on ``ps[P_X:P_X + 12]`` in place."""
    x = ps[P_X:P_X + 12]
    a0 = work[7]
    lift_guard = qp[Q_LIFT_TOL] * m * qp[Q_G]
    if ps[P_CONTACT] != 0.0:
        derivatives(qp, x, wrench, m, fx, fy, fz, a0)
        lift_n = m * a0[8]
        if lift_n <= lift_guard:
            normal_n = py_max(0.0, -lift_n)  # GroundContact._supported_step
            ps[P_NORMAL] = normal_n
            v0x, v0y = x[6], x[7]
            vtx = v0x + a0[6] * dt_s
            vty = v0y + a0[7] * dt_s
            mu = qp[Q_MU_K] if (v0x != 0.0 or v0y != 0.0) else qp[Q_MU_S]
            speed = py_hypot(vtx, vty)
            if speed <= mu * normal_n * dt_s / m:
                v1x, v1y = 0.0, 0.0
            else:
                f = 1.0 - qp[Q_MU_K] * normal_n * dt_s / (m * speed)
                v1x, v1y = vtx * f, vty * f
            psi = x[5]
            nx = x[0] + 0.5 * (v0x + v1x) * dt_s
            ny = x[1] + 0.5 * (v0y + v1y) * dt_s
            for i in range(12):
                x[i] = 0.0
            x[0], x[1], x[5], x[6], x[7] = nx, ny, psi, v1x, v1y
            ps[P_LANDED] = 1.0 if (v1x == 0.0 and v1y == 0.0) else 0.0
            return
        ps[P_CONTACT] = 0.0  # lift-off: the free step from the ground
        ps[P_LANDED] = 0.0
    ps[P_NORMAL] = 0.0
    rk4_step(qp, x, wrench, m, fx, fy, fz, dt_s, work)
    if x[2] > 0.0:
        return
    speed = py_max(0.0, -x[8])  # GroundContact._touchdown
    ps[P_IMPACT] = speed
    if speed > qp[Q_CRASH_SPEED]:
        ps[P_CRASHED] = 1.0
    x[2] = 0.0
    x[8] = 0.0
    derivatives(qp, x, wrench, m, fx, fy, fz, a0)
    if m * a0[8] > lift_guard:
        return  # the thrust lifts it away again: airborne at z = 0
    x[3] = 0.0
    x[4] = 0.0
    x[9] = 0.0
    x[10] = 0.0
    x[11] = 0.0
    ps[P_CONTACT] = 1.0
    ps[P_LANDED] = 1.0 if (x[6] == 0.0 and x[7] == 0.0) else 0.0


@njit(cache=True)
def plant_step(qp: np.ndarray, mixer: np.ndarray, motor_p: np.ndarray, motor_s: np.ndarray, faults: np.ndarray,
               fault_rows: np.ndarray, battery: np.ndarray, payload: np.ndarray, forces: np.ndarray,
               ps: np.ndarray, pwm0: float, pwm1: float, pwm2: float, pwm3: float, dt_s: float,
               work: np.ndarray) -> None:
    """``QuadrotorSim.step(pwm, dt_s)``: the motors over [t, t + dt] (``MotorBank.step``), the wrench (5) of
    the mean of the start and end thrusts, the mass and force at t, then the ground step."""
    t0 = ps[P_T]
    step_max = qp[Q_PWM_RATE] * dt_s
    eff = effectiveness(battery, t0 + dt_s)
    mean = work[5]
    for i in range(4):
        cmd = pwm0 if i == 0 else pwm1 if i == 1 else pwm2 if i == 2 else pwm3
        clipped = py_min(py_max(cmd, qp[Q_PWM_MIN]), qp[Q_PWM_MAX])
        prev = ps[P_PWM + i]
        moved = py_min(py_max(clipped, prev - step_max), prev + step_max)
        ps[P_PWM_SAT + i] = 1.0 if clipped != cmd else 0.0
        ps[P_RATE_SAT + i] = 1.0 if moved != clipped else 0.0
        ps[P_PWM + i] = moved
        f0 = ps[P_THRUST + i]
        out = actuator_step(motor_p, motor_s[i], faults[int(fault_rows[i]):int(fault_rows[i + 1])], moved, t0, dt_s)
        f1 = out * eff
        ps[P_THRUST + i] = f1
        mean[i] = 0.5 * (f0 + f1)
    wrench = work[6]
    wrench[0:4] = np.dot(mixer, mean[0:4])
    m = mass_kg(qp, payload, t0)
    fx, fy, fz = 0.0, 0.0, 0.0
    for i in range(forces.shape[0]):
        if forces[i, 0] <= t0 < forces[i, 1]:
            fx += forces[i, 2]
            fy += forces[i, 3]
            fz += forces[i, 4]
    ground_step(qp, ps, wrench, m, fx, fy, fz, dt_s, work)
    ps[P_T] = t0 + dt_s


__all__ += ["AS_OUTPUT", "AS_POSITION"]
