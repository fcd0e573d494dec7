# Lawn-mower survey of a 60 m x 48 m patch of lake: 5 north-south lanes 60 m long
# and 12 m apart, flown alternately north and south. The lanes were laid out in
# NED about home (north 20..80 m, east 10, 22, 34, 46, 58 m) and converted to
# WGS84 with uvpilot.geo.geodetic_from_ned, written to 7 decimals (the 1e-7 deg
# resolution of a MAVLink mission item, about 1 cm).
# A rudder loss of effectiveness of 40 % from 60 s to 200 s exercises the FDD/FTC.
vehicle: usv
vessel: thesis-3.1
frame: global
home: {lat_deg: 31.3, lon_deg: 121.4, alt_m: 0}
speed_mps: 1.5
path: straight
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
waypoints:                     # [lat_deg, lon_deg]
  - [31.3001804, 121.4001050]  # lane 1 south end: N 20 m, E 10 m
  - [31.3007215, 121.4001050]  # lane 1 north end: N 80 m, E 10 m
  - [31.3007215, 121.4002311]  # lane 2 north end: N 80 m, E 22 m
  - [31.3001804, 121.4002311]  # lane 2 south end: N 20 m, E 22 m
  - [31.3001804, 121.4003571]  # lane 3: N 20 m, E 34 m
  - [31.3007215, 121.4003571]  # lane 3: N 80 m, E 34 m
  - [31.3007215, 121.4004832]  # lane 4: N 80 m, E 46 m
  - [31.3001804, 121.4004832]  # lane 4: N 20 m, E 46 m
  - [31.3001804, 121.4006092]  # lane 5: N 20 m, E 58 m
  - [31.3007215, 121.4006092]  # lane 5: N 80 m, E 58 m
sim:
  start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 0}   # at home
  current: {speed_mps: 0.25, direction_deg: 60}
  duration_s: 600
  seed: 7
  faults:
    - {actuator: rudder, kind: loe, value: 0.4, start_s: 60, end_s: 200}
