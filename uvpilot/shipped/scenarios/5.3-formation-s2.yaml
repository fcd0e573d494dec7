# Thesis 5.3.1 and 5.3.3, scenario 2: Follower-2's aileron stuck at +20 deg at the 60th second. The fleet
# (missions/thesis/formation-s2.yaml) scales lengths and speeds by 13.9; distances in the thesis's metres.
# Runner: uvpilot/experiments/formation_scenario.py (uvpilot thesis-report --section 5.3).
runner: formation_scenario
model: physical
label: "scenario 2: Follower-2's aileron stuck at +20 deg at 60 s"
controllers: [fw-mrac, fw-mrac-classic, fw-lqr]
mission: thesis/formation-s2
params:
  scale: 13.9
  focus: f2                # 5.3.3: the faulty Follower-2
  window_s: 30.0           # ours: the errors are read within 30 s of the fault
  event_s: 60.0            # 5.3.1: the fault at the 60th second
thesis:
  controlled: {fw-mrac: "yes (Fig. 5.9)", fw-mrac-classic: "not flown in this case", fw-lqr: "not flown in this case"}
  final_error_m: {fw-mrac: "a rigid formation is finally maintained (5.3.3)"}
  uav_separation_m: {fw-mrac: "Follower-2 keeps a safe distance from Follower-1 (Fig. 5.10)"}
  peak_surface_deg: {fw-mrac: "within +-25 deg (Fig. 5.12)"}
claims:
  controlled: {fw-mrac: {equals: "yes"}}
