"""The failsafe monitor's old address: it lives in :mod:`uvpilot.supervisor.failsafe` now."""

from uvpilot.supervisor.failsafe import (RESUMES_ON_CLEAR, Action, Cause, FailsafeDecision, FailsafeInputs,
                                         FailsafeMonitor, FailsafeParams, actuator_fault_unrecoverable)

__all__ = ["Cause", "Action", "RESUMES_ON_CLEAR", "FailsafeParams", "FailsafeInputs",
           "FailsafeDecision", "FailsafeMonitor", "actuator_fault_unrecoverable"]
