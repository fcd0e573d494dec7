"""Compiled twins of the USV's per-step numerics (numba ``@njit(cache=True)`` over flat float64 state).

Each kernel mirrors one reference function of :mod:`uvpilot.guidance`, :mod:`uvpilot.control` or
:mod:`uvpilot.models` operation for operation (the same order of floating-point operations, Python's
``min``/``max`` and ``math.hypot`` reproduced), so a compiled run and a reference run give the same
trajectory; ``tests/test_kernels*.py`` keep them equal. The readable Python stays the reference.

The compiled code is cached in the user's cache directory (:func:`uvpilot.kernels.cache.kernel_cache_dir`),
never in the source tree: each kernel module takes ``njit`` from :mod:`uvpilot.kernels.jit`, which
points numba there before any kernel is decorated. The package itself imports no numba, and neither
do the kernels' layout modules (``*_layout.py``: the arrays' columns and the builders that fill them),
so a USV or fixed-wing plant or daemon pipeline stepping kernels built ahead of time (:mod:`uvpilot.kernels.aot`)
starts without it.
"""

from uvpilot.kernels.cache import use_user_cache_dir

__all__ = ["use_user_cache_dir"]
