"""The LOS laws' arrays as :mod:`uvpilot.kernels.los`'s kernels read them: the law codes, the
parameters (``P_*``), the state (``S_*``) and the diagnostics (``D_*``).

Apart from the kernels because it needs no numba: a process that steps kernels built ahead of time
(:mod:`uvpilot.kernels.aot`) can build and read its arrays from here without loading numba.
"""

from __future__ import annotations

import numpy as np

from uvpilot.guidance.params import GuidanceParams

__all__ = ["LOS", "ILOS", "ALOS", "LAW_CODES", "law_params", "law_state"]

LOS, ILOS, ALOS = 0, 1, 2
LAW_CODES = {"los": LOS, "ilos": ILOS, "alos": ALOS}

# law parameters
P_SIGMA, P_K_O, P_KAPPA, P_BETA_MIN, P_BETA_MAX = range(5)
N_PARAMS = 5
# law state
S_Y_INT, S_EPS_HAT, S_EPS_HAT_SET, S_BETA_HAT = range(4)
N_STATE = 4
# diagnostics
D_PSI_REL, D_Y_INT, D_INTEGRAL_OFFSET, D_BETA_HAT, D_EPS_HAT, D_EPS_TILDE, D_ALPHA, D_OMEGA, D_PROJECTED = range(9)
N_DIAG = 9


def law_params(params: GuidanceParams) -> np.ndarray:
    """The numbers every law reads (the ones of the laws not flown are there too, unused)."""
    a = params.alos
    return np.array([params.ilos.sigma, a.k_o, a.kappa, a.beta_min_rad, a.beta_max_rad], dtype=np.float64)


def law_state() -> np.ndarray:
    return np.zeros(N_STATE)
