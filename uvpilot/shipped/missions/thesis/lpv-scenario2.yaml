# Thesis section 4.4.4, rudder-fault scenario: the Table 4.3 USV (thesis-4.3, flown on
# the surge-steering LPV model (178)-(184), dynamics: lpv-178) at its nominal 23.8 kg
# starts at 0.5 m/s, heading 0, and tracks 0.5 m/s and a 45 deg heading, written here
# as a straight route at 45 deg from the start (on the line the LOS heading is 45 deg).
# The rudder loses 50 % of its effectiveness at 4 s (a loe fault, (11)).
# Flown with the LPV fault-tolerant controller (control law lpv-ftc); lpv-scenario2-lqr.yaml
# flies the same with the fixed gain K_st1. The scenario runner
# (uvpilot/experiments/lpv_scenario.py, `uvpilot thesis-report --section 4.4`) runs the same
# scenario on (178) without guidance or actuator lags.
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
  law: lpv-ftc
waypoints:            # [north_m, east_m]
  - [0, 0]
  - {north_m: 7.0711, east_m: 7.0711, acceptance_radius_m: 1}   # 10 m at 45 deg
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0.5}
  duration_s: 120
  dt_s: 0.01
  faults:
    - {actuator: rudder, kind: loe, value: 0.5, start_s: 4}   # 50 % rudder effectiveness from 4 s
