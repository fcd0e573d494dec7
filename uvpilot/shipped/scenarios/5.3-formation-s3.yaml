# Thesis 5.3.1, scenario 3: noise on the measured airspeed and bank of every UAV (variance 1e-4 at 0.01 s,
# amplitudes 5 m/s and 5 deg) and an aileron stuck at -10 deg at the 60th second (Follower-1: the thesis
# does not say which UAV), the proposed law against the LQR with the same gains. The thesis shows no figure
# of this scenario; its claim is in 5.3.1. Fleet: missions/thesis/formation-s3.yaml (x13.9).
# Runner: uvpilot/experiments/formation_scenario.py (uvpilot thesis-report --section 5.3).
runner: formation_scenario
model: physical
label: "scenario 3: noise, Follower-1's aileron stuck at -10 deg at 60 s"
controllers: [fw-mrac, fw-lqr]
mission: thesis/formation-s3
params:
  scale: 13.9
  focus: f1
  window_s: 30.0           # ours: the errors are read within 30 s of the fault
  event_s: 60.0            # 5.3.1: the fault at the 60th second
thesis:
  controlled: {fw-mrac: "yes (5.3.1: the proposed law against LQR)", fw-lqr: "not stated (the comparison's loser)"}
claims:
  controlled: {fw-mrac: {equals: "yes"}}
