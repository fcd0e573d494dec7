"""Which engine flies a vehicle's per-step numerics: the compiled kernels (:mod:`uvpilot.kernels`) or the
Python reference they are twins of. Every kind reads the choice the same way (:func:`engine_of`)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any, TypeVar

__all__ = ["ENGINES", "engine_of", "on_engine"]

T = TypeVar("T")

#: the engines a ``sim.engine`` or ``loop.engine`` may name
ENGINES = ("compiled", "reference")


def engine_of(settings: Any) -> str:
    """``loop.engine`` of a service configuration, ``sim.engine`` of a mission (compiled without a sim)."""
    engine = getattr(settings, "engine", None)
    if engine is not None:
        return str(engine)
    sim = getattr(settings, "sim", None)
    return "compiled" if sim is None else str(sim.engine)


def on_engine(engine: str, refusal: Callable[[], str | None], compiled: Callable[[], T], reference: Callable[[], T],
              log: logging.Logger, what: str, *, setting: str = "engine") -> T:
    """``compiled()`` when ``engine`` is ``compiled`` and ``refusal()`` finds nothing against it, else
    ``reference()``; when compiled was asked for and refused, the log says why (``WHAT: reference engine:
    REASON``). Raises ValueError naming ``setting`` for an engine not in :data:`ENGINES`."""
    if engine not in ENGINES:
        raise ValueError(f"{setting} must be one of {ENGINES}, got {engine!r}")
    if engine == "compiled":
        reason = refusal()
        if reason is None:
            return compiled()
        log.warning("%s: reference engine: %s", what, reason)
    return reference()
