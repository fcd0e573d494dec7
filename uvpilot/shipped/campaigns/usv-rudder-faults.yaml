# Rudder faults on the ALOS route of thesis 3.1.4, flown with the adaptive fault-tolerant
# heading law of 4.3 (adaptive-ftc) against the normal LOS heading law (los-heading):
# a loss of effectiveness of 0-90 % (l_f of (11)) and a rudder stuck at -20..20 deg
# (stuck at -0.349, -0.175, 0, 0.175, 0.349 rad), each from onsets of 20-200 s, in currents
# of 0-0.5 m/s towards 30 deg (ours). 4 x 4 + 5 x 4 = 36 faults x 3 currents x 2 laws = 216 cases.
# Quick look at the loss grid alone (its first 96 cases): uvpilot campaign usv-rudder-faults --cases 96
mission: campaigns/usv-rudder     # uvpilot/shipped/missions/campaigns/usv-rudder.yaml
duration_s: 400
laws: [adaptive-ftc, los-heading]
faults:
  - kind: loe
    actuator: rudder
    value: {from: 0.0, to: 0.9, count: 4}
    start_s: {from: 20, to: 200, count: 4}
  - kind: stuck
    actuator: rudder
    value: {from: -0.3490658503988659, to: 0.3490658503988659, count: 5}   # -20 .. 20 deg, rad
    start_s: {from: 20, to: 200, count: 4}
current:
  speed_mps: [0.0, 0.25, 0.5]
  direction_deg: 30
