# BROKEN ON PURPOSE: the current speed is .nan (not a number) on line 12.
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
waypoints:
  - [40, 24]
  - [30, 90]
sim:
  duration_s: 100
  current:
    speed_mps: .nan
    direction_deg: 30
