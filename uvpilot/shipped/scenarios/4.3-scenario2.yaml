# Thesis 4.3.3.1, scenario 2: a time-varying rudder (yaw-moment) fault while the USV flies the ALOS mission
# of 3.1; the heading is held by the normal law (157) or by the adaptive FTC law (177).
# Runner: uvpilot/experiments/aftc_scenario.py (uvpilot thesis-report --section 4.3).
runner: aftc_scenario
model: physical            # the USV kind's SITL plant (vehicles/usv/plant.py), the mission's Table 3.1 vessel
label: "scenario 2: 0.1 + 0.2 sin(pi t/5) N m 20-180 s"
controllers: [normal, adaptive]   # 4.3.3.1: the normal and the proposed controllers
mission: thesis/alos-scenario1    # 3.1.4: Hermite path through WP1-WP4 at 1.5 m/s, current 0.3 m/s at 30 deg
params:
  fault:                   # f(t) = offset_nm + amplitude_nm sin(2 pi t / period_s), added to the steering's moment
    offset_nm: 0.1         # 4.3.3.1 (2): 0.1 + 0.2 sin(pi t / 5)
    amplitude_nm: 0.2
    period_s: 10.0         # sin(pi t / 5): 2 pi / period_s = pi / 5
    start_s: 20.0          # 4.3.3.1 (2): lasting from the 20th
    end_s: 180.0           #   to the 180th second
claims:                    # 4.3.3.3: the fault "makes the USV oscillates along the path" with the normal controller,
                           # the proposed follows it "in a gentle and steady manner" (Fig. 4.38), tracks the heading "without
                           # causing obvious oscillation" (Fig. 4.39) and "induces less and smoother lookahead distance variation"
  xtrack_max_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  xtrack_deviation_max_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  heading_deviation_max_deg: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  heading_error_rms_deg: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  lookahead_std_m: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
