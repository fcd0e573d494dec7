# BROKEN ON PURPOSE: the speed override of the second waypoint is negative (line 9).
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
waypoints:
  - [40, 24]
  - north_m: 30
    speed_mps: -1.0
    east_m: 90
