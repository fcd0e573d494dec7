"""The simulated USV of :class:`uvpilot.vehicles.usv.plant.SimulatedUsv`: the actuators (42)-(44) with
faults (11) (:class:`uvpilot.models.actuator.Actuator`), a constant current (13) and classical RK4
(:func:`uvpilot.models.integrators.rk4_step`), substeps included, in the reference's order of
operations, with either model: ``3dof`` (:func:`plant_step`: kinematics (1) and kinetics (3) in the
water-relative velocity, :meth:`uvpilot.models.usv.UsvModel.derivatives`) or ``lpv-178``
(:func:`lpv_plant_step`: the surge-steering model (178) at the mass of the payload schedule, its
position by (1) with no sway plus the current, ``SimulatedUsv._lpv_substep``).

Vessel parameters ``vp`` (``V_*``); per actuator a parameter row (``A_*``), a state row (``AS_*``)
and a fault table (rows of ``FAULT_*`` columns: kind code, start, end, value (NaN: none), the frozen
stuck value and whether it is set). The LPV model's coefficients are ``lp`` (``LP_*``), its mass
schedule ``payload`` (rows of [from t_s, mass kg], the first from -inf) and its state ``z``
(``[u_w, psi, r, n, e]``: surge through the water, heading not wrapped, yaw rate, position).
The 3dof model also takes the mission's time-windowed disturbances (:mod:`uvpilot.models.disturbance`)
as a table ``forces`` (rows of ``D_*`` columns: axis index, amplitude, omega (0: constant), start, end and
the axis's mass).

Those arrays' columns and the functions that build them from a vessel and a world are
:mod:`uvpilot.kernels.usv_plant_layout`'s, which needs no numba.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.jit import njit
from uvpilot.kernels.scalar import clip, f32, py_max, py_min, wrap_pi
# the layout, read as usv_plant's by these kernels and by their callers (kp.AS_OUTPUT, kp.fault_table, ...)
from uvpilot.kernels.usv_plant_layout import (  # noqa: F401
    AS_COMMAND, AS_OUTPUT, AS_POSITION, AS_RATE_SATURATED,
    AS_SATURATED, A_A, A_B, A_HI, A_LO, A_RATE, BIAS, DYNAMICS_3DOF, DYNAMICS_LPV, D_AMPLITUDE, D_AXIS, D_END,
    D_MASS, D_OMEGA, D_START, FAULT_END, FAULT_KIND, FAULT_START, FAULT_STUCK, FAULT_STUCK_SET, FAULT_VALUE,
    LOE, LP_D11, LP_D33_0, LP_D33_PER_KG, LP_M11_OFFSET, LP_M33, LP_N_THETA, N_ACTUATOR_STATE,
    N_DISTURBANCE_COLUMNS, N_FAULT_COLUMNS, N_LPV_STATE, N_STATE, OUTAGE, STUCK, V_D11, V_D22, V_D33, V_M11,
    V_M22, V_M33, V_MOMENT_PER_UNIT, V_P_HI, V_P_LO, V_S_HI, V_S_LO, Z_E, Z_N, Z_PSI, Z_R, Z_U,
    actuator_params, disturbance_table, fault_table, lpv_params, payload_table, vessel_params)

__all__ = ["vessel_params", "actuator_params", "fault_table", "disturbance_table", "actuator_step", "derivatives",
           "rk4_step", "plant_step", "nav_values", "lpv_params", "payload_table", "mass_at", "lpv_plant_step",
           "lpv_sync"]


@njit(cache=True)
def _disturbance(forces: np.ndarray, t_s: float, axis: int) -> float:
    """Component ``axis`` of :func:`uvpilot.models.disturbance.total_force` at ``t_s``, summed as it sums: from
    0.0, each row's force vector (``mass * a(t)`` on its axis, 0.0 on the others) in the table's order."""
    total = 0.0
    for k in range(forces.shape[0]):
        row = forces[k]
        if int(row[D_AXIS]) != axis:
            total = total + 0.0
            continue
        if not row[D_START] <= t_s < row[D_END]:
            a = 0.0
        elif row[D_OMEGA] == 0.0:
            a = row[D_AMPLITUDE]
        else:
            a = row[D_AMPLITUDE] * math.sin(row[D_OMEGA] * t_s)
        total = total + row[D_MASS] * a
    return total



@njit(cache=True)
def _apply_faults(faults: np.ndarray, t_s: float, healthy: float) -> float:
    """``FaultSet.apply``: each active fault (start <= t < end) maps the value before it, in order."""
    y = healthy
    for i in range(faults.shape[0]):
        f = faults[i]
        if not (f[FAULT_START] <= t_s < f[FAULT_END]):
            continue
        kind = int(f[FAULT_KIND])
        if kind == LOE:
            y = (1.0 - f[FAULT_VALUE]) * y
        elif kind == BIAS:
            y = y + f[FAULT_VALUE]
        elif kind == STUCK:
            if not math.isnan(f[FAULT_VALUE]):
                y = f[FAULT_VALUE]
            else:
                if f[FAULT_STUCK_SET] == 0.0:
                    f[FAULT_STUCK] = y
                    f[FAULT_STUCK_SET] = 1.0
                y = f[FAULT_STUCK]
        else:
            y = 0.0
    return y


@njit(cache=True)
def actuator_step(p: np.ndarray, s: np.ndarray, faults: np.ndarray, command: float, t_s: float,
                  dt_s: float) -> float:
    """``Actuator.step``: (42) lag u/u_o = b/(s + a) integrated exactly, (43)-(44) rate and amplitude
    limits, then the faults (11) at ``t_s + dt_s``; returns the output."""
    lo, hi = p[A_LO], p[A_HI]
    u_o = clip(command, lo, hi)
    u = s[AS_POSITION]
    a, b, rate_max = p[A_A], p[A_B], p[A_RATE]
    u_ss = b * u_o / a
    gap = u_ss - u
    if a * abs(gap) <= rate_max * (1.0 + 1e-12):
        u_new = u_ss - gap * math.exp(-a * dt_s)
        limited = False
    else:
        direction = 1.0 if gap > 0 else -1.0
        t_switch = (abs(gap) - rate_max / a) / rate_max
        if dt_s <= t_switch:
            u_new = u + direction * rate_max * dt_s
        else:
            gap_switch = direction * rate_max / a
            u_new = u_ss - gap_switch * math.exp(-a * (dt_s - t_switch))
        pinned = (u >= hi and direction > 0) or (u <= lo and direction < 0)
        limited = not pinned
    u_new = clip(u_new, lo, hi)
    s[AS_POSITION] = u_new
    s[AS_COMMAND] = command
    s[AS_RATE_SATURATED] = 1.0 if limited else 0.0
    s[AS_SATURATED] = 1.0 if (u_new <= lo or u_new >= hi or u_o <= lo or u_o >= hi) else 0.0
    s[AS_OUTPUT] = clip(_apply_faults(faults, t_s + dt_s, u_new), lo, hi)
    return s[AS_OUTPUT]


@njit(cache=True)
def derivatives(vp: np.ndarray, x: np.ndarray, tau_u: float, tau_v: float, tau_r: float, vn: float, ve: float,
                out: np.ndarray) -> None:
    """``UsvModel.derivatives``: (13) current in body axes, (3) in nu_r, the turning current, (1)."""
    psi, u, v, r = x[2], x[3], x[4], x[5]
    m11, m22, m33 = vp[V_M11], vp[V_M22], vp[V_M33]
    c, s = math.cos(psi), math.sin(psi)
    u_c = c * vn + s * ve
    v_c = -s * vn + c * ve
    u_r = u - u_c
    v_r = v - v_c
    du_r = (m22 * v_r * r - vp[V_D11] * u_r + tau_u) / m11
    dv_r = (-m11 * u_r * r - vp[V_D22] * v_r + tau_v) / m22
    dr = ((m11 - m22) * u_r * v_r - vp[V_D33] * r + tau_r) / m33
    out[0] = c * u - s * v
    out[1] = s * u + c * v
    out[2] = r
    out[3] = du_r + r * v_c
    out[4] = dv_r - r * u_c
    out[5] = dr


@njit(cache=True)
def rk4_step(vp: np.ndarray, x: np.ndarray, tau_u: float, tau_v: float, tau_r: float, vn: float, ve: float,
             h: float, work: np.ndarray) -> None:
    """``rk4_step`` of ``derivatives`` with tau and the current held, in place on ``x``; ``work`` is (5, 6)."""
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * h
    derivatives(vp, x, tau_u, tau_v, tau_r, vn, ve, k1)
    for i in range(6):
        xt[i] = x[i] + half * k1[i]
    derivatives(vp, xt, tau_u, tau_v, tau_r, vn, ve, k2)
    for i in range(6):
        xt[i] = x[i] + half * k2[i]
    derivatives(vp, xt, tau_u, tau_v, tau_r, vn, ve, k3)
    for i in range(6):
        xt[i] = x[i] + h * k3[i]
    derivatives(vp, xt, tau_u, tau_v, tau_r, vn, ve, k4)
    w = h / 6.0
    for i in range(6):
        x[i] = x[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def plant_step(vp: np.ndarray, x: np.ndarray, rudder_p: np.ndarray, rudder_s: np.ndarray, rudder_f: np.ndarray,
               thrust_p: np.ndarray, thrust_s: np.ndarray, thrust_f: np.ndarray, current_ne: np.ndarray,
               forces: np.ndarray, step_index: int, dt_ms: int, substeps: int, steering: float, throttle: float,
               work: np.ndarray) -> None:
    """``SimulatedUsv.step`` (3dof, constant current, no waves) for one period, with the disturbances
    ``forces`` (:func:`disturbance_table`; no rows: none) at each substep's start."""
    # commanded_positions of the clamped command
    steering = 0.0 if not math.isfinite(steering) else py_min(1.0, py_max(-1.0, steering))
    throttle = 0.0 if not math.isfinite(throttle) else py_min(1.0, py_max(-1.0, throttle))
    steer_cmd = steering * vp[V_S_HI] if steering >= 0.0 else -steering * vp[V_S_LO]
    thrust_cmd = throttle * vp[V_P_HI] if throttle >= 0.0 else -throttle * vp[V_P_LO]
    dt_s = dt_ms / 1000.0
    h = dt_s / substeps
    t0 = step_index * dt_ms / 1000.0
    k_per = vp[V_MOMENT_PER_UNIT]
    vn, ve = current_ne[0], current_ne[1]
    for i in range(substeps):
        t = t0 + i * h
        steer = actuator_step(rudder_p, rudder_s, rudder_f, steer_cmd, t, h)
        thrust = actuator_step(thrust_p, thrust_s, thrust_f, thrust_cmd, t, h)
        # np.array([thrust, 0.0, k_per * steer]) + zeros(3): the zero waves are added too, then the disturbances
        tau_u, tau_v, tau_r = thrust + 0.0, 0.0 + 0.0, k_per * steer + 0.0
        if forces.shape[0] > 0:
            tau_u = tau_u + _disturbance(forces, t, 0)
            tau_v = tau_v + _disturbance(forces, t, 1)
            tau_r = tau_r + _disturbance(forces, t, 2)
        rk4_step(vp, x, tau_u, tau_v, tau_r, vn, ve, h, work)
    x[2] = wrap_pi(x[2])


