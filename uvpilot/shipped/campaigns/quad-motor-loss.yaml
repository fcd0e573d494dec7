# One motor's loss of effectiveness of 0-40 % (l_f of (11)) at random onsets of 10-50 s on the
# hover of thesis 4.2.3 (Table 4.1 quadrotor, 1 m set-point held 70 s, 80 s flown), flown with the adaptive FTTC of
# 4.2 (quad-aftc, (139)-(152)) against the normal controller (quad-normal, (121)). Each motor
# and size is drawn at 3 onsets: 4 motors x 5 sizes x 3 samples x 2 laws = 120 cases.
# Quick look at the front motor alone (its first 30 cases): uvpilot campaign quad-motor-loss --cases 30
mission: thesis/quad-4.2-scenario1a
duration_s: 80
laws: [quad-aftc, quad-normal]
faults:
  - kind: loe
    motor: [front, rear, left, right]
    value: {from: 0.0, to: 0.4, count: 5}
    start_s: {min: 10, max: 50}
sample: {count: 3, seed: 42}
