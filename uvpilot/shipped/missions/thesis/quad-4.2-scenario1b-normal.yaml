# Thesis 4.2.3 scenario 1b: 50 % loss in the rear and left motors at 30 s, flown with the
# normal controller (quad-normal, (121)), the comparison law.
# Twin: quad-4.2-scenario1b.yaml. Runner: uvpilot/experiments/quad_aftc_scenario.py, case
# rear-left-50
# (uvpilot thesis-report --section 4.2). The Table 4.1 quadrotor rises from the origin to
# the runner's set-point (0, 0, 1 m, psi 0) and holds it; PWM in [0, 0.05], 0.05 / s.
# Differences from the runner: the 1 m set-point is the carrot of the mission's waypoint
# (speed_mps 100: it reaches the waypoint, 1 m above, in one 0.01 s step, as the runner's
# step); the controller sees the NavState (float32 on the wire); the world has a ground:
# the vehicle starts on it (the runner's sim has none and starts in trim at z = 0), and
# a crash is a descent through it faster than 0.5 m/s (the runner: any descent below
# z = 0), so the crash times differ by the last few centimetres of the fall; the run ends
# after the hover of loiter_s 70 s inside the 0.5 m radius (about 71 s) instead of at 70 s.
# On our numbers the vehicle crashes (see the runner and the README): `uvpilot sim`
# reports "crashed at t = ..." and exits 1, the honest result.
vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 100
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5}
control: {law: quad-normal}
waypoints:
  - {north_m: 0, east_m: 0, up_m: 1, loiter_s: 70}
sim:
  start: {north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}
  duration_s: 90
  seed: 0
  dt_s: 0.01
  faults:
    - {motor: rear, kind: loe, value: 0.5, start_s: 30}
    - {motor: left, kind: loe, value: 0.5, start_s: 30}
