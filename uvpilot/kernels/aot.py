"""Kernels compiled ahead of time (``numba.pycc``) into an extension module beside numba's cache.

A process that steps a part's kernels from Python pays numba's own set-up before its first step:
numba's import and its first cached-kernel load, 0.5-0.8 CPU-s (``benchmarks/bench_aot.py``), more than
the SITL's whole plant build otherwise takes. An extension built from the same kernels imports in
milliseconds and without numba.

:data:`PARTS` names what is exported: the entry kernels (by module) of one caller that owns every array
it passes (:class:`uvpilot.vehicles.usv.compiled_plant.CompiledUsv`, the daemon's
:class:`uvpilot.vehicles.usv.compiled_pipeline.CompiledGncPipeline`, and the fixed-wing's follower, pipeline
and plant in one part, :mod:`uvpilot.vehicles.fixedwing.compiled_kernels`, and the quadrotor's inner laws and
plant in another, :mod:`uvpilot.vehicles.quadrotor.compiled_kernels`). Each is exported
with the one signature numba's JIT gave it in this process's warm-up (:mod:`uvpilot.kernels.warm`), so
with the caller's own types: an export does not check its arguments' types (a wrong dtype or layout
would be read as the signature's), which is why only such callers step them, and why
``tests/test_aot_kernels.py`` requires the callers' calls to have exactly those types and the
extension's runs to be the JIT's to the bit.

:func:`build` writes ``DIR/aot/uvpilot_aot_<part><suffix>`` and ``<part><tag>.json`` (the signatures) into
:func:`uvpilot.kernels.cache.kernel_cache_dir` (one per version of the kernels' sources), built aside and
moved in whole, one process at a time; :func:`load` imports it, or returns None when it was not built;
:func:`jit_kernels` gives the same names as numba's dispatchers, for the caller to step instead.
Where it cannot be built (no C compiler, a numba without ``pycc``) the JIT flies on, the log says why,
and ``<part><tag>.failed`` (the reason) keeps later processes of this version from trying again
(:func:`settled`).
"""

from __future__ import annotations

import fcntl
import importlib.machinery
import importlib.util
import json
import logging
import os
import sys
import tempfile
import warnings
from pathlib import Path
from types import ModuleType, SimpleNamespace
from typing import Any

from uvpilot.kernels.cache import AOT_DIR, kernel_cache_dir

__all__ = ["PARTS", "PartKernels", "build", "exported_names", "extension_path", "jit_kernels", "load", "settled",
           "signatures"]

log = logging.getLogger(__name__)

#: part -> ((a kernel module, the kernels exported from it), ...); a name is exported once per part
PARTS: dict[str, tuple[tuple[str, tuple[str, ...]], ...]] = {
    "usv-plant": (("uvpilot.kernels.usv_plant", ("plant_step", "lpv_plant_step", "nav_values", "lpv_sync",
                                                 "mass_at")),),
    "usv-gnc": (("uvpilot.kernels.gnc", ("gnc_step_packed", "aftc_gnc_step", "lpv_gnc_step", "sf_gnc_step")),
                ("uvpilot.kernels.los", ("law_reset",)),
                ("uvpilot.kernels.control", ("control_reset",)),
                ("uvpilot.kernels.adaptive_ftc", ("decider_reset",)),
                ("uvpilot.kernels.lpv_ftc", ("lpv_reset", "report_reset")),
                ("uvpilot.kernels.sf_control", ("sf_reset",))),
    "fixedwing": (("uvpilot.kernels.fw_guidance", ("guidance_step",)),
                  ("uvpilot.kernels.los", ("law_reset",)),
                  ("uvpilot.kernels.fw_lqr", ("lqr_step",)),
                  ("uvpilot.kernels.fw_mrac", ("mrac_step",)),
                  ("uvpilot.kernels.fw_plant", ("plant_step", "nav_values", "surfaces_step"))),
    "quadrotor": (("uvpilot.kernels.quad_control", ("baseline_step", "normal_step", "aftc_step", "lpv_step")),
                  ("uvpilot.kernels.quad_fuzzy", ("fuzzy_step",)),
                  ("uvpilot.kernels.quad_plant", ("plant_step", "effectiveness", "mass_kg"))),
}


