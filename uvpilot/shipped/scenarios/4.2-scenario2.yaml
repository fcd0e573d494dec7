# Thesis 4.2.3.1, scenario 2: the adaptive FTTC of 4.2 against the normal controller on the Table 4.1 quadrotor,
# which rises from rest at the origin in hover trim to the set-point and holds it.
# Runner: uvpilot/experiments/quad_aftc_scenario.py (uvpilot thesis-report --section 4.2).
runner: quad_aftc_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe, PWM [0, 0.05], 0.05 /s (4.2.3)
label: "scenario 2: 30 % loss in rear motor at 20 s, 1 N +x and 1 N down 40-50 s, noise 1e-4, C = 0.0245 m"
controllers: [normal, adaptive]   # 4.2.3: the normal control method and the proposed FTTC
params:
  losses: {rear: 0.3}      # 4.2.3.1 (2): 30 % loss solely in the rear motor
  fault_start_s: 20.0      # 4.2.3.1 (2): starting at the 20th second
  forces:                  # 4.2.3.1 (2): 1 N along vertical and 1 N along longitudinal, 40th to 50th second
    - {start_s: 40.0, end_s: 50.0, force_n: [1.0, 0.0, -1.0]}   # earth frame, z up: +x and downward
  noise_variance: 1.0e-4   # 4.2.3.1 (2): noise of variance 0.0001 on all measurements, held for dt_s
  noise_seed: 0            # ours: the generator's seed
  duration_s: 70.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  reference: {x_m: 0.0, y_m: 0.0, z_m: 1.0, yaw_deg: 0.0}   # ours: a 1 m climb, then a hold
  # Table 4.1's C = 1 has no unit; a propeller's drag torque over its thrust, k_M / k_F, measured on the
  # AscTec Hummingbird: 1.5e-9 N m/rpm^2 / 6.11e-8 N/rpm^2 = 0.0245 m (Michael, Mellinger, Lindsey, Kumar,
  # IEEE RAM 17(3), 2010; docs/thesis-deviations.md 114). The design is solved for it too.
  thrust_to_moment_m: 0.0245
  survival_seeds: 20       # ours: also fly noise seeds 0-19 and count the survivors (deviations 115)
thesis:                    # 4.2.3.3
  overshoot_pct: {normal: "crashes", adaptive: 60.0}
  settling_s: {normal: "crashes", adaptive: "not stated"}
  crashed: {normal: "yes", adaptive: "no"}
  survival: {normal: "crashes", adaptive: "holds"}
claims:                    # 4.2.3.3: the normal controller "cannot prevent this serious consequence" (the crash),
                           # the proposed "can eventually maintain the quadrotor's stability"
  crashed: {normal: {equals: "yes"}, adaptive: {equals: "no"}}
  survival: {normal: {lower_than: adaptive}, adaptive: {higher_than: normal}}
