"""SYS_STATUS's sensor bits from what the supervisor knows now, not from constants.

Pure: :func:`sensor_bits` takes a :class:`HealthFacts` (filled by the supervisor from its
own state each time SYS_STATUS goes out) and returns the three bitmasks of SYS_STATUS
(``onboard_control_sensors_present``, ``_enabled``, ``_health``). What each bit means here
is listed in docs/mavlink.md "Health"; in short:

- GPS, 3D_GYRO, 3D_ACCEL, AHRS: the navigation solution the autopilot reports is the
  vehicle's only position and attitude source, so these are present and enabled on every
  kind, and healthy while its frames are fresh (GPS also needs the global origin that
  places the local frame on the earth).
- MOTOR_OUTPUTS: present, enabled while armed, healthy while the autopilot link is up and
  the active law's fault estimates show no fault: none detected (fault telemetry's
  ``DET_`` decisions) and none beyond compensation (the actuator_fault failsafe's test).
- XY_POSITION_CONTROL (and Z_ALTITUDE_CONTROL for a kind with an altitude): the GNC flies
  the vehicle; enabled while it steers, healthy while its last output was computed on valid
  navigation.
- GEOFENCE: present and enabled while a fence is in force (uploaded or configured);
  healthy unless breached. A vehicle without a fence reports the bit healthy and absent, as
  ArduPilot does, so a ground station that watches only the health bit (MAVProxy's
  "fence breach") sees no breach.
- PREARM_CHECK: present and enabled always, healthy when an arm would be accepted now.
- LOGGING: present, enabled and healthy while the service writes its logs.

There is no RC receiver on a companion computer, so MAV_SYS_STATUS_SENSOR_RC_RECEIVER is
never claimed; the ground-station link has no SYS_STATUS bit (its loss is a failsafe).
"""

from __future__ import annotations

from dataclasses import dataclass

from pymavlink.dialects.v20 import common as mavlink2

__all__ = ["HealthFacts", "sensor_bits", "NAVIGATION_BITS"]

#: what the autopilot's navigation solution stands for on every kind
NAVIGATION_BITS = (mavlink2.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink2.MAV_SYS_STATUS_SENSOR_3D_ACCEL
                   | mavlink2.MAV_SYS_STATUS_AHRS)
_GPS = mavlink2.MAV_SYS_STATUS_SENSOR_GPS
_MOTORS = mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
_XY = mavlink2.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
_Z = mavlink2.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
_FENCE = mavlink2.MAV_SYS_STATUS_GEOFENCE
_PREARM = mavlink2.MAV_SYS_STATUS_PREARM_CHECK
_LOGGING = mavlink2.MAV_SYS_STATUS_LOGGING


@dataclass(frozen=True)
class HealthFacts:
    """What the supervisor knows at one instant, as SYS_STATUS needs it.

    Attributes
    ----------
    nav_fresh:
        Navigation frames from the autopilot arrive within ``failsafe.nav_stale_s`` and the link is up.
    origin_known:
        The autopilot's GPS_GLOBAL_ORIGIN has come (a position can be given in WGS84).
    has_altitude:
        The kind flies an altitude (its GNC controls it).
    armed:
        The autopilot reports itself armed.
    steering:
        The GNC's demand goes to the autopilot this period.
    gnc_nav_valid:
        The last GNC output was computed on valid navigation (True before any output).
    autopilot_link:
        The autopilot is heard (no AUTOPILOT_LOST failsafe).
    actuator_ok:
        The active law's fault estimates show no fault: none detected, none beyond compensation.
    fence_loaded:
        A fence is in force (uploaded or configured).
    fence_breached:
        The geofence failsafe cause is raised.
    armable:
        An arm request would be accepted now.
    logging:
        The service writes its logs (a log directory is configured).
    """

    nav_fresh: bool
    origin_known: bool
    has_altitude: bool
    armed: bool
    steering: bool
    gnc_nav_valid: bool
    autopilot_link: bool
    actuator_ok: bool
    fence_loaded: bool
    fence_breached: bool
    armable: bool
    logging: bool


def sensor_bits(f: HealthFacts) -> tuple[int, int, int]:
    """SYS_STATUS's ``(present, enabled, health)`` bitmasks (MAV_SYS_STATUS_SENSOR) for ``f``."""
    control = _XY | (_Z if f.has_altitude else 0)
    present = NAVIGATION_BITS | _GPS | _MOTORS | control | _PREARM
    enabled = NAVIGATION_BITS | _GPS | _PREARM
    health = 0
    if f.nav_fresh:
        health |= NAVIGATION_BITS
        if f.origin_known:
            health |= _GPS
    if f.armed:
        enabled |= _MOTORS
    if f.autopilot_link and f.actuator_ok:
        health |= _MOTORS
    if f.steering:
        enabled |= control
    if f.gnc_nav_valid:
        health |= control
    if f.fence_loaded:
        present |= _FENCE
        enabled |= _FENCE
    if not f.fence_breached:
        health |= _FENCE
    if f.armable:
        health |= _PREARM
    if f.logging:
        present |= _LOGGING
        enabled |= _LOGGING
        health |= _LOGGING
    return present, enabled, health
