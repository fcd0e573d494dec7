# Four USVs in a leaderless consensus formation (beyond the thesis: its future work): no
# leader; every boat knows the formation's reference motion (1.5 m/s towards 030 deg) and
# hears only its two neighbours on a ring (alpha-bravo-charlie-delta-alpha), and steers so
# that all agree where the formation's origin is. A ring stays connected when any one boat
# is lost: delta's radio falls silent at 150 s, its neighbours drop it after 2 s, and the
# other three keep the diamond's remaining corners. delta holds its heading for 10 s and
# then stops (loiter: a boat holds by cutting thrust).
name: four boats in consensus
collision_distance_m: 3.0
vehicles:
  - name: alpha
    system_id: 1
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[0, 0]]               # not flown while in formation
      sim:
        start: {north_m: 0, east_m: 0, heading_deg: 30, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 90}
        duration_s: 400
        seed: 1
  - name: bravo
    system_id: 2
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[0, 0]]
      sim:
        start: {north_m: -30, east_m: 10, heading_deg: 30, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 90}
        duration_s: 400
        seed: 2
  - name: charlie
    system_id: 3
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[0, 0]]
      sim:
        start: {north_m: -30, east_m: -25, heading_deg: 30, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 90}
        duration_s: 400
        seed: 3
  - name: delta
    system_id: 4
    mission:
      vehicle: usv
      vessel: thesis-3.1
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      waypoints: [[0, 0]]
      sim:
        start: {north_m: -45, east_m: -5, heading_deg: 30, speed_mps: 1.5}
        current: {speed_mps: 0.2, direction_deg: 90}
        duration_s: 400
        seed: 4
formation:
  kind: consensus
  reference: {speed_mps: 1.5, heading_deg: 30, turn_rate_deg_s: 0}
  members:                              # a diamond, 20 m across, about the formation's origin
    - {name: alpha, forward_m: 10, right_m: 0}
    - {name: bravo, forward_m: 0, right_m: 10}
    - {name: charlie, forward_m: 0, right_m: -10}
    - {name: delta, forward_m: -10, right_m: 0}
  graph: [[alpha, bravo], [bravo, delta], [delta, charlie], [charlie, alpha]]
  avoidance: {alpha: 2, d_max_m: 10, d_min_m: 5, f_max: 2.5, k_i: 0.1, k_d: 0.2, k_e: 1}
  neighbour_timeout_s: 2
  hold_s: 10
  lost_action: loiter
losses:
  - {vehicle: delta, at_s: 150}
