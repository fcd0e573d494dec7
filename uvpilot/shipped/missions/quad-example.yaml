# A quadrotor (the UQH of thesis 4.1, airframe thesis-4.1) flies a 10 m square
# at 2 m: take-off to 2 m where it stands, the four corners, a 3 s hover at the second
# corner, then it lands where it took off. Fly it with `uvpilot sim missions/quad-example.yaml`.
vehicle: quadrotor
airframe: thesis-4.1
frame: local
speed_mps: 0.8
takeoff: {altitude_m: 2}
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5}
control: {law: quad-baseline}
waypoints:
  - [10, 0, 2]
  - {north_m: 10, east_m: 10, up_m: 2, loiter_s: 3}
  - [0, 10, 2]
  - [0, 0, 2]
land: true
sim:
  start: {north_m: 0, east_m: 0, up_m: 0, heading_deg: 0}
  duration_s: 150
  seed: 0
  dt_s: 0.01
