# Thesis section 4.4.4, mass scenario: the Table 4.3 USV (thesis-4.3, flown on the
# surge-steering LPV model (178)-(184), dynamics: lpv-178) carries 63.8 kg while its
# controller is designed around 23.8 kg. It starts at rest, heading 0, and tracks
# 0.5 m/s and a 45 deg heading, written here as a straight route at 45 deg from the
# start: on the line the LOS heading is 45 deg, as the thesis's heading reference.
# The payload goes on board at t = 0 (docs/thesis-deviations.md 46: the thesis gives no
# time; at a steady speed the mass is not observable, (178) with u' = 0 has no m).
# Flown with the LPV fault-tolerant controller (control law lpv-ftc); lpv-scenario1-lqr.yaml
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
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}
  duration_s: 120
  dt_s: 0.01
  payload:
    - {t_s: 0, mass_kg: 63.8}   # 23.8 kg hull + 40 kg payload
