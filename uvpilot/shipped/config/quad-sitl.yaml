# uvpilot daemon against the built-in SITL quadrotor (the UQH of thesis 4.1), in lockstep.
# Start the SITL with: uvpilot sitl --vehicle quadrotor --airframe thesis-4.1 --lockstep
#   --mission-sim missions/quad-example.yaml --connect udpout:127.0.0.1:14550
# Ground stations connect to udp 14560.
vehicle: quadrotor
airframe: thesis-4.1
system_id: 1
component_id: 1
autopilot: {url: "udpin:127.0.0.1:14550", heartbeat_timeout_s: 3}
gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}
loop: {rate_hz: 100, lockstep: true}   # the SITL's step: sim.dt_s 0.01
speed_mps: 0.8               # leg speed when a mission has no DO_CHANGE_SPEED
guidance: {lookahead_m: 2, acceptance_radius_m: 0.5, vertical_speed_mps: 0.5, max_speed_mps: 3}
control: {law: quad-baseline}
log: {dir: quad-sitl/logs}       # under $XDG_STATE_HOME/uvpilot (~/.local/state/uvpilot)
state: {dir: quad-sitl/state}   # one vehicle's own: never shared with another config
