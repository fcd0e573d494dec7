"""Where numba keeps the compiled kernels: ``$XDG_CACHE_HOME/uvpilot/kernels/DIGEST`` (:func:`kernel_cache_dir`).

Beside the LMI designs (:func:`uvpilot.control.synthesis_cache.default_cache_dir`), never in the
source tree or the working directory. numba picks a function's cache location when it is decorated,
so :func:`use_user_cache_dir` runs when :mod:`uvpilot.kernels` is first imported, before any kernel
module is.

DIGEST (:func:`kernel_sources_digest`) names the kernels' sources. numba checks a cached function
against its own source file only, but a kernel that calls a kernel of another module has that
callee compiled into it: after the callee's module changes (an edit, an upgrade of uvpilot) the
caller's cached code would still run the old callee. A directory per version of the sources
makes any change start from an empty cache, which :func:`uvpilot.kernels.warm.kernels_cached` sees.
Directories of earlier versions are left for the user (about 20 MB each with every part warmed).

Inside that directory the cache does not depend on where uvpilot is installed: see
:mod:`uvpilot.kernels.cache_locator`.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

__all__ = ["kernel_cache_dir", "kernel_sources_digest", "use_user_cache_dir"]


def kernel_sources_digest() -> str:
    """16 hex digits of SHA-256 over the name and bytes of every module of :mod:`uvpilot.kernels`."""
    h = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        h.update(source.name.encode() + b"\0" + source.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def kernel_cache_dir() -> Path:
    """``BASE/uvpilot/kernels/DIGEST``: BASE is ``$NUMBA_CACHE_DIR`` when set (numba's own choice of a
    cache directory), else ``$XDG_CACHE_HOME``, else ``~/.cache`` (a relative directory in either
    variable is ignored); DIGEST is :func:`kernel_sources_digest`."""
    for var in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME"):
        given = os.environ.get(var, "")
        if given and Path(given).is_absolute():
            return Path(given) / "uvpilot" / "kernels" / kernel_sources_digest()
    return Path.home() / ".cache" / "uvpilot" / "kernels" / kernel_sources_digest()


def use_user_cache_dir() -> Path:
    """Have numba file the kernels' compiled code in :func:`kernel_cache_dir`
    (:func:`uvpilot.kernels.cache_locator.install_kernel_locator`) and return that directory.

    numba's own cache directory (``numba.config.CACHE_DIR``, for other code's functions) is left as
    it is. The first call's directory stands for the life of the process: a kernel's locator is
    chosen when it is decorated.
    """
    from uvpilot.kernels.cache_locator import install_kernel_locator

    return install_kernel_locator(kernel_cache_dir())
