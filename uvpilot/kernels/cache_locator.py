"""Where numba files each kernel's compiled code: in the kernel cache directory itself, wherever uvpilot lives.

numba's own locators file a function's code beside its source (``__pycache__``) or, with a
``NUMBA_CACHE_DIR``, under a hash of the source directory's absolute path, so the same sources
installed somewhere else (a wheel, another clone, a moved venv) would find nothing and compile
everything again. The kernel cache directory is already
one per version of the kernels' sources (:func:`uvpilot.kernels.cache.kernel_sources_digest`), and
numba checks each cached function against a hash of its source file's bytes, so code compiled
from identical sources is valid wherever they live.

This reaches into numba's cache internals (``numba.core.caching``: the locator base class and the
list of locator classes it tries in order), as numba 0.68 has them (the oldest version
pyproject.toml allows). :func:`install_kernel_locator` puts :class:`KernelCacheLocator` first in that
list.
"""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

from numba.core import caching

__all__ = ["KernelCacheLocator", "install_kernel_locator"]

#: the kernels' modules: the only sources :class:`KernelCacheLocator` files
_KERNELS_DIR = Path(__file__).resolve().parent


class KernelCacheLocator(caching.UserProvidedCacheLocator):
    """numba's cache locator for uvpilot's kernels: their files go straight into :attr:`directory`
    (:func:`uvpilot.kernels.cache.kernel_cache_dir`), not into a subdirectory named for a hash of the
    source directory's absolute path as numba's ``UserProvidedCacheLocator`` files them, and wherever
    ``numba.config.CACHE_DIR`` points.

    The kernel modules' names are unique, and numba names each function's files for its module,
    qualified name and first line, so one flat directory holds them all. Their freshness is numba's
    own: a hash of the source file's bytes (in the numba versions pyproject.toml allows), checked on
    every load. Functions outside :mod:`uvpilot.kernels` are left to numba's own locators.
    """

    #: where the kernels' code goes; set once per process by :func:`install_kernel_locator`
    directory: ClassVar[str] = ""

    def get_cache_path(self) -> str:
        return self.directory

    @classmethod
    def from_function(cls, py_func: object, py_file: str) -> "KernelCacheLocator | None":
        if not cls.directory or Path(py_file).resolve().parent != _KERNELS_DIR:
            return None
        locator = cls(py_func, py_file)
        try:
            locator.ensure_cache_path()
        except OSError:  # a directory this user cannot write: numba's own locators are tried next
            return None
        return locator


def install_kernel_locator(directory: Path) -> Path:
    """Have numba try :class:`KernelCacheLocator` first for every function it caches, filing the kernels'
    code in ``directory``; returns the directory in use (the first call's: kernels already decorated
    keep their locator). A user's own ``NUMBA_CACHE_LOCATOR_CLASSES`` list still wins: numba reads it
    in place of this list."""
    if not KernelCacheLocator.directory:
        KernelCacheLocator.directory = str(directory)
    locators = caching.CacheImpl._locator_classes
    if KernelCacheLocator not in locators:
        locators.insert(0, KernelCacheLocator)
    return Path(KernelCacheLocator.directory)
