"""The ``fw-mrac`` laws' arrays as :mod:`uvpilot.kernels.fw_mrac`'s kernels read them: the flags (``S_*``), the
parameters (``P_*``) and the diagnostics (``D_*``).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

__all__ = ["S_XM_SET", "S_OFFSET_SET", "S_OFFSET_PSI", "S_OFFSET_H", "N_FLAGS", "P_MU", "P_MU_MOD", "P_GAMMA_S",
           "P_GAMMA_1", "P_GAMMA_2", "P_GAMMA_3", "P_BOUND", "N_PARAMS", "D_E_NORM", "D_DEFICIENCY_NORM",
           "D_SATURATED", "D_DU", "N_DIAG"]

S_XM_SET, S_OFFSET_SET, S_OFFSET_PSI, S_OFFSET_H = range(4)
N_FLAGS = 4
P_MU, P_MU_MOD, P_GAMMA_S, P_GAMMA_1, P_GAMMA_2, P_GAMMA_3, P_BOUND = range(7)
N_PARAMS = 7
# diagnostics: the clip's (as fw_lqr's, without its saturation flag), then the law's
(D_Z_V, D_Z_CHI, D_Z_H, D_COURSE_ERROR, D_ALTITUDE_ERROR, D_COURSE_CLIPPED, D_ALTITUDE_CLIPPED, D_E_NORM,
 D_DEFICIENCY_NORM, D_SATURATED) = range(10)
D_DU = 10
N_DIAG = D_DU + 4
