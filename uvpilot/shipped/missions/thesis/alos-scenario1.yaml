# Thesis section 3.1.4, scenario 1 (3.1.4.1): adaptive LOS path following of the
# Table 3.1 USV through WP1-WP4 on a cubic Hermite path at a constant 1.5 m/s,
# against a constant current of 0.3 m/s at 30 deg. Observer gain K_o = 100 (28) and
# adaptation gain kappa = 2.1 (30); time-varying lookahead (35) with
# Delta_min = 2 m, Delta_max = 6 m, K_e1 = 4, K_e2 = 1 (3.1.4.2).
# The thesis does not say whether 30 deg is where the current comes from or goes
# to; we read it as flowing towards 30 deg (north-north-east).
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
