# Thesis 3.2.5.1, scenario 3: a larger constant lateral disturbance, flown by the controllers of 3.2.5.4.
# Flown on the thesis's own design model (40)-(41): linear, e' = u psi_e as printed (the sway drift
# dropped), the same rudder actuator and disturbance, the five controllers designed on that model
# (docs/thesis-deviations.md, Serret-Frenet on the design model). Runner: uvpilot/experiments/sf_scenario.py
# (uvpilot thesis-report --section 3.2); the file 3.2-scenario3.yaml flies the same on the physical model.
runner: sf_scenario
model: design              # (40)-(41) as printed in e' = u psi_e, at the constant surge speed; rudder (42)-(44)
label: scenario-3
controllers: [controller-3, controller-4, controller-5]   # 3.2.5.4 compares these three
params:
  disturbance:             # sway acceleration a(t), entering as tau_v = m22 a(t)
    kind: step
    amplitude_mps2: 0.5    # 3.2.5.1 (3): 0.5 m/s^2
    start_s: 60.0          # 3.2.5.1: from the 60th second
    end_s: 140.0           # 3.2.5.1: to the 140th second
  duration_s: 200.0        # ours: the thesis states no duration
  dt_s: 0.02               # ours: the control period
  surge_mps: 0.1           # 3.2.5: the surge speed the surge loop holds
  path_east_m: 2.0         # 3.2.5: the line y = 2 m
  start:                   # 3.2.5: the vessel's initial pose
    north_m: 1.6
    east_m: 1.0
    heading_deg: 90.0
thesis:                    # 3.2.5.4 gives numbers for controller 3 only; 4 and 5 lose the path or the limits
  max_cross_track_m: {controller-3: 0.04}
  max_heading_error_deg: {controller-3: 8}
