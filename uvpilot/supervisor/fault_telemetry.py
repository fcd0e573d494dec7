"""Fault telemetry: the pipeline's fault estimates as NAMED_VALUE_FLOAT, a STATUSTEXT per new decision.

Pure. The supervisor hands :meth:`FaultTelemetry.note` what the pipeline's
``fault_estimates()`` returned after each GNC step, with the navigation frame's time; it
returns the STATUSTEXTs of the decisions that changed (a channel's ``DET_`` flag rising:
"fault detected", WARNING; its ``ISO_`` flag rising: "fault isolated", ERROR; a ``DET_`` flag
falling: "fault cleared", NOTICE); :meth:`FaultTelemetry.detected` clears SYS_STATUS's
MOTOR_OUTPUTS health bit (:mod:`uvpilot.supervisor.health`) while any channel is detected.
:meth:`FaultTelemetry.messages` gives the latest values
as NAMED_VALUE_FLOAT messages stamped with that frame's time, which the supervisor sends
at ``telemetry.fault_rate_hz`` (the NAMED_VALUE_FLOAT stream of
:mod:`uvpilot.supervisor.streams`, so MAV_CMD_SET_MESSAGE_INTERVAL(251) changes it too).
They go into the ground-station .tlog as every message sent does. docs/mavlink.md "Fault
telemetry" lists the names.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.telemetry import time_boot_ms

__all__ = ["FaultTelemetryParams", "FaultTelemetry", "DETECTED", "ISOLATED"]

#: the prefixes of the decision flags (uvpilot.vehicles.fault_report)
DETECTED, ISOLATED = "DET_", "ISO_"


@dataclass(frozen=True)
class FaultTelemetryParams:
    """``telemetry:`` of a service configuration: NAMED_VALUE_FLOATs of the fault estimates per second
    (0: none, until a SET_MESSAGE_INTERVAL asks for them)."""

    fault_rate_hz: float = 2.0


class FaultTelemetry:
    """The latest fault estimates of one vehicle and the decisions already told."""

    def __init__(self) -> None:
        self._values: dict[str, float] = {}
        self._t_s = 0.0
        self._told: dict[str, bool] = {}

    def note(self, values: Mapping[str, float], t_s: float) -> list[tuple[int, str]]:
        """Keep ``values`` (of the step at ``t_s``); the (severity, text) of each decision that changed."""
        self._values, self._t_s = dict(values), t_s
        estimates = ", ".join(f"{n} {v:.3g}" for n, v in values.items() if not n.startswith((DETECTED, ISOLATED)))
        out: list[tuple[int, str]] = []
        for name, v in values.items():
            if not name.startswith((DETECTED, ISOLATED)):
                continue
            on, was = v == 1.0, self._told.get(name, False)
            self._told[name] = on
            channel = name[len(DETECTED):]
            if on and not was:
                if name.startswith(DETECTED):
                    out.append((mavlink2.MAV_SEVERITY_WARNING, f"uvpilot: fault detected: {channel} ({estimates})"))
                else:
                    out.append((mavlink2.MAV_SEVERITY_ERROR, f"uvpilot: fault isolated: {channel}"))
            elif was and not on and name.startswith(DETECTED):
                out.append((mavlink2.MAV_SEVERITY_NOTICE, f"uvpilot: fault cleared: {channel} ({estimates})"))
        return out

    def detected(self) -> bool:
        """Whether the latest decisions hold a fault detected on any channel."""
        return any(v == 1.0 for n, v in self._values.items() if n.startswith(DETECTED))

    def messages(self) -> list[Any]:
        """NAMED_VALUE_FLOAT of every latest value, stamped with its step's time (none before a step)."""
        t_ms = time_boot_ms(self._t_s)
        return [mavlink2.MAVLink_named_value_float_message(t_ms, name.encode("ascii"), float(v))
                for name, v in self._values.items()]
