# Thesis 5.3.1, scenario 3: Gaussian noise on every UAV's measured airspeed and bank (variance 1e-4
# sampled at 0.01 s, amplitudes 5 m/s and 5 deg: standard deviations 5 x 0.01 = 0.05 m/s, x13.9 for our
# speeds = 0.695 m/s, and 0.05 deg) and Follower-1's aileron stuck at -10 deg at the 60th second (the
# thesis does not name the UAV), here with the fixed LQR gain (fw-lqr); formation-s3.yaml flies the
# proposed law. Lengths and speeds x13.9 (see formation-s1.yaml).
#   uvpilot sim missions/thesis/formation-s3-lqr.yaml
name: thesis 5.3.1 scenario 3 (noise, f1 aileron stuck at -10 deg, LQR)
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
      control: {law: fw-lqr}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: 0, east_m: 0, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 1
        noise: {speed_std_mps: 0.695, bank_std_deg: 0.05, sample_s: 0.01}
  - name: f1
    system_id: 2
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      home: {lat_deg: 45.5, lon_deg: -73.6}
      speed_mps: 139
      altitude_m: 1000
      control: {law: fw-lqr}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: -1390, east_m: -1390, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 2
        faults: [{surface: aileron, kind: stuck, value_deg: -10, start_s: 60}]
        noise: {speed_std_mps: 0.695, bank_std_deg: 0.05, sample_s: 0.01}
  - name: f2
    system_id: 3
    mission:
      vehicle: fixedwing
      airframe: thesis-5.3
      home: {lat_deg: 45.5, lon_deg: -73.6}
      speed_mps: 139
      altitude_m: 1000
      control: {law: fw-lqr}
      waypoints: [[100000, 0]]          # not flown: the leader flies leader_motion, the followers their places
      sim:
        start: {north_m: -1390, east_m: 1390, heading_deg: 0}
        duration_s: 250
        dt_s: 0.02
        seed: 3
        noise: {speed_std_mps: 0.695, bank_std_deg: 0.05, sample_s: 0.01}
formation:
  kind: leader_follower
  leader: leader
  leader_motion: {speed_mps: 139, turn_rate_deg_s: 0.5}   # 5.3.1: v_L* = 10 m/s (x13.9), omega_L* = 0.5 deg/s
  members:                                                # 5.3.1: (d_f, d_l) = (-100, -100) and (-100, 100), x13.9
    - {name: f1, forward_m: -1390, right_m: -1390}
    - {name: f2, forward_m: -1390, right_m: 1390}
  avoidance: {alpha: 2, d_max_m: 1390, d_min_m: 695, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}   # Table 5.2, x13.9
