# uvpilot driving an ArduPilot Rover or boat in GUIDED over a serial companion link.
# Firmware: SERIALn_PROTOCOL 2 (MAVLink 2) at 921600 baud, SYSID_MYGCS (MAV_GCS_SYSID on master) =
# system_id below (for rc_override); WP_SPEED is read from the firmware (wp_speed_mps is the fallback).
# See README "Driving ArduPilot Rover"; config/ardupilot-rover.yaml is the same boat on Rover's SITL.
vehicle: usv
vessel: thesis-3.1
system_id: 1
component_id: 1
autopilot:
  url: "/dev/ttyAMA0,921600"
  heartbeat_timeout_s: 3
  kind: ardupilot-rover
  setpoint: velocity_yaw        # velocity_yaw | velocity_yaw_rate | attitude_yaw_rate | rc_override
  wp_speed_mps: 2.0
  rc: {steering_channel: 1, throttle_channel: 3, pwm_min: 1100, pwm_trim: 1500, pwm_max: 1900}
gcs: {url: "udpin:0.0.0.0:14560", heartbeat_timeout_s: 5}
loop: {rate_hz: 20}             # one setpoint per period: far inside Rover's 3 s guided timeout
speed_mps: 1.5
path: straight
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
log: {dir: logs}
