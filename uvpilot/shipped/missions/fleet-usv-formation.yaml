# Three USVs in a leader-follower formation (the outer loop of thesis chapter 5 on boats):
# alpha flies a smooth route whose legs turn 45 deg at a time, in a 0.2 m/s current; bravo
# and charlie keep 15 m behind it and 12 m to its left and right, on speed and heading
# references from the PI formation law (240') with the impedance avoidance (242)-(245)
# against each other and a buoy 6.5 m from charlie's track. They start in their places.
# The avoidance acts inside 10 m (d_max, Table 5.2's 100 m scaled to boats) and the places
# are at least 5 m (d_min) apart; a separation under 3 m fails the run. The control-point
# law asks for reverse speed once a follower's heading is more than 90 deg from its
# leader's, which a boat cannot give: a leader's corner of 90 deg throws the outside
# follower out of formation, hence the 45 deg legs.
name: three boats in formation
collision_distance_m: 3.0
vehicles:
  - name: alpha
    system_id: 1
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      path: hermite
      guidance: {law: alos, lookahead: {min_m: 4, max_m: 10, k_e1: 4, k_e2: 1}, switching: along_track}
      waypoints:                        # [north_m, east_m]: legs that turn 45 deg at a time
        - [150, 0]
        - [250, 100]
        - [250, 250]
        - [150, 350]
      sim:
        start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 600
        seed: 1
  - name: bravo
    system_id: 2
    mission:                            # its waypoints are not flown while it keeps its place
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[-15, -12]]
      sim:
        start: {north_m: -15, east_m: -12, heading_deg: 0, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 600
        seed: 2
  - name: charlie
    system_id: 3
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[-15, 12]]
      sim:
        start: {north_m: -15, east_m: 12, heading_deg: 0, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 600
        seed: 3
formation:
  kind: leader_follower
  leader: alpha
  members:
    - {name: bravo, forward_m: -15, right_m: -12}
    - {name: charlie, forward_m: -15, right_m: 12}
  avoidance: {alpha: 2, d_max_m: 10, d_min_m: 5, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}
  neighbour_timeout_s: 2
  hold_s: 10
  lost_action: loiter
obstacles:
  - {name: buoy, north_m: 100, east_m: 14, radius_m: 1.5}   # 6.5 m from charlie's track: inside d_max
