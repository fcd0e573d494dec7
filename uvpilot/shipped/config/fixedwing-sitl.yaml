# uvpilot daemon against the built-in SITL fixed-wing UAV (thesis chapter 5), in lockstep.
# Start the SITL with: uvpilot sitl --vehicle fixedwing --airframe thesis-5.3 --lockstep
#   --mission-sim missions/fixedwing-square.yaml --connect udpout:127.0.0.1:14550
# Ground stations connect to udp 14560.
vehicle: fixedwing
airframe: thesis-5.3
system_id: 1
component_id: 1
autopilot: {url: "udpin:127.0.0.1:14550", heartbeat_timeout_s: 3}
gcs: {url: "udpin:127.0.0.1:14560", heartbeat_timeout_s: 5}
loop: {rate_hz: 50, lockstep: true}   # the SITL's step: sim.dt_s 0.02
speed_mps: 139               # airspeed when a mission has no DO_CHANGE_SPEED
guidance:
  law: los
  lookahead: 3000
  switching: {kind: circle, acceptance_radius_m: 600}
control: {law: fw-lqr}
log: {dir: fixedwing-sitl/logs}       # under $XDG_STATE_HOME/uvpilot (~/.local/state/uvpilot)
state: {dir: fixedwing-sitl/state}   # one vehicle's own: never shared with another config
