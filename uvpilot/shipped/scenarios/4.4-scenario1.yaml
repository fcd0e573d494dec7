# Thesis 4.4.4.1 (example 1), the mass-variation scenario: the LPV FTC (gains scheduled on the estimated mass and rudder
# effectiveness, smooth switch (225)) against the fixed vertex gain K_st1 (the thesis's LQR).
# Runner: uvpilot/experiments/lpv_scenario.py (uvpilot thesis-report --section 4.4).
runner: lpv_scenario
model: design              # the thesis's design model (178) with hard saturation, not the 3-DOF plant
                           # (docs/thesis-deviations.md items 41 and 47); the row label says so
label: "mass 23.8 -> 63.8 kg"
controllers: [proposed, fixed_kst1]
params:
  duration_s: 20.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  speed_ref_mps: 0.5       # ours, as the rudder-fault example's 0.5 m/s
  heading_ref_deg: 45.0    # ours, as the rudder-fault example's 45 deg
  initial_speed_mps: 0.0   # ours: starts at rest, heading 0
  true_mass_kg: 63.8       # 4.4.4.1: m = m0 + dm = 63.8 kg; the controllers are designed around m0 = 23.8 kg
thesis:                    # 4.4.4
  mass_estimate_settle_s: {proposed: 3.5}
  rms_speed_error_mps: "proposed remarkably smaller"
claims:                    # 4.4.4.1: "the proposed controller remarkably outperforms LQR controller when mass changes"
  rms_speed_error_mps: {proposed: {lower_than: fixed_kst1}, fixed_kst1: {higher_than: proposed}}
