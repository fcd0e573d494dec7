# Three USVs survey one 60 m x 80 m patch together in a 0.2 m/s current: alpha runs the
# main lines (north-south), bravo the cross lines (east-west) over the same patch, and
# charlie a diagonal check line; their lanes cross. Each starts at its own point off the
# patch and returns to it; bravo starts 60 m east of the patch so that it crosses alpha's
# lines after alpha has passed (closest approach 7.5 m at 161 s; starting 40 m east, the
# two boats collide at 117 s). The boats share home (one local frame) and step
# together every 0.02 s. A separation under 3 m between two boats fails the run; the
# buoy in the middle of the patch and a work boat drifting east across its south end are
# the obstacles (a boat inside one fails the run too).
name: three boats on crossing survey lanes
collision_distance_m: 3.0
vehicles:
  - name: alpha
    system_id: 1
    mission:
      vehicle: usv
      vessel: thesis-3.1
      frame: local
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      path: straight
      guidance: {law: alos, lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}, switching: along_track}
      waypoints:                        # [north_m, east_m]
        - [20, 10]
        - [100, 10]
        - [100, 30]
        - [20, 30]
        - [20, 50]
        - [100, 50]
      return_to_launch: true
      sim:
        start: {north_m: 0, east_m: 10, heading_deg: 0, speed_mps: 0}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 500
        seed: 1
  - name: bravo
    system_id: 2
    mission:
      vehicle: usv
      vessel: thesis-3.1
      frame: local
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.5
      path: straight
      guidance: {law: alos, lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}, switching: along_track}
      waypoints:
        - [80, 70]
        - [80, -10]
        - [45, -10]
        - [45, 70]
      return_to_launch: true
      sim:
        start: {north_m: 80, east_m: 130, heading_deg: 270, speed_mps: 0}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 500
        seed: 2
  - name: charlie
    system_id: 3
    mission:
      vehicle: usv
      vessel: thesis-3.1
      frame: local
      home: {lat_deg: 31.3, lon_deg: 121.4}
      speed_mps: 1.2
      path: straight
      guidance: {law: alos, lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}, switching: along_track}
      waypoints:
        - [110, 70]
        - [10, -10]
      return_to_launch: true
      sim:
        start: {north_m: 120, east_m: 80, heading_deg: 225, speed_mps: 0}
        current: {speed_mps: 0.2, direction_deg: 45}
        duration_s: 500
        seed: 3
obstacles:
  - {name: buoy, north_m: 60, east_m: 40, radius_m: 1.5}
  - {name: work boat, north_m: 5, east_m: -60, radius_m: 4, velocity: {north_mps: 0, east_mps: 0.3}}
