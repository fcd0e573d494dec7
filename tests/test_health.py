"""SYS_STATUS's sensor bits and HOME_POSITION from the supervisor's state (no socket, no clock).

The bits are those docs/mavlink.md "Health" lists; each test puts the supervisor in one
state (autopilot unheard, navigation flowing, stale, a fence kept or breached, armed) and
reads the SYS_STATUS it would send.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink2

from test_supervisor import ARM, BOAT, OK, QUAD, Bench, command, to_gcs
from uvpilot.loading.catalogue import load_airframe, load_vessel
from uvpilot.supervisor.events import AnswerGcs, AutopilotAnswered, MonitorTick
from uvpilot.supervisor.health import HealthFacts, sensor_bits

S = mavlink2
GPS, GYRO, ACCEL, AHRS = (S.MAV_SYS_STATUS_SENSOR_GPS, S.MAV_SYS_STATUS_SENSOR_3D_GYRO,
                          S.MAV_SYS_STATUS_SENSOR_3D_ACCEL, S.MAV_SYS_STATUS_AHRS)
MOTORS, XY, Z = (S.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS, S.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL,
                 S.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL)
FENCE, PREARM, LOGGING, RC = (S.MAV_SYS_STATUS_GEOFENCE, S.MAV_SYS_STATUS_PREARM_CHECK, S.MAV_SYS_STATUS_LOGGING,
                              S.MAV_SYS_STATUS_SENSOR_RC_RECEIVER)
NAV = GPS | GYRO | ACCEL | AHRS
#: an inclusion circle of 50 m about the local origin: (10, 20) is 22.4 m from its centre, 27.6 m inside
FENCED = BOAT + ("failsafe:\n  fence:\n    zones:\n"
                 "      - {type: inclusion, frame: local, center: [0, 0], radius_m: 50}\n")


def status(bench: Bench):  # type: ignore[no-untyped-def]
    msg = bench.sup.at(bench.t)._sys_status()
    return msg.onboard_control_sensors_present, msg.onboard_control_sensors_enabled, \
        msg.onboard_control_sensors_health


def boat_bench(yaml: str = BOAT) -> Bench:
    return Bench(yaml, load_vessel("thesis-3.1"))


def test_before_the_autopilot_is_heard_nothing_is_healthy_but_the_fence_and_no_arm_is_possible():
    b = boat_bench()
    present, enabled, health = status(b)
    assert present == NAV | MOTORS | XY | PREARM  # a boat: no altitude control, no RC receiver, no fence
    assert enabled == NAV | PREARM  # disarmed: outputs off; not steering
    assert health == FENCE | XY  # no navigation, no arm; unbreached fence bit as ArduPilot reports it
    assert not present & (RC | Z | FENCE | LOGGING)


def test_with_navigation_and_origin_the_sensors_and_the_prearm_check_are_healthy():
    b = boat_bench()
    b.up(armed=False)
    present, enabled, health = status(b)
    assert health == NAV | MOTORS | XY | FENCE | PREARM
    assert not enabled & MOTORS  # disarmed
    b.t += 0.4  # within nav_stale_s (0.5 s) of the last frame
    assert status(b)[2] & NAV == NAV
    b.t += 0.2  # 0.6 s since it: stale
    assert status(b)[2] & NAV == 0


def test_gps_is_unhealthy_until_the_origin_places_the_local_frame():
    b = boat_bench()
    b.heartbeats(False)
    b.frame(10.0, 20.0)
    b.do(MonitorTick())  # the failsafe monitor's first step: the autopilot link is up
    health = status(b)[2]
    assert health & (GYRO | ACCEL | AHRS) == GYRO | ACCEL | AHRS and not health & GPS
    b.autopilot(mavlink2.MAVLink_gps_global_origin_message(473_977_000, 85_456_000, 0))
    assert status(b)[2] & GPS


def test_armed_the_motor_outputs_are_enabled():
    b = boat_bench()
    b.up(armed=True)
    present, enabled, health = status(b)
    assert enabled & MOTORS and health & MOTORS


def test_a_fence_in_force_is_present_enabled_and_healthy_until_breached():
    b = boat_bench(FENCED)
    b.up(armed=False)
    present, enabled, health = status(b)
    assert present & FENCE and enabled & FENCE and health & FENCE
    for _ in range(3):  # 60 m from the centre: 10 m outside, well past the 2 m margin
        b.t += 0.1
        b.frame(60.0, 0.0)
        b.do(MonitorTick())
    present, enabled, health = status(b)
    assert present & FENCE and enabled & FENCE and not health & FENCE


def test_a_quadrotor_controls_its_altitude_too():
    b = Bench(QUAD, load_airframe("thesis-4.1"))
    b.up(armed=False, down_m=-5.0)
    present, _, health = status(b)
    assert present & Z and health & Z


def test_the_sensor_bits_follow_each_fact_alone():
    base = HealthFacts(nav_fresh=True, origin_known=True, has_altitude=False, armed=True, steering=True,
                       gnc_nav_valid=True, autopilot_link=True, actuator_ok=True, fence_loaded=True,
                       fence_breached=False, armable=True, logging=True)
    _, _, all_ok = sensor_bits(base)
    assert all_ok == NAV | MOTORS | XY | FENCE | PREARM | LOGGING
    lost = {"nav_fresh": NAV, "origin_known": GPS, "gnc_nav_valid": XY, "autopilot_link": MOTORS,
            "actuator_ok": MOTORS, "armable": PREARM}
    for name, bits in lost.items():
        assert sensor_bits(base.__class__(**{**base.__dict__, name: False}))[2] == all_ok & ~bits, name
    assert sensor_bits(base.__class__(**{**base.__dict__, "fence_breached": True}))[2] == all_ok & ~FENCE


# ------------------------------------------------------------------ HOME_POSITION
def test_home_is_the_first_fix_told_once_the_origin_is_known_then_reset_at_arming():
    b = boat_bench()
    b.heartbeats(False)
    first = b.frame(3.0, 4.0, -1.0)
    assert to_gcs(first, "HOME_POSITION") == []  # no origin yet: cannot be given in WGS84
    assert b.sup.home_set and b.sup.home_ne == (3.0, 4.0)
    told = b.autopilot(mavlink2.MAVLink_gps_global_origin_message(473_977_000, 85_456_000, 0))
    [home] = to_gcs(told, "HOME_POSITION")
    assert (home.x, home.y, home.z) == (3.0, 4.0, -1.0) and home.altitude == 1000  # 1 m above the origin
    # 3 m north of the origin at 47.3977 deg N: WGS84's meridian radius there is 6 370 064 m,
    # 3 / 6370064 rad = 2.6984e-5 deg = 269.8 degE7, rounded to 270
    assert home.latitude == 473_977_000 + 270
    assert to_gcs(b.frame(5.0, 6.0), "HOME_POSITION") == [] and b.sup.home_ne == (3.0, 4.0)  # kept
    b.do(MonitorTick())
    b.do(command(ARM, 1.0))
    b.autopilot(mavlink2.MAVLink_command_ack_message(ARM, OK, 0, 0, 1, mavlink2.MAV_COMP_ID_ONBOARD_COMPUTER))
    [armed_home] = to_gcs(b.do(AutopilotAnswered(ARM)), "HOME_POSITION")
    assert (armed_home.x, armed_home.y, armed_home.z) == (5.0, 6.0, 0.0)


def test_get_home_position_and_request_message_242_answer_with_home():
    b = boat_bench()
    b.up(armed=False, at=(3.0, 4.0))
    for cmd, params in ((mavlink2.MAV_CMD_GET_HOME_POSITION, ()),
                        (mavlink2.MAV_CMD_REQUEST_MESSAGE, (float(mavlink2.MAVLINK_MSG_ID_HOME_POSITION),))):
        actions = b.do(command(cmd, *params))
        acks = [a for a in actions if isinstance(a, AnswerGcs)]
        assert acks == [AnswerGcs(cmd, OK, 255, 190)]
        [home] = to_gcs(actions, "HOME_POSITION")
        assert actions.index(acks[0]) < [i for i, a in enumerate(actions) if getattr(a, "msg", None) is home][0]
        assert (home.x, home.y) == (3.0, 4.0)


def test_a_fault_detected_by_the_law_makes_the_motor_outputs_unhealthy():
    b = boat_bench()
    b.up(armed=True)
    assert status(b)[2] & MOTORS
    b.sup.fault_telemetry.note({"FTC_F_YAW": 0.16, "DET_RUD": 1.0, "ISO_RUD": 1.0}, 21.1)  # as after a GNC step
    assert not status(b)[2] & MOTORS
    b.sup.fault_telemetry.note({"FTC_F_YAW": 0.01, "DET_RUD": 0.0, "ISO_RUD": 0.0}, 102.1)
    assert status(b)[2] & MOTORS
