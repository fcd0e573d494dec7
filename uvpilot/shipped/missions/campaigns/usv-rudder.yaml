# Base mission of the shipped campaign campaigns/usv-rudder-faults.yaml: the ALOS route of
# thesis 3.1.4 scenario 1 (WP1-WP4) flown by the rudder-steered vessel of thesis 4.4.4
# (Table 4.3, rudder +-30 deg), so that a rudder's loss of effectiveness and a rudder stuck
# at an angle are faults of a real rudder (thesis-3.1 steers with differential thrust; the
# Table 3.2 ship cannot hold this route at 1 m/s in any current, ours). The campaign puts
# its own fault, current and law into this mission (the sim below has none of its own).
vehicle: usv
vessel: thesis-4.3
frame: local
speed_mps: 1.0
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
