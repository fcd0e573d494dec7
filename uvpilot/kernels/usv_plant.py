"""The simulated USV of :class:`uvpilot.vehicles.usv.plant.SimulatedUsv` with model ``3dof``: the
actuators (42)-(44) with faults (11) (:class:`uvpilot.models.actuator.Actuator`), kinematics (1) and
kinetics (3) in the water-relative velocity (:meth:`uvpilot.models.usv.UsvModel.derivatives`), a
constant current (13) and classical RK4 (:func:`uvpilot.models.integrators.rk4_step`), substeps
included, in the reference's order of operations.

Vessel parameters ``vp`` (``V_*``); per actuator a parameter row (``A_*``), a state row (``AS_*``)
and a fault table (rows of ``FAULT_*`` columns: kind code, start, end, value (NaN: none), the frozen
stuck value and whether it is set).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uvpilot.kernels.scalar import clip, f32, py_max, py_min, wrap_pi
from uvpilot.models.faults import FaultSpec
from uvpilot.models.vessel import ActuatorParams, VesselParams

__all__ = ["vessel_params", "actuator_params", "fault_table", "actuator_step", "derivatives", "rk4_step",
           "plant_step", "nav_values"]

V_M11, V_M22, V_M33, V_D11, V_D22, V_D33, V_MOMENT_PER_UNIT, V_S_LO, V_S_HI, V_P_LO, V_P_HI = range(11)
A_LO, A_HI, A_A, A_B, A_RATE = range(5)
AS_POSITION, AS_OUTPUT, AS_SATURATED, AS_RATE_SATURATED, AS_COMMAND = range(5)
N_ACTUATOR_STATE = 5
FAULT_KIND, FAULT_START, FAULT_END, FAULT_VALUE, FAULT_STUCK, FAULT_STUCK_SET = range(6)
N_FAULT_COLUMNS = 6
LOE, BIAS, STUCK, OUTAGE = 0, 1, 2, 3
_FAULT_CODES = {"loe": LOE, "bias": BIAS, "stuck": STUCK, "outage": OUTAGE}
# plant state: n, e, psi, u, v, r
N_STATE = 6


def vessel_params(vessel: VesselParams) -> np.ndarray:
    s_lo, s_hi = vessel.steering.actuator.bounds
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    return np.array([vessel.m11, vessel.m22, vessel.m33, vessel.d11, vessel.d22, vessel.d33,
                     vessel.steering.moment_per_unit, s_lo, s_hi, p_lo, p_hi], dtype=np.float64)


def actuator_params(params: ActuatorParams) -> np.ndarray:
    lo, hi = params.bounds
    return np.array([lo, hi, params.a_per_s, params.b_per_s, params.rate_limit], dtype=np.float64)


def fault_table(faults: tuple[FaultSpec, ...] | list[FaultSpec]) -> np.ndarray:
    """The faults of one actuator in the order they compose, stuck values not yet frozen."""
    t = np.zeros((len(faults), N_FAULT_COLUMNS))
    for i, f in enumerate(faults):
        t[i] = (_FAULT_CODES[f.kind], f.start_s, f.end_s, math.nan if f.value is None else f.value, 0.0, 0.0)
    return t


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
               step_index: int, dt_ms: int, substeps: int, steering: float, throttle: float,
               work: np.ndarray) -> None:
    """``SimulatedUsv.step`` (3dof, constant current, no waves or external forces) for one period."""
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
        # np.array([thrust, 0.0, k_per * steer]) + zeros(3): the zero waves are added too
        rk4_step(vp, x, thrust + 0.0, 0.0 + 0.0, k_per * steer + 0.0, vn, ve, h, work)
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
