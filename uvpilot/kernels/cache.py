"""Where numba keeps the compiled kernels: ``$XDG_CACHE_HOME/uvpilot/kernels/DIGEST`` (:func:`kernel_cache_dir`).

Beside the LMI designs (:func:`uvpilot.control.synthesis_cache.default_cache_dir`), never in the
source tree or the working directory. numba picks a function's cache location when it is decorated,
so :func:`use_user_cache_dir` runs when :mod:`uvpilot.kernels.jit` is first imported, which every kernel
module imports its ``njit`` from.

DIGEST (:func:`kernel_sources_digest`) names the kernels' sources. numba checks a cached function
against its own source file only, but a kernel that calls a kernel of another module has that
callee compiled into it: after the callee's module changes (an edit, an upgrade of uvpilot) the
caller's cached code would still run the old callee. A directory per version of the sources
makes any change start from an empty cache, which :func:`uvpilot.kernels.warm.kernels_cached` sees.
A directory of another version (about 20 MB with every part warmed) is removed when no process has
used it for :data:`IDLE_DAYS` days (:func:`remove_idle_kernel_dirs`, run when a part is first warmed
into a new directory): an upgraded uvpilot leaves its old code behind, and two installations used
side by side keep theirs.

Inside that directory the cache does not depend on where uvpilot is installed: see
:mod:`uvpilot.kernels.cache_locator`.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from pathlib import Path

__all__ = ["AOT_DIR", "IDLE_DAYS", "kernel_cache_dir", "kernel_sources_digest", "remove_idle_kernel_dirs",
           "use_user_cache_dir"]

#: a kernel cache directory of another version unused for this long is removed
IDLE_DAYS = 30.0
_DIGEST_NAME = re.compile(r"[0-9a-f]{16}")
#: what numba and the warm-up write in a kernel cache directory: indexes, code (and their temporary
#: files while written) and the parts' marks
_CACHE_FILE = re.compile(r".+\.nb[ic](\..*)?|warmed-.+")
#: where numba's own locator filed them before uvpilot's (a hash of the source directory's path)
_OLD_LAYOUT_DIR = re.compile(r"kernels_[0-9a-f]{40}")
#: the kernels built ahead of time (:mod:`uvpilot.kernels.aot`): the directory and what it holds (the
#: extensions, their signatures or a failed build's reason, the build locks)
AOT_DIR = "aot"
_AOT_FILE = re.compile(r"uvpilot_aot_\w+\..+\.so|[a-z0-9-]+\..+\.(json|failed)|\.[a-z0-9-]+\.lock")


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


def remove_idle_kernel_dirs(directory: Path, now_s: float, idle_days: float = IDLE_DAYS) -> list[Path]:
    """Remove the kernel cache directories beside ``directory`` (other versions' DIGESTs) that no
    process has used for ``idle_days``, and return them.

    Used means the newest time stamp of the directory and its files: numba writes its code there and
    every warm-up touches its part's mark (:func:`uvpilot.kernels.warm.warm_part`). Only a directory
    named like a DIGEST that holds nothing but numba's cache files, the marks and the kernels built ahead
    of time (``aot/``, :mod:`uvpilot.kernels.aot`) is a kernel cache (the code of a version before
    :mod:`uvpilot.kernels.cache_locator` sits one level down, in ``kernels_<sha1>``); any other is left
    alone, as is one that cannot be read or removed.
    """
    removed: list[Path] = []
    try:
        siblings = [d for d in directory.parent.iterdir()
                    if d.name != directory.name and _DIGEST_NAME.fullmatch(d.name) and d.is_dir()]
    except OSError:
        return removed
    for d in sorted(siblings):
        try:
            entries = _cache_entries(d)
            if entries is None:
                continue
            last_used_s = max(p.stat().st_mtime for p in entries)
            if now_s - last_used_s > idle_days * 86400.0:
                shutil.rmtree(d)
                removed.append(d)
        except OSError:
            continue
    return removed


def _cache_entries(d: Path) -> list[Path] | None:
    """``d`` and everything in it when it holds only a kernel cache's files (else None)."""
    entries = [d]
    for p in d.iterdir():
        if p.is_dir() and _OLD_LAYOUT_DIR.fullmatch(p.name):
            inner = _cache_entries(p)
            if inner is None:
                return None
            entries += inner
        elif p.is_dir() and p.name == AOT_DIR:
            built = list(p.iterdir())
            if not all(f.is_file() and _AOT_FILE.fullmatch(f.name) for f in built):
                return None
            entries += [p, *built]
        elif p.is_file() and _CACHE_FILE.fullmatch(p.name):
            entries.append(p)
        else:
            return None
    return entries
