"""numba's ``njit`` for uvpilot's kernel modules, with the kernel cache in place first.

numba picks a function's cache location when it is decorated (:mod:`uvpilot.kernels.cache`), so every
kernel module takes ``njit`` from here: importing this module points numba at
:func:`uvpilot.kernels.cache.kernel_cache_dir` (and imports numba). The package :mod:`uvpilot.kernels`
itself imports no numba: a process that steps kernels built ahead of time (:mod:`uvpilot.kernels.aot`)
and reads only their arrays' layout (:mod:`uvpilot.kernels.usv_plant_layout`) never loads it.
"""

from __future__ import annotations

from uvpilot.kernels.cache import use_user_cache_dir

use_user_cache_dir()

from numba import njit  # noqa: E402 - after the locator, which must be in place before any kernel is decorated

__all__ = ["njit"]
