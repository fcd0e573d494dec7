# Thesis 3.2.5.1, scenario 2: a sinusoidal lateral disturbance while the USV follows a straight line.
# Flown on the thesis's own design model (40)-(41): linear, e' = u psi_e as printed (the sway drift
# dropped), the same rudder actuator and disturbance, the five controllers designed on that model
# (docs/thesis-deviations.md, Serret-Frenet on the design model). Runner: uvpilot/experiments/sf_scenario.py
# (uvpilot thesis-report --section 3.2); the file 3.2-scenario2.yaml flies the same on the physical model.
runner: sf_scenario
model: design              # (40)-(41) as printed in e' = u psi_e, at the constant surge speed; rudder (42)-(44)
label: scenario-2
controllers: [controller-1, controller-2, controller-3]   # the three columns of Table 3.5
params:
  disturbance:             # sway acceleration a(t) = 0.4 sin(0.1 t), entering as tau_v = m22 a(t)
    kind: sine
    amplitude_mps2: 0.4    # 3.2.5: the sinusoidal one, 0.4 sin(0.1 t) m/s^2
    omega_rad_s: 0.1       # 3.2.5: sin(0.1 t)
    start_s: 60.0          # 3.2.5.1 (2): from the 60th second to the end of the path following
  duration_s: 200.0        # ours: the thesis states no duration
  dt_s: 0.02               # ours: the control period
  surge_mps: 0.1           # 3.2.5: the surge speed the surge loop holds
  path_east_m: 2.0         # 3.2.5: the line y = 2 m
  start:                   # 3.2.5: the vessel's initial pose
    north_m: 1.6
    east_m: 1.0
    heading_deg: 90.0
thesis:                    # Table 3.5 (scenario 2)
  max_cross_track_m: {controller-1: 0.3, controller-2: 0.12, controller-3: 0.05}
  max_heading_error_deg: {controller-1: 35, controller-2: 15, controller-3: 6}
  max_yaw_rate_deg_s: {controller-1: 6.5, controller-2: 3.5, controller-3: 2.5}
  extreme_rudder_command_deg: {controller-1: 24, controller-2: 22, controller-3: 21}
  max_rudder_rate_deg_s: {controller-1: 4.8, controller-2: 6.7, controller-3: 9.9}
