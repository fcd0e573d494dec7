# Thesis 4.1.3.1, scenario 2: the learning-based FTTC of 4.1 against the Theorem 5 baseline on the
# Table 4.1 quadrotor. Runner: uvpilot/experiments/quad_fuzzy_scenario.py (uvpilot thesis-report --section 4.1).
runner: quad_fuzzy_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe (thesis-4.1)
label: "scenario 2: 20 % loss in front and left motors at 12 s"
controllers: [baseline, proposed]   # 4.1.3: the baseline tracking control and the proposed controller
params:
  motor_losses: {front: 0.2, left: 0.2}   # 4.1.3.1 (2): 20 % loss in two neighbouring motors (ours: front and left)
  fault_start_s: 12.0      # 4.1.3.1: the faults occur at the 12th second
  duration_s: 30.0         # ours: the thesis states no duration
  dt_s: 0.01               # 4.1.3.1 (3): the sampling time 0.01 s (ours for the control period too)
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}   # ours: airborne in hover trim (z up), so noise cannot put it below ground
  reference: {x_m: 1.0, y_m: 1.0, z_m: 2.0, yaw_deg: 0.0}   # ours: 4.1.3 flies x, y, z at once, no numbers
  settle_band_m: 0.05      # ours: the band the settling time is measured to
thesis:
  max_x_error_m: "smaller with the proposed controller (Fig. 4.9-4.10)"
  max_y_error_m: "smaller with the proposed controller (Fig. 4.9-4.10)"
  max_z_error_m: {baseline: "> 0.6", proposed: "< 0.1"}   # 4.1.3.3: the altitude loss of each controller
claims:                    # 4.1.3.3: "over 0.6 m of overshoot" (tracking controller), "less than 0.1 m of
                           # overshoot" (proposed); "significantly improved ... in both longitudinal and lateral directions"
  max_x_error_m: {baseline: {higher_than: proposed}, proposed: {lower_than: baseline}}
  max_y_error_m: {baseline: {higher_than: proposed}, proposed: {lower_than: baseline}}
  max_z_error_m: {baseline: {above: 0.6}, proposed: {below: 0.1}}
  crashed: {equals: "no"}
