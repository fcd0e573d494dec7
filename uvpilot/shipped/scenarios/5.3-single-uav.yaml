# Thesis 5.3 (end of 5.3.3), the single-UAV case: the rudder stuck at -10 deg at the 10th second,
# the direct adaptive FTC with mu-modification against the classic direct adaptive FTC of [194]
# (and the fixed LQR gain K_s0 both start from). The thesis's claim (Fig. 5.13): the aileron stays
# within its +-25 deg only with mu-modification.
# Runner: uvpilot/experiments/fixedwing_rudder_scenario.py (uvpilot thesis-report --section 5.3).
runner: fixedwing_rudder_scenario
model: physical            # the fixed-wing kind's SITL plant (vehicles/fixedwing/plant.py), airframe thesis-5.3
label: "single UAV: rudder stuck at -10 deg at 10 s"
controllers: [fw-mrac, fw-mrac-classic, fw-lqr]
mission: thesis/fixedwing-rudder-stuck   # a straight leg east at the 139 m/s trim, 300 m
params:
  stuck_deg: -10.0         # 5.3.3: the rudder is stuck at -10 deg
  start_s: 10.0            # 5.3.3: at the 10th second
