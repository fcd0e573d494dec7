"""The telemetry stream schedule's old address: it lives in :mod:`uvpilot.supervisor.streams` now."""

from uvpilot.supervisor.streams import DEFAULT_INTERVALS_S, StreamSchedule

__all__ = ["StreamSchedule", "DEFAULT_INTERVALS_S"]
