# Thesis 4.2.3.1, scenario 1, second case: the adaptive FTTC of 4.2 against the normal controller on the Table 4.1 quadrotor,
# which rises from rest at the origin in hover trim to the set-point and holds it.
# Here the loss acts on each motor's deviation from the hover thrust, F_hover + (1 - l) (F - F_hover): the
# reading under which the loss leaves the vehicle able to hover (docs/thesis-deviations.md 116), not the
# physical fault of the other files.
# Runner: uvpilot/experiments/quad_aftc_scenario.py (uvpilot thesis-report --section 4.2).
runner: quad_aftc_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe, PWM [0, 0.05], 0.05 /s (4.2.3)
label: "scenario 1b, loss on the deviation from trim (a reading): 50 % loss in rear and left motors at 30 s"
controllers: [normal, adaptive]   # 4.2.3: the normal control method and the proposed FTTC
params:
  losses: {rear: 0.5, left: 0.5}   # 4.2.3.1 (1): 50 % loss in two neighbouring motors, rear and left
  fault_start_s: 30.0      # 4.2.3.1 (1): starting at the 30th second
  fault_on_trim_deviation: true   # the reading of docs/thesis-deviations.md 116
  duration_s: 70.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  reference: {x_m: 0.0, y_m: 0.0, z_m: 1.0, yaw_deg: 0.0}   # ours: a 1 m climb, then a hold
thesis:                    # 4.2.3.2
  overshoot_pct: {normal: "larger (Fig. 4.25 is scenario 2; no number)", adaptive: "smaller (no number)"}
  settling_s: {normal: "not stated", adaptive: "not stated"}
  crashed: {normal: "not stated", adaptive: "not stated"}
