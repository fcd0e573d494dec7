# Thesis section 4.4.4, mass scenario, flown with the comparison law: the fixed vertex
# gain K_st1 (23.8 kg, healthy rudder; control law lpv-lqr), not scheduled on the
# estimates. Everything else is lpv-scenario1.yaml (see there).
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
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}
  duration_s: 120
  dt_s: 0.01
  payload:
    - {t_s: 0, mass_kg: 63.8}   # 23.8 kg hull + 40 kg payload
