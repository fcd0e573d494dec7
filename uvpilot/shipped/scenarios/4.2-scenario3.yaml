# Thesis 4.2.3.1, scenario 3 (an experiment in the thesis, flown here in simulation): the adaptive FTTC of 4.2 against the normal controller on the Table 4.1 quadrotor,
# which rises from rest at the origin in hover trim to the set-point and holds it.
# Runner: uvpilot/experiments/quad_aftc_scenario.py (uvpilot thesis-report --section 4.2).
runner: quad_aftc_scenario
model: physical            # QuadrotorSim, the quadrotor kind's plant, Table 4.1 airframe, PWM [0, 0.05], 0.05 /s (4.2.3)
label: "scenario 3 (simulated): 25 % loss in all motors at 30 s"
controllers: [normal, adaptive]   # 4.2.3: the normal control method and the proposed FTTC
params:
  losses: {front: 0.25, rear: 0.25, left: 0.25, right: 0.25}   # 4.2.3.1 (3): 25 % of overall power of all motors
  fault_start_s: 30.0      # ours: the experiment's fault time is not stated; scenario 1's
  duration_s: 70.0         # ours: the thesis states no duration
  dt_s: 0.01               # ours: the control period
  reference: {x_m: 0.0, y_m: 0.0, z_m: 1.0, yaw_deg: 0.0}   # ours: a 1 m climb, then a hold
thesis:                    # 4.2.3.4, Fig. 4.30 (the experiment)
  overshoot_pct: {normal: "83 (0.83 m height loss, experiment, Fig. 4.30)", adaptive: "33 (0.33 m height loss, experiment)"}
  settling_s: {normal: "not stated", adaptive: "not stated"}
  crashed: {normal: "no", adaptive: "no"}
  estimate: "not shown for the experiment"
  thrust: "enough (both return)"
claims:                    # 4.2.3.4 (the experiment): "0.33 m and 0.83 m of height losses ... under the proposed and
                           # normal controllers"; both return
  overshoot_pct: {normal: {higher_than: adaptive}, adaptive: {lower_than: normal}}
  crashed: {equals: "no"}
