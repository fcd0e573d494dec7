"""The quadrotor plant's arrays as :mod:`uvpilot.kernels.quad_plant`'s kernels read them: the airframe ``qp``
(``Q_*``, :func:`airframe_params`), the battery (``B_*``, :func:`battery_params`), the plant state (``P_*``,
:func:`plant_state`), the work array's rows, and the motors' actuator-state columns it shares with the USV's.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math

import numpy as np

from uvpilot.kernels.usv_plant_layout import AS_OUTPUT, AS_POSITION
from uvpilot.models.quadrotor import BatteryDrain, QuadrotorParams, mixer_matrix

__all__ = ["airframe_params", "battery_params", "N_PLANT_STATE", "plant_state", "AS_OUTPUT", "AS_POSITION"]

(Q_MASS, Q_G, Q_IX, Q_IY, Q_IZ, Q_K1, Q_K2, Q_K3, Q_K4, Q_K5, Q_K6, Q_PWM_MIN, Q_PWM_MAX, Q_PWM_RATE,
 Q_MU_S, Q_MU_K, Q_CRASH_SPEED, Q_LIFT_TOL, Q_KM, Q_HOVER_PWM, Q_WM, Q_L, Q_C) = range(23)
N_AIRFRAME = 23
B_NONE = -1.0
B_START_S, B_END_S, B_START_V, B_END_V, B_FULL_V, B_REF_V, B_REF_EFF = range(7)
# plant state: x (12), the model's clock, last PWM (4), delivered thrust (4), PWM amplitude and rate flags (4 + 4),
# ground: in contact, landed, crashed, normal force, impact speed (NaN: none)
P_X = 0
P_T = 12
P_PWM = 13
P_THRUST = 17
P_PWM_SAT = 21
P_RATE_SAT = 25
P_CONTACT, P_LANDED, P_CRASHED, P_NORMAL, P_IMPACT = 29, 30, 31, 32, 33
N_PLANT_STATE = 34
N_WORK = 8  # rows of the work array (12 columns): k1..k4, the trial state, the mean thrust, the wrench, a0


def airframe_params(q: QuadrotorParams) -> tuple[np.ndarray, np.ndarray]:
    """``qp`` and the mixer (5) of airframe ``q``."""
    k1, k2, k3 = q.drag_translational_ns_m
    k4, k5, k6 = q.drag_rotational_nms_rad
    g = q.ground
    qp = np.array([q.mass_kg, q.gravity_mps2, q.ix_kgm2, q.iy_kgm2, q.iz_kgm2, k1, k2, k3, k4, k5, k6, q.pwm_min,
                   q.pwm_max, q.pwm_rate_limit_per_s, g.static_friction, g.kinetic_friction, g.crash_speed_mps,
                   g.lift_tolerance, q.motor_gain_n, q.hover_pwm, q.motor_bandwidth_rad_s, q.arm_m,
                   q.thrust_to_moment_m], dtype=np.float64)
    return qp, np.ascontiguousarray(mixer_matrix(q))


def battery_params(b: BatteryDrain | None) -> np.ndarray:
    """``battery``: the drain's numbers, or ``B_NONE`` first for a full battery."""
    if b is None:
        return np.array([B_NONE, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    return np.array([b.start_s, b.end_s, b.start_v, b.end_v, b.full_v, b.reference_v, b.reference_effectiveness])


def plant_state() -> np.ndarray:
    s = np.zeros(N_PLANT_STATE)
    s[P_IMPACT] = math.nan
    return s
