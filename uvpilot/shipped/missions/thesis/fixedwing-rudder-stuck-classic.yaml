# Thesis section 5.3, the single-UAV case (rudder stuck at -10 deg at 10 s) flown with
# the classic direct adaptive FTC (no mu-modification, control law fw-mrac-classic). Everything else is fixedwing-rudder-stuck.yaml (see there).
vehicle: fixedwing
airframe: thesis-5.3
frame: local
speed_mps: 139
altitude_m: 300
guidance:
  law: los
  lookahead: 3000
  switching: {kind: circle, acceptance_radius_m: 600}
control: {law: fw-mrac-classic}
waypoints:
  - [0, 20000]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 90}
  duration_s: 60
  seed: 0
  dt_s: 0.02
  faults:
    - {surface: rudder, kind: stuck, value_deg: -10, start_s: 10}
