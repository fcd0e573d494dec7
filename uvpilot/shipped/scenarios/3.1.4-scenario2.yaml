# Thesis 3.1.4.1, scenario 2: the time-varying lookahead (35), Delta in [2, 6] m, against a constant 4 m.
# Runner: uvpilot/experiments/alos_scenario.py (uvpilot thesis-report --section 3.1.4).
runner: alos_scenario
model: physical            # the USV kind's SITL plant, the mission's Table 3.1 vessel
label: "scenario 2: thesis route (Hermite)"
controllers: [alos, alos-constant-lookahead]   # 3.1.4.1: the proposed lookahead and the compared constant one
mission: thesis/alos-scenario2    # scenario 1's route and current with the lookahead law (35)
params:
  constant_lookahead_m: 4.0  # 3.1.4.1: "a constant lookahead distance (Delta = 4 m)"
thesis:                    # 3.1.4.3 shows figures only (3.9-3.11); its claims in words
  xtrack_rms_m: "smaller with the time-varying lookahead (Fig. 3.10, no number)"
  xtrack_max_m: "smaller with the time-varying lookahead, most at the corners (Fig. 3.10, no number)"
claims:                    # 3.1.4.3: "the time-varying lookahead distance method induces smaller cross-track error
                           # than the constant lookahead distance approach does, especially in each turning corner"
  xtrack_rms_m: {alos: {lower_than: alos-constant-lookahead}, alos-constant-lookahead: {higher_than: alos}}
  xtrack_max_m: {alos: {lower_than: alos-constant-lookahead}, alos-constant-lookahead: {higher_than: alos}}
