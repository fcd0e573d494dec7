# uvpilot driving an airborne ArduCopter in GUIDED (take off first; uvpilot holds the
# altitude it finds). See README "ArduCopter".
vehicle: usv
vessel: thesis-3.1
autopilot:
  url: "udpin:127.0.0.1:14550"
  kind: ardupilot-copter
  setpoint: velocity_yaw        # velocity_yaw | position
gcs: {url: "udpin:127.0.0.1:14560"}
loop: {rate_hz: 20}
speed_mps: 2.0
path: straight
log: {dir: logs}
