"""A boat's failsafe actions when its configuration names none.

It cuts the thrust when the autopilot link or the navigation is lost (it drifts to a
stop), holds at a fence and on an actuator failure, returns on a low battery, and only
warns when the ground station is lost (ArduPilot Rover's FS_GCS_ENABLE 0).
"""

from __future__ import annotations

from types import MappingProxyType

from uvpilot.vehicles.failsafe_actions import Action, Cause

__all__ = ["USV_FAILSAFE_DEFAULTS"]

USV_FAILSAFE_DEFAULTS = MappingProxyType({
    Cause.GCS_LOST: Action.CONTINUE,
    Cause.AUTOPILOT_LOST: Action.STOP_THRUST,
    Cause.NAV_STALE: Action.STOP_THRUST,
    Cause.GEOFENCE: Action.HOLD,
    Cause.BATTERY_LOW: Action.RETURN,
    Cause.ACTUATOR_FAULT: Action.HOLD,
})
