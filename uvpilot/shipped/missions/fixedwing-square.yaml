# The fixed-wing UAV of thesis chapter 5 (airframe thesis-5.3, trimmed at 139 m/s) flies a
# 20 km square at a constant 300 m, alone, with the integral-augmented LQR inner loop (233).
#   uvpilot sim missions/fixedwing-square.yaml
vehicle: fixedwing
airframe: thesis-5.3
frame: local
speed_mps: 139
altitude_m: 300
guidance:
  law: los
  lookahead: 3000
  switching: {kind: circle, acceptance_radius_m: 600}
control: {law: fw-lqr}
waypoints:
  - [0, 20000]
  - [-20000, 20000]
  - [-20000, 0]
  - [0, 0]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 90}
  duration_s: 800
  seed: 0
  dt_s: 0.02
