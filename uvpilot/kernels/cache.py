"""Where numba keeps the compiled kernels: ``$XDG_CACHE_HOME/uvpilot/kernels`` (else ``~/.cache/uvpilot/kernels``).

Beside the LMI designs (:func:`uvpilot.control.synthesis_cache.default_cache_dir`), never in the
source tree or the working directory. numba reads its cache directory when a kernel is decorated,
so :func:`use_user_cache_dir` runs when :mod:`uvpilot.kernels` is first imported, before any kernel
module is.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["kernel_cache_dir", "use_user_cache_dir"]


def kernel_cache_dir() -> Path:
    """``$XDG_CACHE_HOME/uvpilot/kernels``, else ``~/.cache/uvpilot/kernels`` (a relative XDG_CACHE_HOME is ignored)."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "uvpilot" / "kernels"


def use_user_cache_dir() -> Path:
    """Point numba's cache at :func:`kernel_cache_dir` unless ``NUMBA_CACHE_DIR`` already names one.

    Returns the directory numba will use. Safe to call again (the choice made first stands for
    kernels already decorated).
    """
    given = os.environ.get("NUMBA_CACHE_DIR", "")
    directory = Path(given) if given else kernel_cache_dir()
    os.environ["NUMBA_CACHE_DIR"] = str(directory)
    import numba  # after the variable is set: numba reads it at import

    numba.config.CACHE_DIR = str(directory)  # numba was imported earlier by someone else
    return directory
