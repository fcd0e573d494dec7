# Thesis 5.3.1, scenario 2: Follower-2's aileron stuck at +20 deg at the 60th second, in the formation of
# scenario 1 (lengths and speeds x13.9, see formation-s1.yaml) without the obstacle.
#   uvpilot sim missions/thesis/formation-s2.yaml
name: thesis 5.3.1 scenario 2 (f2 aileron stuck at +20 deg)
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
        faults: [{surface: aileron, kind: stuck, value_deg: 20, start_s: 60}]
formation:
  kind: leader_follower
  leader: leader
  leader_motion: {speed_mps: 139, turn_rate_deg_s: 0.5}   # 5.3.1: v_L* = 10 m/s (x13.9), omega_L* = 0.5 deg/s
  members:                                                # 5.3.1: (d_f, d_l) = (-100, -100) and (-100, 100), x13.9
    - {name: f1, forward_m: -1390, right_m: -1390}
    - {name: f2, forward_m: -1390, right_m: 1390}
  avoidance: {alpha: 2, d_max_m: 1390, d_min_m: 695, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}   # Table 5.2, x13.9
