# uvpilot as the service of a companion board (Raspberry Pi, Jetson, ...) wired to the flight controller:
# deploy/uvpilot.service runs `uvpilot run --config /etc/uvpilot/companion-board.yaml` (README "Deploying
# on a companion board"). Check it first: uvpilot run --config companion-board.yaml --check-config
#
# Flight controller: ArduPilot Rover (a boat frame) on its TELEM2 port, SERIAL2_PROTOCOL 2 (MAVLink 2),
# SERIAL2_BAUD 921 (921600 baud), wired to the board's UART (/dev/ttyAMA0 on a Raspberry Pi with the
# serial console off; a USB adapter is /dev/ttyUSB0). SYSID_MYGCS (MAV_GCS_SYSID on master) = system_id.
vehicle: usv
vessel: thesis-3.1              # a shipped vessel, or the path of your boat's vessel file
system_id: 1
component_id: 1
autopilot:
  url: "/dev/ttyAMA0,921600"    # serial: device,baud
  heartbeat_timeout_s: 3
  kind: ardupilot-rover
  mode_timeout_s: 60            # GUIDED is refused until the EKF has a position: keep asking this long
# ground stations: the daemon sends its telemetry to the ground station's address over the radio or WiFi
# (QGroundControl and Mission Planner listen on UDP 14550); put your ground station's address here
gcs: {url: "udpout:192.168.1.10:14550", heartbeat_timeout_s: 5}
loop: {rate_hz: 20}             # real time: one setpoint per period, far inside Rover's guided timeout
speed_mps: 1.5
path: straight
guidance:
  law: alos
  lookahead: {min_m: 2, max_m: 6, k_e1: 4, k_e2: 1}
  switching: along_track
# the unit's LogsDirectory; each tlog / CSV / text log rotated past 50 MB, 4 parts kept (about 1 GB a run)
log: {dir: /var/log/uvpilot, max_bytes: 50000000, keep: 4}
# relative: under $XDG_STATE_HOME/uvpilot, the unit's StateDirectory /var/lib/uvpilot
state: {dir: companion-board/state}
