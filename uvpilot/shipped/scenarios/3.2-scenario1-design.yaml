# Thesis 3.2.5.1, scenario 1: a constant lateral disturbance while the USV follows a straight line.
# Flown on the thesis's own design model (40)-(41): linear, e' = u psi_e as printed (the sway drift
# dropped), the same rudder actuator and disturbance, the five controllers designed on that model
# (docs/thesis-deviations.md, Serret-Frenet on the design model). Runner: uvpilot/experiments/sf_scenario.py
# (uvpilot thesis-report --section 3.2); the file 3.2-scenario1.yaml flies the same on the physical model.
runner: sf_scenario
model: design              # (40)-(41) as printed in e' = u psi_e, at the constant surge speed; rudder (42)-(44)
label: scenario-1
controllers: [controller-1, controller-2, controller-3]   # the three columns of Table 3.4
params:
  disturbance:             # sway acceleration a(t), entering as tau_v = m22 a(t)
    kind: step
    amplitude_mps2: -0.4   # 3.2.5: the constant disturbance, -0.4 m/s^2
    start_s: 60.0          # 3.2.5.1: from the 60th second
    end_s: 140.0           # 3.2.5.1: to the 140th second
  duration_s: 200.0        # ours: the thesis states no duration
  dt_s: 0.02               # ours: the control period
  surge_mps: 0.1           # 3.2.5: the surge speed the surge loop holds
  path_east_m: 2.0         # 3.2.5: the line y = 2 m, from x = 0 to x = 20 m
  start:                   # 3.2.5: the vessel's initial pose
    north_m: 1.6
    east_m: 1.0
    heading_deg: 90.0
thesis:                    # Table 3.4 (scenario 1)
  max_cross_track_m: {controller-1: 0.28, controller-2: 0.065, controller-3: 0.03}
  max_heading_error_deg: {controller-1: 23, controller-2: 10, controller-3: 7}
  max_yaw_rate_deg_s: {controller-1: 7.8, controller-2: 5.2, controller-3: 4}
  extreme_rudder_command_deg: {controller-1: -30.5, controller-2: -30, controller-3: -29.5}
  max_rudder_rate_deg_s: {controller-1: 12, controller-2: 15, controller-3: 20}
