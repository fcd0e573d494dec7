"""The adapters' messages for given GNC outputs, their mode handshake and events, and the config.

Type masks are checked against sums of the MAVLink POSITION_TARGET_TYPEMASK /
ATTITUDE_TARGET_TYPEMASK bit values written out by hand (x 1, y 2, z 4, vx 8,
vy 16, vz 32, ax 64, ay 128, az 256, force 512, yaw 1024, yaw rate 2048; roll rate
1, pitch rate 2, yaw rate 4, throttle 64, attitude 128) and against the decimal
values the ArduPilot Rover page lists (2535, 1511, 3559).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.config import AutopilotConfig
from uvpilot.loading.configs import parse_config
from uvpilot.errors import ConfigError
from uvpilot.vehicles.usv.pipeline import GncOutput
from uvpilot.guidance.follower import GuidanceOutput
from uvpilot.mavlink.actuator_autopilot import ActuatorAutopilot
from uvpilot.mavlink.ardupilot_copter import ArduCopter
from uvpilot.mavlink.ardupilot_rover import ArduPilotRover, RcMapping
from uvpilot.mavlink.autopilot import Autopilot, EventKind, RateThrustSetpoint
from uvpilot.mavlink.autopilots import build_autopilot
from uvpilot.mavlink.px4 import Px4, px4_custom_mode
from uvpilot.models.signals import ActuatorCommand, NavState

_PACKER = {}


def wire(msg, sysid=1, compid=1):  # type: ignore[no-untyped-def]
    """The message as received: packed and decoded, so it carries its source ids."""
    mav = _PACKER.setdefault((sysid, compid), mavlink2.MAVLink(None, srcSystem=sysid, srcComponent=compid))
    return mav.decode(bytearray(msg.pack(mav)))


def heartbeat(autopilot=mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA, custom_mode=4, armed=True,  # type: ignore[no-untyped-def]
              mav_type=mavlink2.MAV_TYPE_SURFACE_BOAT, sysid=1):
    base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mavlink2.MAV_MODE_FLAG_SAFETY_ARMED if armed else 0)
    return wire(mavlink2.MAVLink_heartbeat_message(mav_type, autopilot, base, custom_mode, 4, 3), sysid)


def nav(t_s=12.345, north=5.0, east=2.0, down=0.0, yaw=0.0):  # type: ignore[no-untyped-def]
    return NavState(t_s, north, east, down, 0.0, 0.0, 0.0, 0.0, 0.0, yaw, 0.0, 0.0, 0.0)


def gnc_out(heading=math.radians(30), speed=1.5, lookahead=4.0, diag=None,  # type: ignore[no-untyped-def]
            command=ActuatorCommand(0.25, 0.5)):
    g = GuidanceOutput(heading_cmd_rad=heading, xtrack_m=0.0, path_angle_rad=heading, lookahead_m=lookahead,
                       sideslip_est_rad=0.0, target_index=1, reached=(), finished=False, speed_cmd_mps=speed,
                       wp_dist_m=10.0, along_track_remaining_m=10.0, curvature_per_m=0.0, diag={})
    return GncOutput(command, g, True, diag or {"nav_valid": 1.0}, tau_u_n=0.0, tau_r_nm=0.0)


def controlled(ap, mode, autopilot=mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA, hold=4):  # type: ignore[no-untyped-def]
    """An adapter that engaged and saw its mode confirmed."""
    ap.handle(heartbeat(autopilot, hold), 0.0)
    ap.engage(0.0)
    ap.handle(heartbeat(autopilot, mode), 0.1)
    assert ap.in_control
    return ap


# ---------------------------------------------------------------- masks from the spec bits

def test_masks_equal_the_hand_sums_and_the_documented_values():
    from uvpilot.mavlink import ardupilot_copter as c, ardupilot_rover as r
    assert r.MASK_VEL_YAW == 1 + 2 + 4 + 32 + 64 + 128 + 256 + 2048 == 2535     # Rover "Use Vel+Yaw"
    assert r.MASK_VEL_YAW_RATE == 1 + 2 + 4 + 32 + 64 + 128 + 256 + 1024 == 1511  # "Use Vel+Yaw Rate"
    assert r.MASK_VELOCITY == 1 + 2 + 4 + 32 + 64 + 128 + 256 + 1024 + 2048 == 3559  # "Use Velocity"
    assert r.MASK_ATT_YAW_RATE_THROTTLE == 1 + 2 + 128 == 131
    assert c.MASK_VEL_YAW_3D == 1 + 2 + 4 + 64 + 128 + 256 + 2048 == 2503
    assert c.MASK_POS_YAW == 8 + 16 + 32 + 64 + 128 + 256 + 2048 == 2552
    assert c.MASK_VEL_3D == 1 + 2 + 4 + 64 + 128 + 256 + 1024 + 2048 == 3527
    assert c.MASK_RATES_THRUST == 128


# ---------------------------------------------------------------- Rover

def test_rover_velocity_yaw_setpoint_carries_the_course_in_the_velocity_alone():
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    [m] = ap.setpoints(gnc_out(), nav(), 1.0)
    assert m.get_type() == "SET_POSITION_TARGET_LOCAL_NED"
    assert (m.target_system, m.target_component, m.coordinate_frame, m.type_mask) == (1, 1, 1, 3559)
    assert m.time_boot_ms == 12345
    # 1.5 m/s towards 30 deg: (1.5 cos 30, 1.5 sin 30) = (1.29904, 0.75); the yaw is ignored (bit 1024)
    assert (m.vx, m.vy) == pytest.approx((1.299038, 0.75), abs=1e-6)


@pytest.mark.parametrize("heading_deg", [135.0, 180.0, -100.0])
def test_rover_courses_more_than_90_deg_from_north_are_not_sent_with_a_yaw(heading_deg):
    # Rover reverses on velocity + yaw with vx < 0 (GCS_MAVLink_Rover.cpp): 1.5 cos(135) = -1.06 would do it
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    [m] = ap.setpoints(gnc_out(heading=math.radians(heading_deg)), nav(), 1.0)
    assert m.vx < 0 and m.type_mask & 1024 and m.type_mask & 2048
    assert math.degrees(math.atan2(m.vy, m.vx)) == pytest.approx(heading_deg, abs=1e-4)


def test_rover_velocity_yaw_rate_uses_the_cascade_reference_in_body_frame():
    ap = controlled(ArduPilotRover("velocity_yaw_rate"), 15)
    [m] = ap.setpoints(gnc_out(diag={"yaw_rate_ref_rad_s": 0.2}), nav(), 1.0)
    assert (m.coordinate_frame, m.type_mask) == (mavlink2.MAV_FRAME_BODY_NED, 1511)
    assert (m.vx, m.vy, m.yaw_rate) == pytest.approx((1.5, 0.0, 0.2))


@pytest.mark.parametrize("heading_deg, expected", [
    (math.degrees(0.4), 0.2),    # 0.5 /s * 0.4 rad
    (math.degrees(2.0), 0.5),    # 1.0 rad/s clipped to 0.5
    (-math.degrees(2.0), -0.5),
])
def test_yaw_rate_fallback_without_a_cascade_reference(heading_deg, expected):
    ap = controlled(ArduPilotRover("velocity_yaw_rate"), 15)
    [m] = ap.setpoints(gnc_out(heading=math.radians(heading_deg)), nav(yaw=0.0), 1.0)
    assert m.yaw_rate == pytest.approx(expected)


@pytest.mark.parametrize("wp_speed, thrust", [(2.0, 0.75), (1.0, 1.0)])  # 1.5 / 2 ; 1.5 / 1 clamped
def test_rover_attitude_yaw_rate_thrust_is_a_fraction_of_wp_speed(wp_speed, thrust):
    ap = controlled(ArduPilotRover("attitude_yaw_rate", wp_speed_mps=wp_speed), 15)
    [m] = ap.setpoints(gnc_out(diag={"yaw_rate_ref_rad_s": -0.1}), nav(), 1.0)
    assert m.get_type() == "SET_ATTITUDE_TARGET" and m.type_mask == 131
    assert (m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate) == pytest.approx((0.0, 0.0, -0.1))
    assert m.thrust == pytest.approx(thrust)


def _param_reads(ap, t):  # type: ignore[no-untyped-def]
    return [m for m in ap.periodic(t) if m.get_type() == "PARAM_REQUEST_READ"]


def test_rover_attitude_thrust_uses_the_firmware_wp_speed_once_read():
    ap = controlled(ArduPilotRover("attitude_yaw_rate", wp_speed_mps=2.0), 15)
    [r] = _param_reads(ap, 0.2)
    assert (r.target_system, r.target_component, r.param_id, r.param_index) == (1, 1, "WP_SPEED", -1)
    ap.handle(wire(mavlink2.MAVLink_param_value_message(b"WP_SPEED", 5.0, mavlink2.MAV_PARAM_TYPE_REAL32, 1, 0)),
              0.3)
    assert [e.text for e in ap.pop_events()] == ["WP_SPEED 5 m/s read from the autopilot"]
    assert _param_reads(ap, 5.0) == []
    [m] = ap.setpoints(gnc_out(), nav(), 5.0)
    assert m.thrust == pytest.approx(1.5 / 5.0)  # not 1.5 / 2 from the config


def test_rover_wp_speed_unanswered_three_times_falls_back_to_the_config():
    ap = controlled(ArduPilotRover("attitude_yaw_rate", wp_speed_mps=2.0), 15)
    assert [len(_param_reads(ap, t)) for t in (0.2, 0.5, 1.2, 2.2, 3.2, 9.0)] == [1, 0, 1, 1, 0, 0]
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.NOTICE
    assert ev.text == "WP_SPEED not read from the autopilot, using wp_speed_mps 2 m/s of the config"
    [m] = ap.setpoints(gnc_out(), nav(), 9.0)
    assert m.thrust == pytest.approx(0.75)


def test_rover_velocity_setpoints_do_not_ask_for_wp_speed():
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    assert _param_reads(ap, 0.2) == []


@pytest.mark.parametrize("rc, x, pwm", [
    (RcMapping(), 0.0, 1500), (RcMapping(), 1.0, 1900), (RcMapping(), -1.0, 1100),
    (RcMapping(), 0.5, 1700), (RcMapping(), -0.25, 1400), (RcMapping(), 3.0, 1900),
    (RcMapping(pwm_min=1000, pwm_trim=1400, pwm_max=1900), 0.5, 1650),   # 1400 + 0.5 * 500
    (RcMapping(pwm_min=1000, pwm_trim=1400, pwm_max=1900), -0.5, 1200),  # 1400 - 0.5 * 400
])
def test_rc_pwm_mapping(rc, x, pwm):
    assert rc.pwm(x) == pwm


def test_rover_rc_override_carries_steering_and_throttle_only():
    ap = controlled(ArduPilotRover("rc_override", rc=RcMapping(steering_channel=2, throttle_channel=4)), 0)
    [m] = ap.setpoints(gnc_out(command=ActuatorCommand(steering=-0.5, throttle=0.25)), nav(), 1.0)
    assert m.get_type() == "RC_CHANNELS_OVERRIDE"
    chans = [getattr(m, f"chan{i}_raw") for i in range(1, 19)]
    assert chans[1] == 1300 and chans[3] == 1600  # 1500 - 0.5*400, 1500 + 0.25*400
    assert chans[0] == chans[2] == 65535 and all(c == 65535 for c in chans[4:8])
    assert all(c == 0 for c in chans[8:])
    [n] = ap.neutral(2.0)
    assert (n.chan2_raw, n.chan4_raw) == (1500, 1500)
    release, hold = ap.disengage(3.0)
    assert (release.chan2_raw, release.chan4_raw) == (0, 0)  # 0 hands the channel back to the radio
    assert (hold.command, hold.param1, hold.param2) == (mavlink2.MAV_CMD_DO_SET_MODE, 1.0, 4.0)


def test_rover_neutral_is_a_zero_velocity_target_only_while_we_want_control():
    ap = ArduPilotRover("velocity_yaw")
    ap.handle(heartbeat(custom_mode=4), 0.0)
    assert ap.neutral(0.0) == []  # never command a vehicle nobody asked us to drive
    ap.engage(0.0)
    [m] = ap.neutral(0.1)
    assert (m.type_mask, m.vx, m.vy) == (3559, 0.0, 0.0)


def _mode_cmds_at(ap, t):  # type: ignore[no-untyped-def]
    return [m for m in ap.periodic(t) if m.get_type() == "COMMAND_LONG" and m.command == 176]


def _set_mode_ack(result):  # type: ignore[no-untyped-def]
    return wire(mavlink2.MAVLink_command_ack_message(mavlink2.MAV_CMD_DO_SET_MODE, result, 0, 0, 1, 191))


def test_rover_guided_refused_is_asked_again_each_second_until_the_mode_timeout():
    # ArduPilot answers FAILED while its position estimate is not good (Rover/mode.cpp Mode::enter)
    ap = ArduPilotRover("velocity_yaw", mode_timeout_s=10.0)
    ap.handle(heartbeat(custom_mode=0), 0.0)
    [cmd] = ap.engage(0.0)
    assert (cmd.command, cmd.param1, cmd.param2) == (mavlink2.MAV_CMD_DO_SET_MODE, 1.0, 15.0)
    asked = [0.0]
    ap.handle(_set_mode_ack(mavlink2.MAV_RESULT_FAILED), 0.0)
    for k in range(1, 101):  # 0.1 s monitor ticks to 10 s; each request refused at once
        t = k / 10
        if _mode_cmds_at(ap, t):
            asked.append(t)
            ap.handle(_set_mode_ack(mavlink2.MAV_RESULT_FAILED), t)
        assert ap.engaging == (t < 10.0)
    # one request a second after each refusal: 0, 1, ..., 9 s; at 10 s the 10 s timeout ends it
    assert asked == [float(i) for i in range(10)]
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.ENGAGE_FAILED
    assert ev.text == "no GUIDED: the autopilot answered FAILED to 10 requests in 10 s"
    assert "stayed in MANUAL" in ev.detail and not ap.wants_control


def test_rover_guided_taken_once_the_firmware_stops_refusing():
    ap = ArduPilotRover("velocity_yaw")  # default mode_timeout_s 30
    ap.handle(heartbeat(custom_mode=0), 0.0)
    ap.engage(0.0)
    ap.handle(_set_mode_ack(mavlink2.MAV_RESULT_FAILED), 0.0)
    for k in range(1, 171):  # refused for 17 s, the HEARTBEAT saying MANUAL each second
        if k % 10 == 0:
            ap.handle(heartbeat(custom_mode=0), k / 10)
        if _mode_cmds_at(ap, k / 10):
            ap.handle(_set_mode_ack(mavlink2.MAV_RESULT_FAILED), k / 10)
    assert ap.engaging and not ap.in_control
    assert len(_mode_cmds_at(ap, 18.0)) == 1  # the request after the readiness
    ap.handle(_set_mode_ack(mavlink2.MAV_RESULT_ACCEPTED), 18.0)
    ap.handle(heartbeat(custom_mode=15), 18.5)
    assert ap.in_control and not ap.engaging and ap.pop_events() == []


def test_rover_mode_request_unanswered_is_repeated_every_1_5_s_then_given_up():
    ap = ArduPilotRover("velocity_yaw", mode_timeout_s=6.0)
    ap.handle(heartbeat(custom_mode=4), 0.0)
    assert len(ap.engage(0.0)) == 1
    assert _mode_cmds_at(ap, 1.0) == []  # inside the 1.5 s retry period
    assert [len(_mode_cmds_at(ap, t)) for t in (1.5, 3.0, 4.5)] == [1, 1, 1]
    assert _mode_cmds_at(ap, 6.0) == []
    [ev] = ap.pop_events()
    assert ev.text == "no GUIDED: no answer to 4 requests in 6 s"


@pytest.mark.parametrize("result, name", [(mavlink2.MAV_RESULT_DENIED, "DENIED"),
                                          (mavlink2.MAV_RESULT_UNSUPPORTED, "UNSUPPORTED")])
def test_rover_mode_refused_for_good_is_given_up_at_once(result, name):
    ap = ArduPilotRover("velocity_yaw")
    ap.handle(heartbeat(custom_mode=4), 0.0)
    ap.engage(0.0)
    ap.handle(_set_mode_ack(result), 0.1)
    [ev] = ap.pop_events()
    assert ev.text == f"no GUIDED: the autopilot answered {name}" and not ap.engaging
    assert _mode_cmds_at(ap, 5.0) == []


def test_control_taken_by_another_client_is_reported_once_and_not_retaken():
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    ap.handle(heartbeat(custom_mode=4), 1.0)  # someone selected HOLD
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.CONTROL_TAKEN and ev.text == "mode taken: HOLD"
    assert not ap.in_control and ap.neutral(1.1) == [] and ap.disengage(1.2) == []
    assert _mode_cmds(ap.periodic(5.0)) == []
    ap.handle(heartbeat(custom_mode=4), 2.0)
    assert ap.pop_events() == []


def test_disarm_leaves_the_mode_but_ends_control():
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    ap.handle(heartbeat(custom_mode=15, armed=False), 1.0)
    assert not ap.in_control and ap.pop_events() == []


def test_reboot_by_boot_time_going_back():
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    ap.handle(wire(mavlink2.MAVLink_attitude_message(50_000, 0, 0, 0.1, 0, 0, 0)), 0.2)
    ap.handle(wire(mavlink2.MAVLink_attitude_message(49_500, 0, 0, 0.1, 0, 0, 0)), 0.3)  # reordered: not a reboot
    assert ap.pop_events() == []
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 300)), 0.4)
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.REBOOTED and ev.text == "autopilot rebooted" and not ap.in_control


def _after_a_gap():  # type: ignore[no-untyped-def]
    """In control at boot time 50 s, then 3 s without a HEARTBEAT (>= reboot_gap_s 2.5)."""
    ap = controlled(ArduPilotRover("velocity_yaw"), 15)
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 50_000)), 0.5)
    return ap


def test_a_heartbeat_gap_with_the_boot_time_going_on_is_a_dropout_not_a_reboot():
    ap = _after_a_gap()
    ap.handle(heartbeat(custom_mode=15), 3.5)
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 53_000)), 3.5)
    assert ap.pop_events() == [] and ap.in_control


def test_a_heartbeat_gap_then_the_boot_time_going_back_is_a_reboot():
    ap = _after_a_gap()
    ap.handle(heartbeat(custom_mode=4, armed=False), 3.5)  # a rebooted Rover: HOLD, disarmed
    assert ap.pop_events() == []  # not judged on the HEARTBEAT alone
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 400)), 3.5)
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.REBOOTED and "50.0 s to 0.4 s" in ev.detail


def test_a_mode_changed_over_a_dropout_is_taken_once_the_boot_time_goes_on_or_after_2_s():
    ap = _after_a_gap()
    ap.handle(heartbeat(custom_mode=4), 3.5)
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 53_000)), 3.6)
    [ev] = ap.pop_events()
    assert ev.kind == EventKind.CONTROL_TAKEN and ev.text == "mode taken: HOLD"
    ap2 = _after_a_gap()
    ap2.handle(heartbeat(custom_mode=4), 3.5)
    ap2.periodic(5.4)
    assert ap2.pop_events() == []
    ap2.periodic(5.5)  # 2 s and no boot time: the HEARTBEAT is judged on its own
    [ev2] = ap2.pop_events()
    assert ev2.kind == EventKind.CONTROL_TAKEN


def test_nav_frame_from_position_and_the_latest_attitude():
    ap = ArduPilotRover()
    ap.handle(heartbeat(), 0.0)
    att = mavlink2.MAVLink_attitude_message(1000, 0.01, 0.02, 1.5, 0.0, 0.0, 0.05)
    assert ap.handle(wire(att), 0.0) is None
    n = ap.handle(wire(mavlink2.MAVLink_local_position_ned_message(1150, 3.0, 4.0, 0.0, 1.0, 0.5, 0.0)), 0.0)
    assert n is not None and (n.t_s, n.north_m, n.east_m, n.yaw_rad) == pytest.approx((1.15, 3.0, 4.0, 1.5))
    # an attitude 250 ms older than the position (> 200 ms) does not make a frame
    assert ap.handle(wire(mavlink2.MAVLink_local_position_ned_message(1250, 3.0, 4.0, 0, 0, 0, 0)), 0.0) is None
    # another system's frames are not ours
    other = mavlink2.MAVLink_local_position_ned_message(1160, 9.0, 9.0, 0, 0, 0, 0)
    assert ap.handle(wire(other, sysid=7), 0.0) is None


def test_heartbeats_of_other_autopilot_kinds_and_ground_stations_are_ignored():
    ap = Px4()
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_ARDUPILOTMEGA), 0.0)
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, mav_type=mavlink2.MAV_TYPE_GCS, sysid=255), 0.0)
    assert ap.identity is None
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, custom_mode=px4_custom_mode(4, 3)), 0.0)
    assert ap.identity is not None and ap.identity.autopilot == mavlink2.MAV_AUTOPILOT_PX4


def test_periodic_heartbeat_and_stream_requests_once_per_boot():
    ap = ArduPilotRover(telemetry_rate_hz=25.0)
    ap.handle(heartbeat(), 0.0)
    first = ap.periodic(0.0)
    hb = [m for m in first if m.get_type() == "HEARTBEAT"]
    iv = [(int(m.param1), m.param2) for m in first if m.get_type() == "COMMAND_LONG" and m.command == 511]
    assert len(hb) == 1 and hb[0].type == mavlink2.MAV_TYPE_ONBOARD_CONTROLLER
    # LOCAL_POSITION_NED, ATTITUDE every 1e6 / 25 us; ArduPilot's EKF_STATUS_REPORT (193) at 2 Hz
    assert iv == [(32, 40_000.0), (30, 40_000.0), (193, 500_000.0)]
    assert ap.periodic(0.5) == []                  # heartbeat once a second, intervals once
    assert [m.get_type() for m in ap.periodic(1.0)] == ["HEARTBEAT"]
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 90_000)), 1.1)
    ap.handle(wire(mavlink2.MAVLink_system_time_message(0, 100)), 1.2)  # rebooted: streams forgotten
    assert [int(m.param1) for m in ap.periodic(1.3) if m.get_type() == "COMMAND_LONG"] == [32, 30, 193]


# ---------------------------------------------------------------- Copter

def test_copter_velocity_and_position_targets():
    ap = controlled(ArduCopter("velocity_yaw"), 4, hold=5)
    [m] = ap.setpoints(gnc_out(heading=math.pi / 2), nav(), 1.0)
    assert (m.type_mask, m.coordinate_frame) == (2503, 1)
    assert (m.vx, m.vy, m.vz, m.yaw) == pytest.approx((0.0, 1.5, 0.0, math.pi / 2), abs=1e-6)
    cp = ArduCopter("position")
    cp.handle(heartbeat(custom_mode=5, mav_type=mavlink2.MAV_TYPE_QUADROTOR), 0.0)
    cp.nav = nav(down=-10.0)
    cp.engage(0.0)
    [p] = cp.setpoints(gnc_out(heading=math.pi / 2, lookahead=4.0), nav(north=5.0, east=2.0, down=-9.0), 1.0)
    # LOS point 4 m east of (5, 2); the altitude held is the one at engage (-10 m), not the present -9 m
    assert p.type_mask == 2552 and (p.x, p.y, p.z) == pytest.approx((5.0, 6.0, -10.0), abs=1e-6)


def test_copter_rate_thrust_message():
    ap = controlled(ArduCopter(), 4, hold=5)
    m = ap.rate_thrust(RateThrustSetpoint(0.1, -0.2, 0.3, 1.2), nav())
    assert m.get_type() == "SET_ATTITUDE_TARGET" and m.type_mask == 128
    assert (m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate, m.thrust) == pytest.approx((0.1, -0.2, 0.3, 1.0))
    assert list(m.q) == [1.0, 0.0, 0.0, 0.0]
    assert ap.release_mode == 5 and ap.disengage(2.0)[0].param2 == 5.0  # LOITER


# ---------------------------------------------------------------- PX4

def test_px4_custom_modes_and_mode_command():
    assert px4_custom_mode(6) == 6 * 65536 == 393216
    assert px4_custom_mode(4, 3) == 4 * 65536 + 3 * 16_777_216 == 50_593_792
    ap = Px4()
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, px4_custom_mode(4, 3)), 0.0)
    m = ap.set_mode_command(px4_custom_mode(6))
    assert (m.command, m.param1, m.param2, m.param3) == (mavlink2.MAV_CMD_DO_SET_MODE, 1.0, 6.0, 0.0)


def _mode_cmds(msgs):  # type: ignore[no-untyped-def]
    return [m for m in msgs if m.get_type() == "COMMAND_LONG" and m.command == mavlink2.MAV_CMD_DO_SET_MODE]


def test_px4_streams_1_2_s_before_asking_for_offboard():
    ap = Px4()
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, px4_custom_mode(4, 3)), 0.0)
    assert ap.engage(0.0) == []  # no stream yet: no mode request
    t = 0.0
    while t < 1.15:
        assert len(ap.neutral(t)) == 1 and _mode_cmds(ap.periodic(t)) == []
        t = round(t + 0.05, 3)
    ap.neutral(1.2)
    [m] = _mode_cmds(ap.periodic(1.2))
    assert m.param2 == 6.0
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, px4_custom_mode(6)), 1.3)
    assert ap.in_control


def test_px4_stream_gap_restarts_the_prestream_count():
    ap = Px4()
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_PX4, px4_custom_mode(4, 3)), 0.0)
    ap.engage(0.0)
    ap.neutral(0.0)
    ap.neutral(1.0)   # 1.0 s gap > 0.5 s: the stream starts again at 1.0
    ap.neutral(2.1)   # and again
    ap.neutral(2.5)
    assert _mode_cmds(ap.periodic(2.5)) == []
    ap.neutral(2.9)
    ap.neutral(3.25)
    assert _mode_cmds(ap.periodic(3.25)) == []     # 2.1 -> 3.25 = 1.15 s of stream
    ap.neutral(3.35)
    assert len(_mode_cmds(ap.periodic(3.35))) == 1  # 1.25 s


def test_px4_velocity_and_position_setpoints():
    ap = controlled(Px4("velocity_yaw"), px4_custom_mode(6), mavlink2.MAV_AUTOPILOT_PX4, px4_custom_mode(4, 3))
    [m] = ap.setpoints(gnc_out(heading=0.0, speed=2.0), nav(), 1.0)
    assert (m.type_mask, m.coordinate_frame, m.vx, m.vy, m.vz) == (2503, 1, 2.0, 0.0, 0.0)
    [d] = ap.disengage(2.0)
    assert (d.param2, d.param3) == (4.0, 3.0)  # AUTO / LOITER


# ---------------------------------------------------------------- SITL adapter and the factory

def test_actuator_autopilot_satisfies_the_interface_unchanged():
    ap = ActuatorAutopilot()
    assert isinstance(ap, Autopilot)
    ap.handle(heartbeat(mavlink2.MAV_AUTOPILOT_GENERIC, 0), 0.0)
    out = gnc_out(command=ActuatorCommand(0.25, -0.5))
    [m] = ap.setpoints(out, nav(t_s=2.5), 0.0)
    assert m.get_type() == "SET_ACTUATOR_CONTROL_TARGET" and m.time_usec == 2_500_000
    assert list(m.controls[2:4]) == [0.25, -0.5]
    assert ap.engage(0.0) == ap.disengage(0.0) == ap.periodic(0.0) == ap.pop_events() == []
    assert ap.in_control is True  # armed from the HEARTBEAT


@pytest.mark.parametrize("kind, setpoint, cls", [
    ("sitl", "actuator", ActuatorAutopilot), ("ardupilot-rover", "rc_override", ArduPilotRover),
    ("ardupilot-copter", "position", ArduCopter), ("px4", "velocity_yaw", Px4),
])
def test_build_autopilot(kind, setpoint, cls):
    ap = build_autopilot(AutopilotConfig(kind=kind, setpoint=setpoint), 50.0)
    assert type(ap) is cls
    if kind != "sitl":
        assert ap.setpoint == setpoint


# ---------------------------------------------------------------- config

_BASE = """vehicle: usv
vessel: thesis-3.1
autopilot: {{url: "udpin:127.0.0.1:14550"{extra}}}
gcs: {{url: "udpin:127.0.0.1:14560"}}
loop: {{rate_hz: {rate}, lockstep: {lockstep}}}
speed_mps: 1.5
"""


def _cfg(extra="", rate=50, lockstep="false"):  # type: ignore[no-untyped-def]
    return parse_config(_BASE.format(extra=extra, rate=rate, lockstep=lockstep), "c.yaml")


def test_config_defaults_and_choices():
    assert _cfg().adapter == AutopilotConfig()
    a = _cfg(", kind: ardupilot-rover").adapter
    assert (a.kind, a.setpoint) == ("ardupilot-rover", "velocity_yaw")
    a = _cfg(", kind: ardupilot-rover, setpoint: rc_override, wp_speed_mps: 3, "
             "rc: {steering_channel: 2, throttle_channel: 4, pwm_min: 1000, pwm_trim: 1450, pwm_max: 2000}").adapter
    assert (a.setpoint, a.wp_speed_mps, a.rc_steering_channel, a.rc_throttle_channel,
            a.pwm_min, a.pwm_trim, a.pwm_max) == ("rc_override", 3.0, 2, 4, 1000, 1450, 2000)
    assert _cfg(", kind: px4, setpoint: position").adapter.setpoint == "position"


@pytest.mark.parametrize("extra, rate, lockstep, field, words", [
    (", kind: betaflight", 50, "false", "autopilot.kind", "expected one of sitl"),
    (", kind: px4, setpoint: rc_override", 50, "false", "autopilot.setpoint", "velocity_yaw | position"),
    (", kind: ardupilot-copter, setpoint: actuator", 50, "false", "autopilot.setpoint", "kind ardupilot-copter"),
    (", kind: px4, wp_speed_mps: 2", 50, "false", "autopilot.wp_speed_mps", "ardupilot-rover only"),
    (", kind: ardupilot-rover, rc: {steering_channel: 3}", 50, "false", "autopilot.rc.throttle_channel",
     "different RC channels"),
    (", kind: ardupilot-rover, rc: {steering_channel: 9}", 50, "false", "autopilot.rc.steering_channel", "<= 8"),
    (", kind: ardupilot-rover", 50, "true", "loop.lockstep", "needs autopilot.kind sitl"),
    (", kind: px4", 2, "false", "loop.rate_hz", "above 2 Hz"),
])
def test_config_errors_name_file_line_and_field(extra, rate, lockstep, field, words):
    with pytest.raises(ConfigError) as ei:
        _cfg(extra, rate, lockstep)
    e = ei.value
    line = 5 if field.startswith("loop") else 3
    assert (e.file, e.line, e.field) == ("c.yaml", line, field), str(e)
    assert words in str(e)


@pytest.mark.parametrize("kind", ["ardupilot-rover", "ardupilot-copter", "px4"])
def test_example_configs_load(kind):
    from uvpilot.loading.configs import load_config
    c = load_config(Path(__file__).resolve().parents[1] / "config" / "examples" / f"{kind}.yaml")
    assert c.adapter.kind == kind and c.rate_hz == 20.0 and not c.lockstep


def test_the_shipped_ardupilot_rover_config_loads_by_name():
    from uvpilot import shipped
    from uvpilot.loading.configs import load_config
    path = shipped.config_file("ardupilot-rover")
    assert path is not None
    c = load_config(path)
    assert (c.adapter.kind, c.adapter.setpoint, c.adapter.mode_timeout_s) == ("ardupilot-rover", "velocity_yaw", 30.0)
    assert c.autopilot.url == "udpin:127.0.0.1:14550" and c.rate_hz == 20.0 and not c.lockstep
    assert c.state_dir is not None and c.state_dir.endswith("ardupilot-rover/state")
