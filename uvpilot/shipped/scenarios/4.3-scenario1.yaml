# Thesis 4.3.3.1, scenario 1: a step rudder (yaw-moment) fault while the USV flies the ALOS mission of 3.1;
# the heading is held by the normal law (157) or by the adaptive FTC law (177).
# Runner: uvpilot/experiments/aftc_scenario.py (uvpilot thesis-report --section 4.3).
runner: aftc_scenario
model: physical            # the USV kind's SITL plant (vehicles/usv/plant.py), the mission's Table 3.1 vessel
label: "scenario 1: 0.2 N m step 20-100 s"
controllers: [normal, adaptive]   # 4.3.3.1: the normal and the proposed controllers
mission: thesis/alos-scenario1    # 3.1.4: Hermite path through WP1-WP4 at 1.5 m/s, current 0.3 m/s at 30 deg
params:
  fault:                   # f(t) = offset_nm + amplitude_nm sin(2 pi t / period_s), added to the steering's moment
    offset_nm: 0.2         # 4.3.3.1 (1): a step of 0.2 N m
    amplitude_nm: 0.0
    start_s: 20.0          # 4.3.3.1 (1): begins at the 20th second
    end_s: 100.0           # 4.3.3.1 (1): disappears at the 100th second
claims:                    # 4.3.3.2: "the USV can smoothly follow the path under ... the proposed adaptive FTC
                           # controller, while the transient oscillation is induced ... by the normal controller" (Fig. 4.35);
                           # "a better heading angle tracking performance and less and smoother lookahead variation" (Fig. 4.36)
  xtrack_max_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  xtrack_deviation_max_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  heading_deviation_max_deg: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  heading_error_rms_deg: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  lookahead_std_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
