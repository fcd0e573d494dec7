"""The fixed-wing plant's arrays as :mod:`uvpilot.kernels.fw_plant`'s kernels read them: the fault table's
columns (``F_*``) and kinds, the position array (``POS_*``), the crash codes, the truth row's columns, and
:func:`fault_table`, which packs a list of faults.

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uvpilot.models.fixedwing import SURFACE_NAMES, SurfaceFault

__all__ = ["F_SURFACE", "F_KIND", "F_START", "F_END", "F_VALUE", "F_FROZEN", "F_FROZEN_VALUE", "N_FAULT_COLUMNS",
           "STUCK", "FLOATING", "OUTAGE", "LOE", "POS_N", "POS_E", "POS_UP", "NO_CRASH", "BELOW_GROUND",
           "TRUTH_COLUMNS", "fault_table"]

F_SURFACE, F_KIND, F_START, F_END, F_VALUE, F_FROZEN, F_FROZEN_VALUE = range(7)
N_FAULT_COLUMNS = 7
STUCK, FLOATING, OUTAGE, LOE = 0, 1, 2, 3
_KIND_CODES = {"stuck": STUCK, "floating": FLOATING, "outage": OUTAGE, "loe": LOE}
#: the position array: north, east (m) and up (m, the altitude)
POS_N, POS_E, POS_UP = range(3)
#: :func:`uvpilot.kernels.fw_plant.crash_code`: no crash, below the ground; an envelope limit k gives 1 + k
NO_CRASH, BELOW_GROUND = -1, 0


def fault_table(faults: Sequence[SurfaceFault]) -> np.ndarray:
    """One row per fault in list order: surface index, kind code, start, end, value (NaN: none),
    whether a stuck fault has frozen its value and that value."""
    rows = [[float(SURFACE_NAMES.index(f.surface)), float(_KIND_CODES[f.kind]), f.start_s, f.end_s,
             math.nan if f.value is None else float(f.value), 0.0, 0.0] for f in faults]
    return np.array(rows, dtype=np.float64).reshape(len(rows), N_FAULT_COLUMNS)


#: the columns :func:`uvpilot.kernels.fw_plant.truth_row` writes, in order (the first of the fixed-wing trace's)
TRUTH_COLUMNS = ("t_s", "north_m", "east_m", "up_m", "airspeed_mps", "course_rad", "alpha_rad", "q_rad_s", "theta_rad",
                 "beta_rad", "p_rad_s", "r_rad_s", "phi_rad", "psi_rad", "elevator_rad", "throttle_rad", "aileron_rad",
                 "rudder_rad", "surface_saturated")
