# A hundred USVs on a 10 x 10 grid, 80 m apart, each flying its own 40 m square from its
# corner at 1.5 m/s and coming back to its start: one mission, written once, flown by every
# boat from its own place (the grid: entry; see uvpilot/loading/fleet_grid.py). They are
# boat-001 ... boat-100, row by row from the south-west corner, and draw their noise from
# seeds 1 ... 100. Without system ids the world is flown in one process (uvpilot sim);
# add `system_ids_from: 1` to serve it over MAVLink. One trace row a second is kept.
name: a hundred boats on a grid
collision_distance_m: 3.0
trace_every_s: 1.0
vehicles:
  - grid:
      name: boat
      count: 100
      columns: 10
      spacing_m: 80
      mission:
        vehicle: usv
        vessel: thesis-3.1
        home: {lat_deg: 31.3, lon_deg: 121.4}
        speed_mps: 1.5
        waypoints: [[40, 0], [40, 40], [0, 40]]
        return_to_launch: true
        sim:
          start: {north_m: 0, east_m: 0, heading_deg: 0, speed_mps: 1.5}
          current: {speed_mps: 0.2, direction_deg: 45}
          duration_s: 200
          seed: 1
