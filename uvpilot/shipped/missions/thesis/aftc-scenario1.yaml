# Thesis section 4.3.3, scenario 1: adaptive fault-tolerant heading control (4.3) on the
# ALOS mission of 3.1 (WP1-WP4, Table 3.1 vessel, 0.3 m/s current towards 30 deg), with
# a 0.2 N m step yaw-moment fault on the steering from 20 s to 100 s.
# The fault is an additive yaw moment after the actuator (docs/thesis-deviations.md 39),
# written as a yaw disturbance: the acceleration times m33 = 0.403 kg m^2 is the moment.
# Fly it with the thesis's controller (control law adaptive-ftc, as here) and compare
# with the normal law by overriding control.law to los-heading; `uvpilot thesis-report
# --section 4.3` runs both (uvpilot/experiments/aftc_scenario.py).
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
path: hermite
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
  alos: {k_o: 100, kappa: 2.1}
control:
  law: adaptive-ftc
waypoints:            # [north_m, east_m]
  - [40, 24]          # WP1
  - [30, 90]          # WP2
  - [80, 100]         # WP3
  - [80, 170]         # WP4
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}
  current: {speed_mps: 0.3, direction_deg: 30}
  duration_s: 400
  seed: 1
  disturbances:
    - {axis: yaw, kind: constant, accel_rad_s2: 0.496278, start_s: 20, end_s: 100}   # 0.2 N m / m33
