"""The kernels the fixed-wing's compiled follower, pipeline and plant step: :func:`fixedwing_kernels`."""

from __future__ import annotations

import logging
from typing import Any

from uvpilot.vehicles.kernel_warmup import built_or_jit_kernels

__all__ = ["fixedwing_kernels"]

log = logging.getLogger(__name__)


def fixedwing_kernels() -> Any:
    """The fixed-wing's step kernels built ahead of time (:mod:`uvpilot.kernels.aot`, part ``fixedwing``: the
    guidance step and its law's reset, ``fw-lqr``'s and ``fw-mrac``'s steps, the plant's step, navigation and
    surfaces) when they are, else numba's under the same names, compiled or loaded now
    (:func:`uvpilot.vehicles.kernel_warmup.built_or_jit_kernels`): one extension for a daemon and a SITL."""
    return built_or_jit_kernels("fixedwing", "fixedwing", log)
