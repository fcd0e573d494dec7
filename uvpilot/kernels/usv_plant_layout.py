"""The simulated USV's arrays as :mod:`uvpilot.kernels.usv_plant`'s kernels read them, and the tables built
from a vessel and a world: their columns (``V_*``, ``A_*``, ``AS_*``, ``FAULT_*``, ``D_*``, ``LP_*``, ``Z_*``)
and the functions that fill them.

Apart from the kernels because it needs no numba: a plant that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) builds its arrays from here and never loads it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uvpilot.models.disturbance import DISTURBANCE_AXES, DisturbanceSpec
from uvpilot.models.faults import FaultSpec
from uvpilot.models.lpv_usv import LpvUsvParams
from uvpilot.models.vessel import ActuatorParams, VesselParams

__all__ = ["vessel_params", "actuator_params", "fault_table", "disturbance_table", "lpv_params", "payload_table"]

V_M11, V_M22, V_M33, V_D11, V_D22, V_D33, V_MOMENT_PER_UNIT, V_S_LO, V_S_HI, V_P_LO, V_P_HI = range(11)
A_LO, A_HI, A_A, A_B, A_RATE = range(5)
AS_POSITION, AS_OUTPUT, AS_SATURATED, AS_RATE_SATURATED, AS_COMMAND = range(5)
N_ACTUATOR_STATE = 5
FAULT_KIND, FAULT_START, FAULT_END, FAULT_VALUE, FAULT_STUCK, FAULT_STUCK_SET = range(6)
N_FAULT_COLUMNS = 6
LOE, BIAS, STUCK, OUTAGE = 0, 1, 2, 3
_FAULT_CODES = {"loe": LOE, "bias": BIAS, "stuck": STUCK, "outage": OUTAGE}
D_AXIS, D_AMPLITUDE, D_OMEGA, D_START, D_END, D_MASS = range(6)
N_DISTURBANCE_COLUMNS = 6
# plant state: n, e, psi, u, v, r
N_STATE = 6
#: the model a plant integrates: :func:`plant_step` or :func:`lpv_plant_step`
DYNAMICS_3DOF, DYNAMICS_LPV = 0, 1
LP_M11_OFFSET, LP_M33, LP_D11, LP_D33_0, LP_D33_PER_KG, LP_N_THETA = range(6)
# (178)'s state and the position
Z_U, Z_PSI, Z_R, Z_N, Z_E = range(5)
N_LPV_STATE = 5



def vessel_params(vessel: VesselParams) -> np.ndarray:
    s_lo, s_hi = vessel.steering.actuator.bounds
    p_lo, p_hi = vessel.propulsion.actuator.bounds
    return np.array([vessel.m11, vessel.m22, vessel.m33, vessel.d11, vessel.d22, vessel.d33,
                     vessel.steering.moment_per_unit, s_lo, s_hi, p_lo, p_hi], dtype=np.float64)


def actuator_params(params: ActuatorParams) -> np.ndarray:
    lo, hi = params.bounds
    return np.array([lo, hi, params.a_per_s, params.b_per_s, params.rate_limit], dtype=np.float64)


def lpv_params(p: LpvUsvParams) -> np.ndarray:
    """The coefficients of :class:`uvpilot.models.lpv_usv.LpvUsvModel` the plant integrates (``LP_*``)."""
    return np.array([p.m11_offset_kg, p.m33_kg, p.d11, p.d33_0, p.d33_per_kg, p.rudder_moment_per_rad_nm],
                    dtype=np.float64)


def payload_table(mass_kg: float, changes: tuple | list) -> np.ndarray:
    """``SimulatedUsv.mass_at``'s schedule: the start mass from -inf, then each (t_s, mass_kg) change."""
    t = np.zeros((len(changes) + 1, 2))
    t[0] = (-math.inf, mass_kg)
    for i, c in enumerate(changes):
        t[i + 1] = (c.t_s, c.mass_kg)
    return t


def disturbance_table(specs: Sequence[DisturbanceSpec], vessel: VesselParams) -> np.ndarray:
    """``sim.disturbances`` as rows of ``D_*`` columns, in their order (:func:`plant_step`'s ``forces``)."""
    rows = np.zeros((len(specs), N_DISTURBANCE_COLUMNS))
    for k, d in enumerate(specs):
        i = DISTURBANCE_AXES.index(d.axis)
        rows[k] = (i, d.amplitude, d.omega_rad_s if d.kind == "sine" else 0.0, d.start_s, d.end_s,
                   (vessel.m11, vessel.m22, vessel.m33)[i])
    return rows



def fault_table(faults: tuple[FaultSpec, ...] | list[FaultSpec]) -> np.ndarray:
    """The faults of one actuator in the order they compose, stuck values not yet frozen."""
    t = np.zeros((len(faults), N_FAULT_COLUMNS))
    for i, f in enumerate(faults):
        t[i] = (_FAULT_CODES[f.kind], f.start_s, f.end_s, math.nan if f.value is None else f.value, 0.0, 0.0)
    return t

