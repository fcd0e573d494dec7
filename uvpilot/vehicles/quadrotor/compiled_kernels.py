"""The kernels the quadrotor's compiled inner laws and plant step: :func:`quad_kernels`."""

from __future__ import annotations

import logging
from typing import Any

from uvpilot.vehicles.kernel_warmup import built_or_jit_kernels

__all__ = ["quad_kernels"]

log = logging.getLogger(__name__)


def quad_kernels() -> Any:
    """The quadrotor's step kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``quadrotor``: the
    steps of quad-baseline, quad-normal, quad-aftc, quad-lpv and quad-lqr, quad-fuzzy, and the plant's step,
    effectiveness and mass) when they are, else numba's under the same names, compiled or loaded now
    (:func:`uvpilot.vehicles.kernel_warmup.built_or_jit_kernels`): one extension for a daemon and a SITL."""
    return built_or_jit_kernels("quadrotor", "quadrotor", log)
