# Thesis 4.4.4.3 (example 3), the rudder-fault scenario: the LPV FTC (gains scheduled on the estimated mass and rudder
# effectiveness, smooth switch (225)) against the fixed vertex gain K_st1 (the thesis's LQR).
# Runner: uvpilot/experiments/lpv_scenario.py (uvpilot thesis-report --section 4.4).
runner: lpv_scenario
model: design              # the thesis's design model (178) with hard saturation, not the 3-DOF plant
                           # (docs/thesis-deviations.md items 41 and 47); the row label says so
label: "50 % rudder loss at 4 s"
controllers: [proposed, fixed_kst1]
params:
  duration_s: 20.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  speed_ref_mps: 0.5       # 4.4.4.3: the surge speed is set at 0.5 m/s
  heading_ref_deg: 45.0    # 4.4.4.3: the desired angle, 45 deg
  initial_speed_mps: 0.5   # ours: starts at the set surge speed, heading 0 (4.4.4: rudder at 0 deg)
  true_mass_kg: 23.8       # 4.4.4.3: m0 = 23.8 kg, the mass K_st1 is tuned at
  rudder_loss: 0.5         # 4.4.4.3: the rudder loses 50 % of its effectiveness
  rudder_loss_start_s: 4.0 # 4.4.4.3: occurs at the 4th second
thesis:                    # 4.4.4
  max_rudder_command_deg: {proposed: "within +-30 (no saturation)", fixed_kst1: "beyond +-30 between 5 s and 6 s"}
  max_yaw_rate_deg_s: "proposed smaller than LQR"
  rms_heading_error_deg: "proposed significantly smaller"
  rudder_effectiveness_end: {proposed: "well estimated (0.5)"}
claims:                    # 4.4.4.3: "rudder is operated without saturation by the proposed controller, while the
                           # compared controller violates the constraint of rudder deflection"; "smaller heading (yaw) rate";
                           # "the proposed controller significantly outperforms the fixed-gain controller" (Fig. 4.45, yaw)
  max_rudder_command_deg: {proposed: {below: 30}, fixed_kst1: {above: 30}}
  max_yaw_rate_deg_s: {proposed: {lower_than: fixed_kst1}, fixed_kst1: {higher_than: proposed}}
  rms_heading_error_deg: {proposed: {lower_than: fixed_kst1}, fixed_kst1: {higher_than: proposed}}