#: this interpreter's extension suffix (``.cpython-311-x86_64-linux-gnu.so``): what it was built for is in
#: every file's name, so two Pythons sharing a cache directory each build and load their own
_SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
_TAG = _SUFFIX.rsplit(".", 1)[0]


def _module_name(part: str) -> str:
    return "uvpilot_aot_" + part.replace("-", "_")


def _directory() -> Path:
    return kernel_cache_dir() / AOT_DIR


def _sidecar(part: str, what: str) -> Path:
    """``<part><tag>.json`` (the signatures) or ``.failed`` (why the build failed)."""
    return _directory() / f"{part}{_TAG}.{what}"


def _check(part: str) -> None:
    if part not in PARTS:
        raise ValueError(f"kernel part built ahead of time must be one of {', '.join(PARTS)}, got {part!r}")


def extension_path(part: str) -> Path | None:
    """Where ``part``'s extension is, or None when it was not built (for these kernels' sources)."""
    _check(part)
    path = _directory() / (_module_name(part) + _SUFFIX)
    return path if path.is_file() and _sidecar(part, "json").is_file() else None


def settled(part: str) -> bool:
    """Whether ``part`` was built, or its build failed for this version of the sources: nothing to try."""
    return extension_path(part) is not None or _sidecar(part, "failed").is_file()


def signatures(part: str) -> dict[str, str] | None:
    """Each exported kernel's signature as numba writes it (``<part>.json``), or None when not built."""
    if extension_path(part) is None:
        return None
    return dict(json.loads(_sidecar(part, "json").read_text(encoding="utf-8")))


def exported_names(part: str) -> tuple[str, ...]:
    """Every kernel ``part`` exports, in :data:`PARTS`' order."""
    _check(part)
    return tuple(name for _, names in PARTS[part] for name in names)


def jit_kernels(part: str) -> SimpleNamespace:
    """``part``'s exported kernels as numba's dispatchers (importing their modules, so numba), under the
    names the extension gives them: what a caller steps where the extension is not built."""
    _check(part)
    return SimpleNamespace(**{name: getattr(importlib.import_module(module), name)
                              for module, names in PARTS[part] for name in names})


class PartKernels:
    """One part's exported kernels under their names, taken from ``source`` (its extension, or
    :func:`jit_kernels`' dispatchers): what a pipeline or a plant holds and steps.

    Shared, never copied: a copy of a pipeline or plant (``copy.deepcopy``) steps the same kernels, as a
    module and numba's dispatchers cannot be copied. Each kernel is an attribute of its own, so a step's
    call costs what the source's would."""

    def __init__(self, part: str, source: Any) -> None:
        self.part = part
        self.source = source
        for name in exported_names(part):
            setattr(self, name, getattr(source, name))

    def __copy__(self) -> PartKernels:
        return self

    def __deepcopy__(self, memo: dict) -> PartKernels:
        return self


#: the parts whose every caller's first step reaches BLAS or LAPACK (np.dot of arrays, np.linalg.solve: the
#: quadrotor's laws, fw_mrac): numba's code imports scipy's wrappers (scipy.linalg.cython_blas and
#: cython_lapack) on the first call of a function that uses them, 0.2-0.3 s; :func:`load` imports them, so
#: a daemon's or a SITL's first step (in its loop, armed) does not (tests/test_daemon_imports.py). The USV's
#: gnc part is not here: its ALOS steps use neither, and a daemon flying its 4.4 laws imports scipy at start
#: with the reference law (uvpilot.control.lpv_ftc), one flying its 3.2 laws with their design (so their first
#: step, sf_control's np.dot, imports nothing: tests/test_daemon_imports.py)
LAPACK_PARTS = frozenset({"quadrotor", "fixedwing"})


