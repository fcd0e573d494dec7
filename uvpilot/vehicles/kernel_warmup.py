"""Compile or load the kernels a process needs before its loop runs (any kind's), saying so when the cache is cold."""

from __future__ import annotations

import logging
import time
from typing import Any

__all__ = ["WARM_PARTS", "built_or_jit_kernels", "warm_announced"]

#: what each kind of process steps (:data:`uvpilot.kernels.warm.PART_NAMES`, named here so that a caller
#: need not import numba to check a name), and ``all``
WARM_PARTS = ("gnc", "plant", "loop", "fleet", "fixedwing", "fixedwing-loop", "quadrotor", "all")


def _loaded(part: str) -> bool:
    """Whether this process holds compiled code for each kernel that ``part``'s warm-up calls (numba's
    dispatchers keep what they loaded): then nothing can compile, and the cache need not be looked at."""
    from uvpilot.kernels import control, fw_loop, gnc, los, usv_loop, usv_plant

    kernels = {"gnc": (gnc.gnc_step, gnc.gnc_step_packed, gnc.aftc_gnc_step, gnc.sf_gnc_step, los.law_reset,
                       control.control_reset),
               "plant": (usv_plant.plant_step, usv_plant.lpv_plant_step, usv_plant.nav_values),
               "loop": (usv_loop.fly,), "fixedwing-loop": (fw_loop.fly,)}
    names = tuple(n for n in WARM_PARTS if n != "all") if part == "all" else (part,)
    if any(name not in kernels for name in names):  # the other parts' kernels are not listed here: ask the cache
        return False
    return all(k.signatures for name in names for k in kernels[name])


def warm_announced(log: logging.Logger, part: str = "all") -> None:
    """Load ``part``'s kernels now (:data:`WARM_PARTS`: a daemon's pipeline needs only ``gnc``, a SITL's
    plant only ``plant``); a compile (a cold cache) is logged on ``log``, with its time.

    Once a process holds them (a second pipeline or plant: a campaign builds one of each per case) the
    cache is not read again: that look costs milliseconds per call (tens with a large cache directory),
    the warm-up itself then microseconds."""
    from uvpilot.kernels import warm
    from uvpilot.kernels.cache import kernel_cache_dir

    if part not in WARM_PARTS:
        raise ValueError(f"kernel part must be one of {sorted(WARM_PARTS)}, got {part!r}")
    cold = not _loaded(part) and not (warm.kernels_cached() if part == "all" else warm.part_cached(part))
    if cold:
        log.warning("compiling the GNC kernels (once: later starts load them from %s)", kernel_cache_dir())
    t0 = time.perf_counter()
    if part == "all":
        warm.warm_kernels()
    else:
        warm.warm_part(part)
    took_s = time.perf_counter() - t0
    if cold or took_s > 2.0:  # a cache numba found stale compiles too
        log.warning("GNC kernels ready in %.1f s", took_s)


def built_or_jit_kernels(built_part: str, warm_part: str, log: logging.Logger) -> Any:
    """What a caller of ``built_part``'s kernels steps (:data:`uvpilot.kernels.aot.PARTS`), as a
    :class:`uvpilot.kernels.aot.PartKernels`: the extension built ahead of time when it is, else numba's
    dispatchers under the same names (:func:`uvpilot.kernels.aot.jit_kernels`), compiled or loaded now by
    ``warm_part``'s warm-up (a cold cache is logged on ``log``; that warm-up also builds the extension for the
    processes after this one)."""
    from uvpilot.kernels import aot

    built = aot.load(built_part)
    if built is not None:
        return aot.PartKernels(built_part, built)
    warm_announced(log, warm_part)
    return aot.PartKernels(built_part, aot.jit_kernels(built_part))
