# Thesis 4.4.4.1 (example 1) re-staged: the mass changes suddenly in cruise and the speed reference changes after
# it, so that the surge loop's response with the new mass is what the controllers are compared on
# (docs/thesis-deviations.md item 126; at a steady speed (178) does not depend on the mass, item 49).
# The speed step dv = 0.03 m/s is the largest multiple of 0.01 m/s the fault-free K_st1 loop at 23.8 kg flies
# with its raw thrust demand within 2 N (1.993 N; 0.04 m/s asks 2.54 N).
# Runner: uvpilot/experiments/lpv_scenario.py (uvpilot thesis-report --section 4.4).
runner: lpv_scenario
model: design              # the thesis's design model (178) with hard saturation (items 41 and 47)
label: "mass 23.8 -> 63.8 kg in cruise at 5 s, speed step at 10 s"
controllers: [proposed, fixed_kst1]
params:
  duration_s: 40.0         # ours
  dt_s: 0.01
  speed_ref_mps: 0.5       # ours, as 4.4-scenario1
  heading_ref_deg: 45.0    # ours: held from the start (no turn)
  initial_heading_deg: 45.0
  initial_speed_mps: 0.5   # ours: in steady cruise at 23.8 kg
  true_mass_kg: 63.8       # 4.4.4.1: m = m0 + dm = 63.8 kg
  mass_change_s: 5.0       # item 126
  speed_step_s: 10.0       # item 126: the thesis's 3.5 s of estimation + 2 s of switching after the change, rounded up
  speed_ref_after_mps: 0.53  # item 126's rule: 0.5 + 0.03 m/s
  metrics_from_s: 10.0     # item 126: the RMS surge error from the speed step to the end
thesis:                    # 4.4.4
  mass_estimate_settle_s: {proposed: 3.5}
  rms_speed_error_mps: "proposed remarkably smaller"
claims:                    # 4.4.4.1: "the proposed controller remarkably outperforms LQR controller when mass changes"
  rms_speed_error_mps: {proposed: {lower_than: fixed_kst1}, fixed_kst1: {higher_than: proposed}}
