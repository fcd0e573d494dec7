# Thesis 4.4.5, in simulation: take-off with a 0.2 kg payload on a drained battery, LPV gains (194) on the
# bounding box (227) against the vertex gain K_lqr. The thesis gives no trajectory numbers (Figs. 4.50-4.52):
# we fly the take-off, a climb at climb_rate_mps to target_height_m, then a hold, from the ground: the vehicle
# starts landed at z = 0 with its motors at the unloaded, charged trim (below the loaded, drained weight).
# Runner: uvpilot/experiments/quad_lpv_scenario.py (uvpilot thesis-report --section 4.4.5).
runner: quad_lpv_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe
label: "take-off, 0.2 kg payload, 11.7 V (80 %)"
controllers: [lpv, lpv_gain_only, k_lqr]   # lpv_gain_only (ours): the LPV gain with the nominal trim
params:
  duration_s: 30.0         # ours
  dt_s: 0.01               # ours: the control period
  payload_kg: 0.2          # 4.4.5: a 0.2 kg payload, from the start
  battery_start_v: 11.7    # 4.4.5: 11.7 V instead of 12.5 V (80 % effectiveness), from the start
  climb_rate_mps: 0.2      # ours
  target_height_m: 1.0     # ours
  noise_variance: 1.0e-4   # 4.1.3's sensor noise: variance 1e-4
  noise_period_s: 0.01     #   sampled every 0.01 s
  noise_seed: 0            # ours: the generator's seed
  residual_window_s: 5.0   # ours: the height residual is averaged over the last 5 s
thesis:                    # 4.4.5 (null: no claim)
  max_lateral_deviation_m: {k_lqr: 0.6, lpv: "smaller than K_lqr"}        # about 0.6 m during take-off
  height_residual_m: {k_lqr: 0.1, lpv: "smaller than K_lqr"}              # about 0.1 m
  max_height_error_after_climb_m: {k_lqr: null, lpv: "smaller than K_lqr"}
  min_height_m: {}                                                        # 0: the ground holds it
  liftoff_s: {}                                                           # ours: the first sample above the ground
  max_pwm: {k_lqr: "little PWM change", lpv: "PWM raised to compensate"}
claims:                    # 4.4.5: the compared controller's "significant deviation (around 0.6 m along the Y
                           # direction)" and "residual of 0.1 m" are put down to its lack of compensation, which lpv has
  max_lateral_deviation_m: {lpv: {lower_than: k_lqr}}
  height_residual_m: {lpv: {lower_than: k_lqr}}
