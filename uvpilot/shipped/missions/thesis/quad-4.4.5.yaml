# Thesis 4.4.5: take-off with a 0.2 kg payload on a battery at 11.7 V (effectiveness 80 %
# instead of 100 % at 12.5 V), both from the start; flown with the LPV controller
# (quad-lpv: (185), (194), bounding box (227), observer and filter (228)).
# Twin: quad-4.4.5-lqr.yaml. Runner: uvpilot/experiments/quad_lpv_scenario.py (uvpilot
# thesis-report --section 4.4.5).
# The take-off climbs at 0.2 m/s to 1 m, the runner's reference min(1, 0.2 t), then hovers
# at (0, 0, 1); noise 1e-4 on every measured state (the controller reads the pose only).
# Differences from the runner: the controller sees the NavState (float32 on the wire);
# the world has a ground: the loaded vehicle, motors at the unloaded trim, stays on it
# until the thrust lifts it (the runner's sim has none and lets it sink below z = 0 at
# the start); the controller's PWM rate limit starts from its own trim (the pipeline's
# first engagement; the runner starts it at the sim's nominal hover PWM); the hover ends
# after loiter_s 25 s inside the 0.5 m radius (about 30 s from the start: 5 s of climb,
# 25 s of hover), the runner's 30 s.
vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 0.5
takeoff: {altitude_m: 1}
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.2}
# delta known, as 4.4.5 assumes
control: {law: quad-lpv, lpv: {mass_kg: 1.6, effectiveness: 0.8}}
waypoints:
  - {north_m: 0, east_m: 0, up_m: 1, loiter_s: 25}
sim:
  start: {north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}
  duration_s: 45
  seed: 0
  dt_s: 0.01
  # the runner's BatteryDrain(11.7, 11.7): 80 % from t = 0
  battery: {start_v: 11.7, end_v: 11.7}
  payload: [{t_s: 0, mass_kg: 1.6}]          # 1.4 kg + the 0.2 kg payload from t = 0
  noise: {variance: 0.0001, sample_s: 0.01, seed: 0}
