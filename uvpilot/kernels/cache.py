"""Where numba keeps the compiled kernels: ``$XDG_CACHE_HOME/uvpilot/kernels/DIGEST`` (else under ``~/.cache``).

Beside the LMI designs (:func:`uvpilot.control.synthesis_cache.default_cache_dir`), never in the
source tree or the working directory. numba reads its cache directory when a kernel is decorated,
so :func:`use_user_cache_dir` runs when :mod:`uvpilot.kernels` is first imported, before any kernel
module is.

DIGEST (:func:`kernel_sources_digest`) names the kernels' sources. numba checks a cached function
against its own file's time stamp only, but a kernel that calls a kernel of another module has that
callee compiled into it: after the callee's module changes (an edit, an upgrade of uvpilot) the
caller's cached code would still run the old callee. A directory per version of the sources
makes any change start from an empty cache, which :func:`uvpilot.kernels.warm.kernels_cached` sees.
Directories of earlier versions are left for the user (a few megabytes each).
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
    """``$XDG_CACHE_HOME/uvpilot/kernels/DIGEST``, else ``~/.cache/uvpilot/kernels/DIGEST`` (a relative
    XDG_CACHE_HOME is ignored); DIGEST is :func:`kernel_sources_digest`."""
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    base = Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"
    return base / "uvpilot" / "kernels" / kernel_sources_digest()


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
