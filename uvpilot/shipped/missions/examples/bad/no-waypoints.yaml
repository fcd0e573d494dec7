# BROKEN ON PURPOSE: the waypoint list is empty (line 6); a mission needs at least one.
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
waypoints: []
