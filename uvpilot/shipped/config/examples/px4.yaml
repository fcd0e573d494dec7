# uvpilot driving a PX4 vehicle in OFFBOARD. The setpoint stream starts when a mission
# starts and OFFBOARD is requested 1.2 s later. See README "PX4".
vehicle: usv
vessel: thesis-3.1
autopilot:
  url: "udpin:127.0.0.1:14540"
  kind: px4
  setpoint: velocity_yaw        # velocity_yaw | position
gcs: {url: "udpin:127.0.0.1:14560"}
loop: {rate_hz: 20}             # > 2 Hz, and several per COM_OF_LOSS_T
speed_mps: 1.5
path: straight
log: {dir: logs}
