# Thesis section 5.3, the single-UAV case: the rudder stuck at -10 deg at 10 s, flown with the
# direct adaptive FTC with mu-modification (5.2.2, control law fw-mrac). The thesis gives no
# route: the aircraft flies a straight leg east at its trim speed, so the only disturbance is
# the fault. fixedwing-rudder-stuck-classic.yaml (the classic direct adaptive FTC, no
# mu-modification) and fixedwing-rudder-stuck-lqr.yaml (the fixed LQR gain) are the same case
# with the comparison laws.
#   uvpilot sim thesis/fixedwing-rudder-stuck
vehicle: fixedwing
airframe: thesis-5.3
frame: local
speed_mps: 139
altitude_m: 300
guidance:
  law: los
  lookahead: 3000
  switching: {kind: circle, acceptance_radius_m: 600}
control: {law: fw-mrac}
waypoints:
  - [0, 20000]
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 90}
  duration_s: 60
  seed: 0
  dt_s: 0.02
  faults:
    - {surface: rudder, kind: stuck, value_deg: -10, start_s: 10}
