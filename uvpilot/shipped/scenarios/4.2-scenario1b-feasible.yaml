# Thesis 4.2.3.1, scenario 1b at a size the vehicle can carry (ours, not in the thesis): the adaptive FTTC of 4.2 against the normal controller on the Table 4.1 quadrotor,
# which rises from rest at the origin in hover trim to the set-point and holds it.
# Runner: uvpilot/experiments/quad_aftc_scenario.py (uvpilot thesis-report --section 4.2).
runner: quad_aftc_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe, PWM [0, 0.05], 0.05 /s (4.2.3)
label: "ours (scenario 1b at a feasible size): 25 % loss in rear and left motors at 30 s"
controllers: [normal, adaptive]   # 4.2.3: the normal control method and the proposed FTTC
params:
  losses: {rear: 0.25, left: 0.25}   # ours: half of scenario 1b's loss (its 50 % leaves 12 N < 13.73 N weight)
  fault_start_s: 30.0      # 4.2.3.1 (1): scenario 1b's 30th second
  duration_s: 70.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  reference: {x_m: 0.0, y_m: 0.0, z_m: 1.0, yaw_deg: 0.0}   # ours: a 1 m climb, then a hold
thesis:
  overshoot_pct: {normal: "not in the thesis", adaptive: "not in the thesis"}
  settling_s: {normal: "not in the thesis", adaptive: "not in the thesis"}
  crashed: {normal: "not in the thesis", adaptive: "not in the thesis"}
  estimate: "not in the thesis"
  thrust: "not in the thesis"
