"""The small exception hierarchy every uvpilot layer raises.

Each subclasses the builtin it refines, so callers that only know Python's
exceptions still catch them.
"""

from __future__ import annotations

__all__ = ["UvpilotError", "MissionError", "ConfigError", "LinkError", "SynthesisError"]


class UvpilotError(Exception):
    """Base of every error uvpilot raises on purpose."""


class MissionError(UvpilotError, ValueError):
    """A user file (mission, config, vessel) is wrong.

    Parameters
    ----------
    message:
        What is wrong and what was expected, e.g. "expected a number > 0, got -1".
    file, line:
        Where; ``line`` is 1-based. Either may be None when unknown.
    field:
        Dotted path of the offending key, e.g. ``sim.current.speed_mps``.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.line = line
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        where = self.file or "<input>"
        if self.line is not None:
            where = f"{where}:{self.line}"
        what = f"{self.field}: {self.message}" if self.field else self.message
        return f"{where}: {what}"


class ConfigError(MissionError):
    """A service configuration file is wrong (same reporting as MissionError)."""


class LinkError(UvpilotError, ConnectionError):
    """A MAVLink connection could not be opened or was lost."""


class SynthesisError(UvpilotError, ArithmeticError):
    """A controller or observer design problem has no acceptable solution."""
