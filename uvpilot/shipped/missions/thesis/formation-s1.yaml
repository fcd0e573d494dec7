# Thesis 5.3.1, scenario 1: three fixed-wing UAVs in formation and the moving obstacle (274), which
# threatens Follower-1. The thesis flies 10 m/s with 100 m spacings on a model trimmed at 139 m/s;
# this fleet scales every length and speed by 13.9 and keeps every time and angle (docs/thesis-
# deviations.md, "Formation of fixed-wing UAVs"): the leader flies 139 m/s turning at 0.5 deg/s,
# the followers keep 1390 m behind it and 1390 m to its left (f1) and right (f2), Table 5.2's
# d_max 100 m and d_min 50 m become 1390 m and 695 m, and (274) x = 2070 - 20 t, y = 368 - 5 t
# becomes north = 28773 - 278 t, east = 5115.2 - 69.5 t (a 10 m intruder).
#   uvpilot sim missions/thesis/formation-s1.yaml
#   uvpilot thesis-report --section 5.3
name: thesis 5.3.1 scenario 1 (moving obstacle)
collision_distance_m: 50                # a separation under 50 m (3.6 thesis m) fails the run
vehicles:
  - name: leader
    system_id: 1
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      home: {lat_deg: 45.5, lon_deg: -73.6}
      speed_mps: 139
      altitude_m: 1000
      control: {law: fw-mrac}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: 0, east_m: 0, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 1
  - name: f1
    system_id: 2
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      home: {lat_deg: 45.5, lon_deg: -73.6}
      speed_mps: 139
      altitude_m: 1000
      control: {law: fw-mrac}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: -1390, east_m: -1390, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 2
  - name: f2
    system_id: 3
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      home: {lat_deg: 45.5, lon_deg: -73.6}
      speed_mps: 139
      altitude_m: 1000
      control: {law: fw-mrac}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: -1390, east_m: 1390, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 3
obstacles:
  - {name: intruder, north_m: 28773, east_m: 5115.2, radius_m: 10, velocity: {north_mps: -278, east_mps: -69.5}}
formation:
  kind: leader_follower
  leader: leader
  leader_motion: {speed_mps: 139, turn_rate_deg_s: 0.5}   # 5.3.1: v_L* = 10 m/s (x13.9), omega_L* = 0.5 deg/s
  members:                                                # 5.3.1: (d_f, d_l) = (-100, -100) and (-100, 100), x13.9
    - {name: f1, forward_m: -1390, right_m: -1390}
    - {name: f2, forward_m: -1390, right_m: 1390}
  avoidance: {alpha: 2, d_max_m: 1390, d_min_m: 695, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}   # Table 5.2, x13.9
