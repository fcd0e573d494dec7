"""The ``fw-lqr`` law's arrays as :mod:`uvpilot.kernels.fw_lqr`'s kernels read them: the diagnostics
(``D_*``, :data:`DIAG_KEYS`) and the error clip's limits (:func:`clip_params`).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

__all__ = ["D_Z_V", "D_Z_CHI", "D_Z_H", "D_COURSE_ERROR", "D_ALTITUDE_ERROR", "D_SATURATED", "D_COURSE_CLIPPED",
           "D_ALTITUDE_CLIPPED", "N_DIAG", "DIAG_KEYS", "clip_params"]

D_Z_V, D_Z_CHI, D_Z_H, D_COURSE_ERROR, D_ALTITUDE_ERROR, D_SATURATED, D_COURSE_CLIPPED, D_ALTITUDE_CLIPPED = range(8)
N_DIAG = 8
#: the reference law's diagnostics, in the order of the D_ indices
DIAG_KEYS = ("z_v_m", "z_chi_rad_s", "z_h_m_s", "course_error_rad", "altitude_error_m", "saturated", "course_clipped",
             "altitude_clipped")


def clip_params(course_error_limit_rad: float, altitude_error_limit_m: float, speed_error_limit_mps: float) -> np.ndarray:
    """A :class:`uvpilot.control.fixedwing_tracking.TrackingClip`'s three limits as the kernel reads them."""
    return np.array([course_error_limit_rad, altitude_error_limit_m, speed_error_limit_mps], dtype=np.float64)
