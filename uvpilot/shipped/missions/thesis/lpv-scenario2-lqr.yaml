# Thesis section 4.4.4, rudder-fault scenario, flown with the comparison law: the fixed
# vertex gain K_st1 (23.8 kg, healthy rudder; control law lpv-lqr), not scheduled on the
# estimates. Everything else is lpv-scenario2.yaml (see there).
vehicle: usv
vessel: thesis-4.3
frame: local
speed_mps: 0.5
path: straight
guidance:
  law: los
  lookahead: 4
  switching: along_track
control:
  law: lpv-lqr
waypoints:            # [north_m, east_m]
  - [0, 0]
  - {north_m: 7.0711, east_m: 7.0711, acceptance_radius_m: 1}   # 10 m at 45 deg
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0.5}
  duration_s: 120
  dt_s: 0.01
  faults:
    - {actuator: rudder, kind: loe, value: 0.5, start_s: 4}   # 50 % rudder effectiveness from 4 s
