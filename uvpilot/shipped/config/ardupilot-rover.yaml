# uvpilot as the companion of an ArduPilot Rover boat (FRAME_CLASS 2), here its SITL:
#   sim_vehicle.py -v Rover -f motorboat --out udp:127.0.0.1:14550
#   uvpilot run --config ardupilot-rover
#   uvpilot mission upload missions/lake-survey.yaml --connect udpout:127.0.0.1:14560 --start
# On a board, the autopilot link is the serial port instead: url: "/dev/ttyAMA0,921600"
# (SERIALn_PROTOCOL 2, SERIALn_BAUD 921). See README "Driving ArduPilot Rover".
# Firmware parameters that matter: WP_SPEED (read by the daemon for attitude_yaw_rate;
# wp_speed_mps below is only the fallback), and for rc_override the daemon's system_id as
# SYSID_MYGCS (ArduPilot 4.6 and earlier) or MAV_GCS_SYSID (master), RC_OVERRIDE_TIME 3.
vehicle: usv
vessel: thesis-3.1             # rc_override flies uvpilot's own heading loop: give it your boat's vessel file
system_id: 1
component_id: 1
autopilot:
  url: "udpin:127.0.0.1:14550"
  heartbeat_timeout_s: 3
  kind: ardupilot-rover
  setpoint: velocity_yaw       # velocity only (type_mask 3559): Rover reverses on a yaw with vx < 0
  wp_speed_mps: 2.0
  mode_timeout_s: 30           # Rover refuses GUIDED until its EKF uses GPS, often 15-20 s after arming
  rc: {steering_channel: 1, throttle_channel: 3, pwm_min: 1100, pwm_trim: 1500, pwm_max: 1900}
gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}
loop: {rate_hz: 20}            # one setpoint per period: far inside Rover's 3 s guided timeout
speed_mps: 1.5
path: straight
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
log: {dir: ardupilot-rover/logs}     # under $XDG_STATE_HOME/uvpilot (~/.local/state/uvpilot)
state: {dir: ardupilot-rover/state}  # this vehicle's own
