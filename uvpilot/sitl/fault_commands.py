"""MAV_CMD_INJECT_FAILURE as the SITL understands it (documented in docs/sitl.md).

param1 failure unit: FAILURE_UNIT_SYSTEM_SERVO (102) is the steering actuator
("rudder"), FAILURE_UNIT_SYSTEM_MOTOR (101) the propulsion ("thrust").
param2 failure type: FAILURE_TYPE_OK (0) clears that unit's faults, OFF (1) outage,
STUCK (2) stuck at the present position, WRONG (4) bias of param4 (actuator units),
SLOW (5) loss of effectiveness of param4 (a fraction in [0, 1]).
param3 instance: 0 (all) or 1. The fault starts at the SITL's present time and lasts
until cleared.

A quadrotor (:func:`motor_fault_from_inject_failure`): param1 must be
FAILURE_UNIT_SYSTEM_MOTOR (101); param3 instance 1..4 is the front, rear, left,
right motor and 0 all four; the types are as above (WRONG's param4 in N of thrust).
"""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.models.faults import FaultSpec
from uvpilot.models.quadrotor import MOTOR_NAMES

__all__ = ["fault_from_inject_failure", "motor_fault_from_inject_failure", "UNIT_ACTUATOR"]

UNIT_ACTUATOR = {
    mavlink2.FAILURE_UNIT_SYSTEM_SERVO: "rudder",
    mavlink2.FAILURE_UNIT_SYSTEM_MOTOR: "thrust",
}
_TYPE_KIND = {
    mavlink2.FAILURE_TYPE_OFF: "outage",
    mavlink2.FAILURE_TYPE_STUCK: "stuck",
    mavlink2.FAILURE_TYPE_WRONG: "bias",
    mavlink2.FAILURE_TYPE_SLOW: "loe",
}


def fault_from_inject_failure(params: tuple[float, ...], t_s: float) -> tuple[str, FaultSpec | None]:
    """Decode COMMAND_LONG params; returns (actuator, fault) with fault None for 'clear'.

    Raises ValueError (answered MAV_RESULT_DENIED / UNSUPPORTED) when the unit, type,
    instance or value is not one this SITL models.
    """
    unit, ftype, instance, value = (params + (math.nan,) * 7)[:4]
    if not all(math.isfinite(x) for x in (unit, ftype, instance)):
        raise ValueError("failure unit, type and instance must be finite")
    actuator = UNIT_ACTUATOR.get(int(unit))
    if actuator is None:
        raise LookupError(f"failure unit {int(unit)} is not simulated (servo 102 and motor 101 are)")
    if int(instance) not in (0, 1):
        raise ValueError(f"instance {int(instance)} does not exist (0 or 1)")
    if int(ftype) == mavlink2.FAILURE_TYPE_OK:
        return actuator, None
    kind = _TYPE_KIND.get(int(ftype))
    if kind is None:
        raise LookupError(f"failure type {int(ftype)} is not simulated (0, 1, 2, 4, 5 are)")
    v = float(value) if kind in ("bias", "loe") else None
    return actuator, FaultSpec(actuator=actuator, kind=kind, start_s=t_s, value=v)


def motor_fault_from_inject_failure(params: tuple[float, ...], t_s: float) -> tuple[tuple[str, ...], FaultSpec | None]:
    """Decode COMMAND_LONG params for a quadrotor; returns (motor names, fault) with fault None for 'clear'.

    Raises LookupError (MAV_RESULT_UNSUPPORTED) for a unit other than the motors or an
    unsimulated type, ValueError (MAV_RESULT_DENIED) for a bad instance or value.
    """
    unit, ftype, instance, value = (params + (math.nan,) * 7)[:4]
    if not all(math.isfinite(x) for x in (unit, ftype, instance)):
        raise ValueError("failure unit, type and instance must be finite")
    if int(unit) != mavlink2.FAILURE_UNIT_SYSTEM_MOTOR:
        raise LookupError(f"failure unit {int(unit)} is not simulated on a quadrotor (motor 101 is)")
    k = int(instance)
    if not 0 <= k <= len(MOTOR_NAMES) or k != instance:
        raise ValueError(f"instance {instance:g} does not exist (0 all, 1..4 front, rear, left, right)")
    motors = MOTOR_NAMES if k == 0 else (MOTOR_NAMES[k - 1],)
    if int(ftype) == mavlink2.FAILURE_TYPE_OK:
        return motors, None
    kind = _TYPE_KIND.get(int(ftype))
    if kind is None:
        raise LookupError(f"failure type {int(ftype)} is not simulated (0, 1, 2, 4, 5 are)")
    v = float(value) if kind in ("bias", "loe") else None
    return motors, FaultSpec(actuator="thrust", kind=kind, start_s=t_s, value=v)
