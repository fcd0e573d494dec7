"""Designs from the cache only: the switch a process sets so that a design not yet cached is refused, not
solved, and the error it then meets.

The daemon flies its fallback law while a worker solves (uvpilot.service.design_worker); these two names
are what it needs of the cache, without importing the LMI machinery of :mod:`uvpilot.control.synthesis`
when every design is cached, or none is needed.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["CACHED_ONLY_ENV", "DesignNotCached"]

#: set to 1: a design that is not cached raises DesignNotCached instead of being solved
CACHED_ONLY_ENV = "UVPILOT_SYNTHESIS_CACHED_ONLY"


class DesignNotCached(LookupError):
    """A design that is not in the cache, met with :data:`CACHED_ONLY_ENV` set: it would be solved."""

    def __init__(self, kind: str, key: str, directory: Path) -> None:
        super().__init__(f"{kind} design {key[:12]} is not cached in {directory}")
        self.kind, self.key, self.directory = kind, key, directory
