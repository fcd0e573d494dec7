# Thesis 4.2.3 scenario 2: 30 % loss in the rear motor at 20 s, 1 N north and 1 N down
# from 40 s to 50 s, sensor noise 1e-4, flown with the adaptive FTTC (quad-aftc,
# (139)-(152)).
# Twin: quad-4.2-scenario2-normal.yaml. Runner: uvpilot/experiments/quad_aftc_scenario.py, case
# rear-30-gust
# (uvpilot thesis-report --section 4.2). The Table 4.1 quadrotor rises from the origin to
# the runner's set-point (0, 0, 1 m, psi 0) and holds it; PWM in [0, 0.05], 0.05 / s.
# Differences from the runner: the 1 m set-point is the carrot of the mission's waypoint
# (speed_mps 100: it reaches the waypoint, 1 m above, in one 0.01 s step, as the runner's
# step); the controller sees the NavState (float32 on the wire); the world has a ground:
# the vehicle starts on it (the runner's sim has none and starts in trim at z = 0), and
# a crash is a descent through it faster than 0.5 m/s (the runner: any descent below
# z = 0), so the crash times differ by the last few centimetres of the fall; the run ends
# after the hover of loiter_s 70 s inside the 0.5 m radius (about 71 s) instead of at 70 s.
# On our numbers this case is on the edge (docs/thesis-deviations.md item 90): with noise
# seed 0 the adaptive law holds (largest altitude error about 0.68 m), but this airframe reads
# Table 4.1's C as 1 m, and the runner with that reading (4.2-scenario2-c-1m) holds over only a
# few of its 20 noise seeds (docs/thesis-results.md, section 4.2; with the measured C = 0.0245 m
# it holds over all 20). Its normal twin crashes with every seed.
vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 100
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5}
control: {law: quad-aftc}
waypoints:
  - {north_m: 0, east_m: 0, up_m: 1, loiter_s: 70}
sim:
  start: {north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}
  duration_s: 90
  seed: 0
  dt_s: 0.01
  faults:
    - {motor: rear, kind: loe, value: 0.3, start_s: 20}
  # the runner's ForceDisturbance(40, 50, (1, 0, -1)): 1 N +x (north), 1 N down
  disturbances:
    - {axis: north, force_n: 1, start_s: 40, end_s: 50}
    - {axis: up, force_n: -1, start_s: 40, end_s: 50}
  # the runner's SensorNoise(1e-4, 0.01 s, seed 0)
  noise: {variance: 0.0001, sample_s: 0.01, seed: 0}
