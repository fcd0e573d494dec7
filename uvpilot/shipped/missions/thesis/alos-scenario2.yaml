# Thesis section 3.1.4, scenario 2 (3.1.4.1, 3.1.4.3): the time-varying lookahead
# (35) with Delta_min = 2 m and Delta_max = 6 m, on the route and current of
# scenario 1. The thesis compares it with a constant lookahead Delta = 4 m; that
# comparison run uses this file with guidance.lookahead overridden to 4 m (the
# scenario test does the override), so only the lookahead law differs.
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
