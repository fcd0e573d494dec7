# BROKEN ON PURPOSE: guidance.alos has "k_0" (digit zero) where "k_o" is meant (line 10).
vehicle: usv
vessel: thesis-3.1
frame: local
speed_mps: 1.5
guidance:
  law: alos
  alos:
    kappa: 2.1
    k_0: 100
waypoints:
  - [40, 24]
  - [30, 90]
