# Ours, beside thesis 3.1.4.1 scenario 1: the same geometry, current and gains with every waypoint 4 times
# farther from the start, on straight legs. With K_o = 100 and kappa = 2.1 the sideslip estimate of
# (29)-(30) converges with a time constant of about 21 s, while the thesis route's legs last 35-47 s;
# legs of 2-3 minutes reach the steady state in which ALOS should remove LOS's offset Delta tan(beta).
# Runner: uvpilot/experiments/alos_scenario.py (uvpilot thesis-report --section 3.1.4).
runner: alos_scenario
model: physical            # the USV kind's SITL plant, the mission's Table 3.1 vessel
label: "scenario 1, route x4 on straight legs (ours)"
controllers: [los, alos]
mission: thesis/alos-scenario1
params:
  route_scale: 4.0         # ours: waypoints and duration x4 (legs > 5 time constants)
  straight_legs: true      # ours: straight legs, so the steady offset is LOS's Delta tan(beta)
  steady_fraction: 0.4     # ours: the last 40 % of each leg is taken as steady
thesis:
  steady_xtrack_rms_m: "cross-track error eliminated by ALOS (Fig. 3.6, no number)"
  steady_sideslip_error_deg: "sideslip well estimated (Fig. 3.8, no number)"
claims:                    # 3.1.4.2 (Fig. 3.6), read on the steady part of each leg
  steady_xtrack_rms_m: {los: {higher_than: alos}, alos: {lower_than: los}}