@njit(cache=True)
def nav_values(x: np.ndarray, t_s: float, out: np.ndarray) -> None:
    """``SimulatedUsv.nav().wire_rounded()``: t at ms, then n, e, vn, ve, yaw, yaw rate as float32."""
    n, e, psi, u, v, r = x[0], x[1], x[2], x[3], x[4], x[5]
    c, s = math.cos(psi), math.sin(psi)
    out[0] = round(t_s * 1000.0) / 1000.0
    out[1] = f32(n)
    out[2] = f32(e)
    out[3] = f32(c * u - s * v)
    out[4] = f32(s * u + c * v)
    out[5] = f32(wrap_pi(psi))
    out[6] = f32(r)


@njit(cache=True)
def mass_at(payload: np.ndarray, t_s: float) -> float:
    """``SimulatedUsv.mass_at``: the last change at or before ``t_s`` (1e-9 s early counts)."""
    mass = payload[0, 1]
    for i in range(1, payload.shape[0]):
        if payload[i, 0] <= t_s + 1e-9:
            mass = payload[i, 1]
    return mass


@njit(cache=True)
def _lpv_derivatives(a_u: float, a_r: float, bu0: float, bu2: float, z: np.ndarray, vn: float, ve: float,
                     out: np.ndarray) -> None:
    """(178) ``A z[:3] + B u`` (A and B have one non-zero per row but A[1, 2] = 1) and (1) with v = 0."""
    out[0] = a_u * z[0] + bu0
    out[1] = z[2]
    out[2] = a_r * z[2] + bu2
    out[3] = math.cos(z[1]) * z[0] + vn
    out[4] = math.sin(z[1]) * z[0] + ve


