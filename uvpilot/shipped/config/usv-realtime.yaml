# uvpilot daemon against the built-in SITL USV (the vessel of thesis 3.1.4) in real time, as a boat
# on the water runs: the GNC loop keeps its own 50 Hz clock and the SITL steps on its own
# (usv-sitl is the lockstep twin, for fast repeatable runs). Start the SITL with
#   uvpilot sitl --vehicle usv --mission-sim lake-survey --connect udpout:127.0.0.1:14550
# Ground stations connect to udp 14560.
vehicle: usv
vessel: thesis-3.1
system_id: 1                 # the id the daemon uses as the vehicle towards ground stations
component_id: 1
autopilot: {url: "udpin:127.0.0.1:14550", heartbeat_timeout_s: 3}
gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}
# Links bind 127.0.0.1; write another address (e.g. udpin:0.0.0.0:14560) only to reach other machines.
# MAVLink 2 signing on a link: a 32-byte key file next to this one, chmod 600 (docs/mavlink.md, Signing):
# gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5, signing_key_file: gcs.key}
loop: {rate_hz: 50, lockstep: false}
speed_mps: 1.5               # cruise speed when a mission has no DO_CHANGE_SPEED
path: straight               # survey legs; missions uploaded over MAVLink carry no path kind
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
  alos: {k_o: 100, kappa: 2.1, beta_max_deg: 20, beta_min_deg: -20}
  ilos: {sigma: 0.2}
control:
  heading: {omega_n_rad_s: 1.0, zeta: 0.9, integral_time_s: .inf, yaw_rate_filter_s: 0.5, max_yaw_rate_deg_s: 45}
  speed: {bandwidth_rad_s: 1.0, integral_time_s: 3}
log: {dir: usv-realtime/logs}     # under $XDG_STATE_HOME/uvpilot (~/.local/state/uvpilot)
state: {dir: usv-realtime/state}   # one vehicle's own: never shared with another config
# failsafes (docs/mavlink.md "Failsafes"); these are the defaults written out
failsafe:
  gcs_timeout_s: 5             # ArduCopter's FS_GCS_TIMEOUT default
  nav_stale_s: 0.5
  clear_after_s: 2             # a cause must be gone this long before it clears
  battery_low_fraction: 0.2
  battery_clear_fraction: 0.25
  actions:
    gcs_lost: continue         # warn only (Rover's FS_GCS_ENABLE = 0); "return" to come home
    autopilot_lost: stop-thrust
    nav_stale: stop-thrust
    geofence: hold
    battery_low: return
    actuator_fault: hold
  fence:
    margin_m: 2
    clear_m: 1
    zones: []                  # e.g. - {type: inclusion, frame: global, polygon: [[lat, lon], ...]}
