# Thesis 4.2.3.1, scenario 1, first case: the adaptive FTTC of 4.2 against the normal controller on the Table 4.1 quadrotor,
# which rises from rest at the origin in hover trim to the set-point and holds it.
# Here the loss acts on each motor's deviation from the hover thrust, F_hover + (1 - l) (F - F_hover): the
# reading under which the loss leaves the vehicle able to hover (docs/thesis-deviations.md 116), not the
# physical fault of the other files.
# Runner: uvpilot/experiments/quad_aftc_scenario.py (uvpilot thesis-report --section 4.2).
runner: quad_aftc_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe, PWM [0, 0.05], 0.05 /s (4.2.3)
label: "scenario 1a, loss on the deviation from trim (a reading): 60 % loss in all motors at 30 s"
controllers: [normal, adaptive]   # 4.2.3: the normal control method and the proposed FTTC
params:
  losses: {front: 0.6, rear: 0.6, left: 0.6, right: 0.6}   # 4.2.3.1 (1): 60 % loss in all four motors
  fault_start_s: 30.0      # 4.2.3.1 (1): at the 30th second
  fault_on_trim_deviation: true   # the reading of docs/thesis-deviations.md 116
  duration_s: 70.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  reference: {x_m: 0.0, y_m: 0.0, z_m: 1.0, yaw_deg: 0.0}   # ours: a 1 m climb, then a hold
thesis:                    # 4.2.3.2
  overshoot_pct: {normal: 80.0, adaptive: 20.0}
  settling_s: {normal: 30.0, adaptive: 10.0}
  crashed: {normal: "no (returns to the set-point)", adaptive: "no"}
claims:                    # 4.2.3.2: "the UQH can be steered to return to the intended altitude by both controllers"
  crashed: {equals: "no"}