@njit(cache=True)
def _lpv_rk4(a_u: float, a_r: float, bu0: float, bu2: float, z: np.ndarray, vn: float, ve: float, h: float,
             work: np.ndarray) -> None:
    """``rk4_step`` of ``_lpv_derivatives`` in place on ``z``; ``work`` is (5, >= 5)."""
    k1, k2, k3, k4, zt = work[0], work[1], work[2], work[3], work[4]
    half = 0.5 * h
    _lpv_derivatives(a_u, a_r, bu0, bu2, z, vn, ve, k1)
    for i in range(5):
        zt[i] = z[i] + half * k1[i]
    _lpv_derivatives(a_u, a_r, bu0, bu2, zt, vn, ve, k2)
    for i in range(5):
        zt[i] = z[i] + half * k2[i]
    _lpv_derivatives(a_u, a_r, bu0, bu2, zt, vn, ve, k3)
    for i in range(5):
        zt[i] = z[i] + h * k3[i]
    _lpv_derivatives(a_u, a_r, bu0, bu2, zt, vn, ve, k4)
    w = h / 6.0
    for i in range(5):
        z[i] = z[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


@njit(cache=True)
def lpv_sync(z: np.ndarray, current_ne: np.ndarray, x: np.ndarray) -> None:
    """``SimulatedUsv._sync_lpv_state``: [n, e, psi, u_w + u_c, v_c, r], the current in body axes (13)."""
    psi = z[Z_PSI]
    c, s = math.cos(psi), math.sin(psi)
    vn, ve = current_ne[0], current_ne[1]
    x[0] = z[Z_N]
    x[1] = z[Z_E]
    x[2] = psi
    x[3] = z[Z_U] + (c * vn + s * ve)
    x[4] = -s * vn + c * ve
    x[5] = z[Z_R]


@njit(cache=True)
def lpv_plant_step(vp: np.ndarray, lp: np.ndarray, payload: np.ndarray, z: np.ndarray, x: np.ndarray,
                   rudder_p: np.ndarray, rudder_s: np.ndarray, rudder_f: np.ndarray, thrust_p: np.ndarray,
                   thrust_s: np.ndarray, thrust_f: np.ndarray, current_ne: np.ndarray, step_index: int, dt_ms: int,
                   substeps: int, steering: float, throttle: float, work: np.ndarray) -> None:
    """``SimulatedUsv.step`` with dynamics ``lpv-178`` (constant current, no waves or external forces):
    per substep the actuators, then RK4 of (178) with ``matrices_at(mass, 1.0)`` (the faults (11) are in
    the actuators' outputs); then the 6-state view ``x``, its heading wrapped."""
    steering = 0.0 if not math.isfinite(steering) else py_min(1.0, py_max(-1.0, steering))
    throttle = 0.0 if not math.isfinite(throttle) else py_min(1.0, py_max(-1.0, throttle))
    steer_cmd = steering * vp[V_S_HI] if steering >= 0.0 else -steering * vp[V_S_LO]
    thrust_cmd = throttle * vp[V_P_HI] if throttle >= 0.0 else -throttle * vp[V_P_LO]
    dt_s = dt_ms / 1000.0
    h = dt_s / substeps
    t0 = step_index * dt_ms / 1000.0
    vn, ve = current_ne[0], current_ne[1]
    m33 = lp[LP_M33]
    for i in range(substeps):
        t = t0 + i * h
        steer = actuator_step(rudder_p, rudder_s, rudder_f, steer_cmd, t, h)
        thrust = actuator_step(thrust_p, thrust_s, thrust_f, thrust_cmd, t, h)
        mass = mass_at(payload, t)
        inv_m11 = 1.0 / (mass + lp[LP_M11_OFFSET])  # LpvUsvModel.scheduling, matrices
        a_u = -lp[LP_D11] * inv_m11
        a_r = -(lp[LP_D33_0] + lp[LP_D33_PER_KG] * mass) / m33
        b_r = 1.0 * lp[LP_N_THETA] / m33
        _lpv_rk4(a_u, a_r, inv_m11 * thrust, b_r * steer, z, vn, ve, h, work)
    lpv_sync(z, current_ne, x)
    x[2] = wrap_pi(x[2])
