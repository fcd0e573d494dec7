# Thesis 4.1.3 scenario 3: scenario 1 with Gaussian sensor noise of variance 1e-4 (every
# 0.01 s), flown with the proposed learning-based FTTC (quad-fuzzy, 4.1.2.3).
# Twin: quad-4.1-scenario3-baseline.yaml. Runner: uvpilot/experiments/quad_fuzzy_scenario.py
# (uvpilot thesis-report --section 4.1).
# The Table 4.1 quadrotor hovers at (north 0, east 0, up 1) and steps at t = 0 to the
# runner's reference x = y = 1 m, z = 2 m of the thesis earth frame (north-west-up), i.e.
# north 1, east -1, up 2; the fault hits at 12 s, when the step has settled.
# Differences from the runner: the reference is the carrot of the mission's waypoint (at
# speed_mps 100 the carrot reaches the waypoint, 1.73 m away and within lookahead_m 2, in
# two 0.01 s steps: a step as in the runner, 0.02 s later); the controller sees the NavState
# (float32 on the wire) instead of QuadrotorSim.measure(); the world has a ground (not
# reached here); the run ends when the hover of loiter_s 30 s inside the 0.5 m radius is
# done (about 31 s: past the runner's 30 s) instead of at 30 s.
vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 100
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5}
control: {law: quad-fuzzy}
waypoints:
  - {north_m: 1, east_m: -1, up_m: 2, loiter_s: 30}
sim:
  start: {north_m: 0, east_m: 0, up_m: 1, heading_deg: 0}
  duration_s: 45
  seed: 0
  dt_s: 0.01
  faults:
    - {motor: front, kind: loe, value: 0.25, start_s: 12}
    - {motor: rear, kind: loe, value: 0.25, start_s: 12}
    - {motor: left, kind: loe, value: 0.25, start_s: 12}
    - {motor: right, kind: loe, value: 0.25, start_s: 12}
  # the runner's SensorNoise(1e-4, 0.01 s, seed 0)
  noise: {variance: 0.0001, sample_s: 0.01, seed: 0}
