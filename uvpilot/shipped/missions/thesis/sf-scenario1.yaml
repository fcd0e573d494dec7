# Thesis section 3.2.5, scenario 1 (3.2.5.1): Serret-Frenet path following of the
# Table 3.2 USV (thesis-3.2) on the straight line y = 2 m (here east 2 m, heading north,
# x = north from 0 to 20 m) at a surge speed of 0.1 m/s, from (1.6, 1) m at 90 deg, with
# Controller-3 of Table 3.3 (TV-ADCTC with actuator and state constraints), against
# a constant lateral disturbance of -0.4 m/s^2 from 60 s to 140 s.
#
# At this amplitude the vessel cannot hold the path on the physical model
# (docs/thesis-deviations.md item 35, uvpilot/experiments/sf_scenario.py): a sway acceleration
# a drifts the hull at m22 a / d22 = 0.80 m/s against the 0.1 m/s surge (a crab angle of
# 83 deg), and its Munk moment (m11 - m22) u v = 0.64 N m is 2.3 times the
# rudder's largest moment (0.274 N m at 35 deg), so the vessel spins and no controller
# holds the line. The thesis's small errors come from (40) dropping the drift; the
# qualitative comparisons are made with the amplitudes scaled by 0.0270
# (sf_scenario.linear_range_scale), see tests/test_sf_pipeline.py.
#
# The first waypoint's acceptance radius puts the start within the switching distance
# (37) of it, so the first step switches onto the line [0, 2] -> [20, 2]; the guidance's
# LOS heading is computed but not used: the controller steers from e and psi_e.
vehicle: usv
vessel: thesis-3.2
frame: local
speed_mps: 0.1
path: straight
guidance:
  law: los
  switching: along_track
control:
  law: sf-controller-3
  sf: {design_speed_mps: 0.1}   # the surge speed (40)-(41) is linearised at
waypoints:            # [north_m, east_m]
  - {north_m: 0, east_m: 2, acceptance_radius_m: 2}
  - {north_m: 20, east_m: 2, acceptance_radius_m: 0.1}
sim:
  start: {north_m: 1.6, east_m: 1, heading_deg: 90, speed_mps: 0.1}
  duration_s: 200
  seed: 0
  dt_s: 0.02
  disturbances:
    - {axis: sway, kind: constant, accel_mps2: -0.4, start_s: 60, end_s: 140}
