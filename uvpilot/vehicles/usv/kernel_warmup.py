"""Compile or load the USV kernels a process needs before its loop runs, saying so when the cache is cold."""

from __future__ import annotations

import logging
import time

__all__ = ["WARM_PARTS", "warm_announced"]

#: what each kind of process steps -> the :mod:`uvpilot.kernels.warm` function that loads it
WARM_PARTS = {"gnc": "warm_gnc_kernels", "plant": "warm_plant_kernels", "loop": "warm_loop_kernel",
              "all": "warm_kernels"}


def warm_announced(log: logging.Logger, part: str = "all") -> None:
    """Load ``part``'s kernels now (:data:`WARM_PARTS`: a daemon's pipeline needs only ``gnc``, a SITL's
    plant only ``plant``); a compile (a cold cache) is logged on ``log``, with its time."""
    from uvpilot.kernels import warm
    from uvpilot.kernels.cache import kernel_cache_dir

    if part not in WARM_PARTS:
        raise ValueError(f"kernel part must be one of {sorted(WARM_PARTS)}, got {part!r}")
    cold = not warm.kernels_cached()
    if cold:
        log.warning("compiling the GNC kernels (once: later starts load them from %s)", kernel_cache_dir())
    t0 = time.perf_counter()
    getattr(warm, WARM_PARTS[part])()
    took_s = time.perf_counter() - t0
    if cold or took_s > 2.0:  # a cache numba found stale compiles too
        log.warning("GNC kernels ready in %.1f s", took_s)
