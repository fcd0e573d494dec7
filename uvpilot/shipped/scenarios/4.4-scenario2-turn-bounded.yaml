# Thesis 4.4.4.3 (example 3) with the input-bounded vertex design of docs/thesis-deviations.md item 127 (both
# controllers), staged as 4.4-scenario2-turn: the fault strikes during the turn, as the thesis describes it
# ("at 4th second when the rudder is tracking the desired angle (45 deg)"; K_st1 breaks the rudder limit between
# 5 s and 6 s): docs/thesis-deviations.md item 126. The heading reference steps from 0 to 45 deg at
# 4 s - t_mid = 1.78 s, t_mid = 2.22 s being the time the fault-free K_st1 loop takes from the step to 22.5 deg.
# Runner: uvpilot/experiments/lpv_scenario.py (uvpilot thesis-report --section 4.4).
runner: lpv_scenario
model: design              # the thesis's design model (178) with hard saturation (items 41 and 47)
label: "50 % rudder loss at 4 s, mid-turn, input-bounded design"
controllers: [proposed, fixed_kst1]
params:
  duration_s: 20.0         # as 4.4-scenario2
  dt_s: 0.01
  speed_ref_mps: 0.5       # 4.4.4.3: the surge speed is set at 0.5 m/s
  heading_ref_deg: 45.0    # 4.4.4.3: the desired angle, 45 deg
  initial_speed_mps: 0.5   # as 4.4-scenario2: at the set speed, heading 0, rudder at 0 deg
  heading_step_s: 1.78     # item 126's rule: 4 s - 2.22 s
  true_mass_kg: 23.8       # 4.4.4.3: m0 = 23.8 kg
  rudder_loss: 0.5         # 4.4.4.3: 50 % loss of effectiveness
  rudder_loss_start_s: 4.0 # 4.4.4.3: at the 4th second
  metrics_from_s: 4.0      # item 126: the RMS heading error from the fault to the end
  design_weight_scale: 3.1622776601683794e-4   # item 127: the first feasible scale of Q and R (10^-3.5)
  design_bound_heading_deg: 45.0   # item 127: the thrust and rudder bounds held from a 45 deg heading step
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
