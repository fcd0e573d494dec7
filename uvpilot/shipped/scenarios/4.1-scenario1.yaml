# Thesis 4.1.3.1, scenario 1: the learning-based FTTC of 4.1 against the Theorem 5 baseline on the
# Table 4.1 quadrotor. Runner: uvpilot/experiments/quad_fuzzy_scenario.py (uvpilot thesis-report --section 4.1).
runner: quad_fuzzy_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe (thesis-4.1)
label: "scenario 1: 25 % loss in all motors at 12 s"
controllers: [baseline, proposed]   # 4.1.3: the baseline tracking control and the proposed controller
params:
  motor_losses: {front: 0.25, rear: 0.25, left: 0.25, right: 0.25}   # 4.1.3.1 (1): 25 % loss of effectiveness in all motors
  fault_start_s: 12.0      # 4.1.3.1: the faults occur at the 12th second
  duration_s: 30.0         # ours: the thesis states no duration
  dt_s: 0.01               # 4.1.3.1 (3): the sampling time 0.01 s (ours for the control period too)
  start: {x_m: 0.0, y_m: 0.0, z_m: 1.0}   # ours: airborne in hover trim (z up), so noise cannot put it below ground
  reference: {x_m: 1.0, y_m: 1.0, z_m: 2.0, yaw_deg: 0.0}   # ours: 4.1.3 flies x, y, z at once, no numbers
  settle_band_m: 0.05      # ours: the band the settling time is measured to
thesis:
  max_x_error_m: "almost the same (Fig. 4.4-4.5, 4.15)"
  max_y_error_m: "almost the same (Fig. 4.4-4.5, 4.15)"
  max_z_error_m: {baseline: 0.9, proposed: 0.15}   # 4.1.3.2: the altitude loss of each controller
claims:                    # 4.1.3.2: "almost the same good performances in longitudinal direction are achieved by
                           # both"; lateral "the similar results"; "both ... back to the desired height"
  max_x_error_m: {baseline: {same_as: proposed}, proposed: {same_as: baseline}}
  max_y_error_m: {baseline: {same_as: proposed}, proposed: {same_as: baseline}}
  crashed: {equals: "no"}