def load(part: str) -> ModuleType | None:
    """``part``'s extension, imported (numba is not), or None when it was not built or does not load."""
    name = _module_name(part)
    if name in sys.modules:
        return sys.modules[name]
    path = extension_path(part)
    if path is None:
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        return None
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except ImportError as exc:  # built for another interpreter or machine: the JIT flies
        log.warning("kernels built ahead of time in %s do not load (%s); compiling them instead", path, exc)
        return None
    sys.modules[name] = module
    if part in LAPACK_PARTS:
        import scipy.linalg.cython_lapack  # noqa: F401  (see LAPACK_PARTS)
    try:  # its time is the cache's last use (uvpilot.kernels.cache.remove_idle_kernel_dirs)
        os.utime(_sidecar(part, "json"))
    except OSError:
        pass
    return module


def build(part: str) -> Path | None:
    """Build ``part``'s extension from its kernels' signatures in this process, unless it is built.

    Each exported kernel must hold exactly one signature (its part's warm-up ran here, see the module
    docstring); returns the extension's path, or None (logged) when it cannot be built or another process
    is building it now.
    """
    _check(part)
    if settled(part):
        return extension_path(part)
    kernels = jit_kernels(part)
    exports = {}
    for name in exported_names(part):
        dispatcher = getattr(kernels, name)
        if len(dispatcher.signatures) != 1:
            log.warning("kernel part %s not built ahead of time: %s holds %d signatures, not 1", part, name,
                        len(dispatcher.signatures))
            return None
        sig = dispatcher.signatures[0]
        exports[name] = dispatcher.overloads[sig].signature
    target = _directory()
    try:
        target.mkdir(parents=True, exist_ok=True)
        with open(target / f".{part}.lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return None  # another process builds it; this one flies on the JIT
            if settled(part):
                return extension_path(part)
            try:
                return _compile(part, kernels, exports, target)
            except Exception as exc:  # noqa: BLE001 - no C compiler, no pycc: the JIT flies on, as it did
                _sidecar(part, "failed").write_text(f"{type(exc).__name__}: {exc}\n", encoding="utf-8")
                raise
    except Exception as exc:  # noqa: BLE001 - the above, or a cache directory that cannot be written
        log.warning("kernel part %s not built ahead of time (numba's JIT steps it): %s", part, exc)
        return None


def _warnings_and_above(record: logging.LogRecord) -> bool:
    return record.levelno >= logging.WARNING


def _compile(part: str, kernels: SimpleNamespace, exports: dict, target: Path) -> Path:
    # pycc logs each compiler command line at INFO (its toolchain check too), and sets that logger's level
    # itself: a filter on it holds
    compiler_log = logging.getLogger("compilers.C.base")
    compiler_log.addFilter(_warnings_and_above)
    try:
        return _compile_quietly(part, kernels, exports, target)
    finally:
        compiler_log.removeFilter(_warnings_and_above)


def _compile_quietly(part: str, kernels: SimpleNamespace, exports: dict, target: Path) -> Path:
    from numba.core.errors import NumbaPendingDeprecationWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaPendingDeprecationWarning)
        from numba.pycc import CC
    cc = CC(_module_name(part))
    for name, signature in exports.items():
        cc.export(name, signature)(getattr(kernels, name).py_func)
    with tempfile.TemporaryDirectory(dir=target) as tmp:
        cc.output_dir = tmp
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cc.compile()
        final = target / (_module_name(part) + _SUFFIX)
        (Path(tmp) / final.name).replace(final)
        sidecar = Path(tmp) / "signatures.json"
        sidecar.write_text(json.dumps({name: str(sig) for name, sig in exports.items()}, indent=1), encoding="utf-8")
        sidecar.replace(_sidecar(part, "json"))  # last: extension_path needs both
    return final
