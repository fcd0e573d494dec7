"""Compile or load the USV kernels before a loop runs, saying so when the cache is cold."""

from __future__ import annotations

import logging
import time

__all__ = ["warm_announced"]


def warm_announced(log: logging.Logger) -> None:
    """:func:`uvpilot.kernels.warm.warm_kernels` now; a compile (a cold cache) is logged on ``log``, with its time."""
    from uvpilot.kernels.cache import kernel_cache_dir
    from uvpilot.kernels.warm import kernels_cached, kernels_loaded, warm_kernels

    if kernels_loaded():  # this process has them already (a campaign worker builds a pipeline per case)
        return
    cold = not kernels_cached()
    if cold:
        log.warning("compiling the GNC kernels (once: later starts load them from %s)", kernel_cache_dir())
    t0 = time.perf_counter()
    warm_kernels()
    took_s = time.perf_counter() - t0
    if cold or took_s > 2.0:  # a cache numba found stale compiles too
        log.warning("GNC kernels ready in %.1f s", took_s)
