# Thesis 5.3.1-5.3.2, scenario 1: the formation of three fixed-wing UAVs meets the moving obstacle (274),
# which threatens Follower-1. The fleet (missions/thesis/formation-s1.yaml) scales the thesis's lengths and
# speeds by 13.9 (139 m/s trim for its 10 m/s); distances are reported in the thesis's metres.
# Runner: uvpilot/experiments/formation_scenario.py (uvpilot thesis-report --section 5.3).
runner: formation_scenario
model: physical            # the fixed-wing kind's SITL plants (vehicles/fixedwing/plant.py), airframe thesis-5.3
label: "scenario 1: moving obstacle (274) toward Follower-1"
controllers: [fw-mrac, fw-mrac-classic, fw-lqr]
mission: thesis/formation-s1
params:
  scale: 13.9              # ours: 139 m/s / 10 m/s (docs/thesis-deviations.md)
  focus: f1                # 5.3.1: "this obstacle may collide with the Follower-1 UAV"
  window_s: 30.0           # ours: the encounter's errors are read within 30 s of the closest approach
thesis:
  controlled: "yes"
  closest_approach_s: "about 100 s (5.3.2: the avoidance occurs at the 100th second)"
  obstacle_clearance_m: "avoided (Fig. 5.5)"
  max_forward_error_m: 2.0      # 5.3.2: "around 2 m and 25 m maximum tracking errors"
  max_lateral_error_m: 25.0
  final_error_m: "the formation is kept (Fig. 5.6)"
  uav_separation_m: "no collision (Fig. 5.5)"
  peak_surface_deg: "within +-25 deg (Fig. 5.8)"
claims:
  controlled: {equals: "yes"}
