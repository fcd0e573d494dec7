# Thesis 3.1.4.1, scenario 1: adaptive LOS path following against the classical LOS under a constant current.
# Runner: uvpilot/experiments/alos_scenario.py (uvpilot thesis-report --section 3.1.4), which flies the
# mission in-process with each guidance law, as `uvpilot sim missions/thesis/alos-scenario1.yaml --guidance LAW`.
runner: alos_scenario
model: physical            # the USV kind's SITL plant, the mission's Table 3.1 vessel
label: "scenario 1: thesis route (Hermite)"
controllers: [los, ilos, alos]   # 3.1.4.1: the classical LOS and the proposed ALOS; ILOS is ours, for comparison
mission: thesis/alos-scenario1    # WP1-WP4 at 1.5 m/s, current 0.3 m/s towards 30 deg, K_o = 100, kappa = 2.1
params: {}
thesis:                    # 3.1.4 shows figures only (3.5-3.8); its claims in words
  xtrack_rms_m: "eliminated by ALOS against LOS (Fig. 3.6, no number)"
  xtrack_max_m: "eliminated by ALOS against LOS (Fig. 3.6, no number)"
  steady_sideslip_error_deg: "sideslip well estimated (Fig. 3.8, no number)"
claims:                    # 3.1.4.2: "the cross-track error is significantly eliminated by the proposed guidance law"
  xtrack_rms_m: {los: {higher_than: alos}, alos: {lower_than: los}}
  xtrack_max_m: {los: {higher_than: alos}, alos: {lower_than: los}}
