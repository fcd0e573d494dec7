"""The words failsafes are written in: what can go wrong (:class:`Cause`) and what a vehicle does (:class:`Action`).

They sit below the vehicle kinds because every kind states its default action for each
cause (:attr:`uvpilot.vehicles.kind.VehicleKind.failsafe_defaults`); the state machine that
selects among them is :mod:`uvpilot.supervisor.failsafe`.
"""

from __future__ import annotations

from enum import Enum, IntEnum

__all__ = ["Cause", "Action"]


class Cause(str, Enum):
    GCS_LOST = "ground station lost"  # no HEARTBEAT within gcs_timeout_s
    AUTOPILOT_LOST = "autopilot link lost"
    NAV_STALE = "navigation data stale"
    GEOFENCE = "geofence breach"
    BATTERY_LOW = "battery low"
    ACTUATOR_FAULT = "actuator failure"  # beyond compensation: VehicleKind.actuator_failed


class Action(IntEnum):
    """Ordered by severity: the larger wins."""

    CONTINUE = 0
    RETURN = 1
    HOLD = 2
    LAND = 3  # a vehicle that can land only: descend where it is, motors idle once landed
    STOP_THRUST = 4
