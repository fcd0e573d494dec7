"""The built-in SITL as a MAVLink 2 peer: a simulated autopilot on a socket.

It serves any vehicle kind's plant the same way. It streams the telemetry an autopilot
streams (HEARTBEAT, SYS_STATUS, ATTITUDE, LOCAL_POSITION_NED, GLOBAL_POSITION_INT,
GPS_GLOBAL_ORIGIN, HOME_POSITION, SERVO_OUTPUT_RAW), obeys COMMAND_LONG (arm/disarm,
MAV_CMD_INJECT_FAILURE, MAV_CMD_REQUEST_MESSAGE, MAV_CMD_SET_MESSAGE_INTERVAL for the
streams) with COMMAND_ACK, and takes actuator demands in SET_ACTUATOR_CONTROL_TARGET
group 0. What differs by vehicle the plant says itself: its MAV_TYPE (with
MAV_AUTOPILOT_GENERIC), how it reads the demand's controls, its servo outputs, the
failures it can be given and what it gets without a demand.

- A boat (:class:`uvpilot.vehicles.usv.plant.SimulatedUsv`, MAV_TYPE_SURFACE_BOAT): controls[2]
  steering, controls[3] throttle; SERVO_OUTPUT_RAW 1 steering, 3 throttle; neutral
  actuators without a demand.
- A quadrotor (:class:`uvpilot.vehicles.quadrotor.plant.SimulatedQuadrotor`, MAV_TYPE_QUADROTOR):
  controls[0..3] the front, rear, left, right motor, each its PWM normalised to [0, 1]
  over [pwm_min, pwm_max]; SERVO_OUTPUT_RAW 1-4 those four (1000 + 1000 x normalised
  PWM, us); MAV_CMD_INJECT_FAILURE per motor; a crash reported once by STATUSTEXT
  (CRITICAL) with MAV_STATE_EMERGENCY in every later HEARTBEAT. Without a demand
  (disarmed or stale) one on the ground stays there and one in the air has its motors
  at pwm_min.
- A fixed-wing (:class:`uvpilot.vehicles.fixedwing.plant.SimulatedFixedWing`, MAV_TYPE_FIXED_WING):
  controls[0..3] aileron, elevator, rudder, throttle in [-1, 1] of +-25 deg; SERVO_OUTPUT_RAW
  1 aileron, 2 elevator, 3 throttle, 4 rudder (ArduPlane's); surfaces at trim without a
  demand; a departure from its linear model's envelope is reported as a crash.

The clocks (lockstep, or real time with a speedup) are the world's loop
(:mod:`uvpilot.sitl.world_peer`), which steps one vehicle or many. In lockstep a demand
counts for the present frame only when stamped with its time (time_usec ==
time_boot_ms * 1000) while armed; in real time the latest demand is held and one older
than 1 s wall is dropped to the idle command.

The battery is a linear drain: SYS_STATUS battery_remaining falls from 100 % to 0 % over
``battery_endurance_s`` of simulated armed time (a constant load; nothing else of the
vehicle depends on it).

This module is synchronous (plain pymavlink): asyncio lives in service/ and mavlink/.
"""

from __future__ import annotations

import math
import time
from struct import error as struct_error
from dataclasses import dataclass, field
from typing import Any, Callable

from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink import telemetry
from uvpilot.mission import Home
from uvpilot.models.signals import NavState
from uvpilot.sitl.trace import Trace

__all__ = ["SitlPeer", "SitlStats"]



@dataclass
class SitlStats:
    steps: int = 0
    rx_packets: int = 0
    rx_bad: int = 0
    demands: int = 0
    stale_demands: int = 0
    commands: dict[int, int] = field(default_factory=dict)


class SitlPeer:
    """Serve ``vehicle`` on ``conn`` (a pymavlink mavfile) until ``should_stop()`` is true."""

    def __init__(
        self,
        conn: Any,
        vehicle: Any,
        home: Home,
        *,
        lockstep: bool,
        record: Trace | None = None,
        clock: Callable[[], float] = time.monotonic,
        battery_endurance_s: float = 7200.0,
    ) -> None:
        if not battery_endurance_s > 0:
            raise ValueError("battery_endurance_s must be > 0")
        self.conn = conn
        self.mav = conn.mav
        self.vehicle = vehicle
        self.home = home
        self.lockstep = lockstep
        self.record = record
        self.clock = clock
        self.armed = False
        self.battery_endurance_s = battery_endurance_s
        self.armed_s = 0.0  # simulated time spent armed: what drains the battery
        self._crash_reported = False
        self.demand: Any = self.idle()
        self.demand_wall_s = -math.inf
        self.stats = SitlStats()
        self.heard = False  # a valid message has come on the link: its companion knows where we are
        self.sysid = conn.mav.srcSystem
        self.compid = conn.mav.srcComponent
        # stream periods in simulated seconds (MAV_CMD_SET_MESSAGE_INTERVAL changes them)
        self.intervals_s: dict[int, float] = {
            mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.1,
            mavlink2.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 0.1,
            mavlink2.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
        }
        self._last_sent_sim: dict[int, float] = {}

    def idle(self) -> Any:
        """No demand: what the vehicle's actuators get without one (a boat's neutral; a quadrotor's None)."""
        return self.vehicle.idle_command()

    # ----------------------------------------------------------------- sending
    def _send(self, msg: Any) -> None:
        self.mav.send(msg)

    def send_heartbeat(self) -> None:
        base = mavlink2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        if self.armed:
            base |= mavlink2.MAV_MODE_FLAG_SAFETY_ARMED
        state = mavlink2.MAV_STATE_ACTIVE if self.armed else mavlink2.MAV_STATE_STANDBY
        if self.vehicle.crashed():
            state = mavlink2.MAV_STATE_EMERGENCY
        self._send(mavlink2.MAVLink_heartbeat_message(self.vehicle.mav_type, mavlink2.MAV_AUTOPILOT_GENERIC, base, 0,
                                                      state, 3))

    def send_origin(self) -> None:
        lat, lon = int(round(self.home.lat_deg * 1e7)), int(round(self.home.lon_deg * 1e7))
        alt_mm = int(round(self.home.alt_m * 1000))
        t_us = int(round(self.vehicle.t_s * 1e6))
        self._send(mavlink2.MAVLink_gps_global_origin_message(lat, lon, alt_mm, t_us))
        self._send(mavlink2.MAVLink_home_position_message(
            lat, lon, alt_mm, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, t_us))

    def send_frame(self) -> None:
        """The navigation frame of the present step, plus the slower streams that are due."""
        nav = self.vehicle.nav()
        self._send(telemetry.local_position_ned(nav))
        self._send(telemetry.attitude(nav))
        for msg_id, period in self.intervals_s.items():
            if period <= 0:
                continue
            last = self._last_sent_sim.get(msg_id)
            if last is None or nav.t_s - last >= period - 1e-9 or nav.t_s < last:
                self._last_sent_sim[msg_id] = nav.t_s
                self._send_stream(msg_id, nav)

    def _send_stream(self, msg_id: int, nav: NavState) -> None:
        v = self.vehicle
        t_ms = telemetry.time_boot_ms(nav.t_s)
        if msg_id == mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            self._send(telemetry.global_position_int(nav, self.home.lat_deg, self.home.lon_deg, self.home.alt_m))
        elif msg_id == mavlink2.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW:
            self._send(mavlink2.MAVLink_servo_output_raw_message((t_ms * 1000) & 0xFFFFFFFF, 0, *v.servo_output_us()))
        elif msg_id == mavlink2.MAVLINK_MSG_ID_SYS_STATUS:
            sensors = (mavlink2.MAV_SYS_STATUS_SENSOR_3D_GYRO | mavlink2.MAV_SYS_STATUS_SENSOR_3D_MAG
                       | mavlink2.MAV_SYS_STATUS_SENSOR_GPS | mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS)
            health = sensors
            if v.fault_active():
                health &= ~mavlink2.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
            self._send(mavlink2.MAVLink_sys_status_message(
                sensors, sensors, health, 0, 12600, -1, self.battery_remaining_pct(), 0, 0, 0, 0, 0, 0))

    def battery_remaining_pct(self) -> int:
        """SYS_STATUS battery_remaining: 100 % when full, linear in armed time to 0 %."""
        return int(round(100.0 * max(0.0, 1.0 - self.armed_s / self.battery_endurance_s)))

    def _ack(self, command: int, result: int, src_sys: int, src_comp: int) -> None:
        self._send(mavlink2.MAVLink_command_ack_message(command, result, 0, 0, src_sys, src_comp))

    # --------------------------------------------------------------- receiving
    def _for_us(self, msg: Any) -> bool:
        ts = getattr(msg, "target_system", 0)
        tc = getattr(msg, "target_component", 0)
        return ts in (0, self.sysid) and tc in (0, self.compid)

    def handle(self, msg: Any) -> bool:
        """Process one message; True when it was the demand that lets lockstep advance."""
        mtype = msg.get_type()
        if mtype == "BAD_DATA":
            self.stats.rx_bad += 1
            return False
        self.stats.rx_packets += 1
        self.heard = True
        if mtype == "SET_ACTUATOR_CONTROL_TARGET":
            if not self._for_us(msg) or msg.group_mlx != 0:
                return False
            c = self.vehicle.command_from_controls(msg.controls)
            self.stats.demands += 1
            if self.lockstep:
                if msg.time_usec != int(round(self.vehicle.t_s * 1e6)):
                    self.stats.stale_demands += 1
                    return False
                self.demand = c
                return self.armed
            self.demand = c
            self.demand_wall_s = self.clock()
            return False
        if mtype == "COMMAND_LONG" and self._for_us(msg):
            self._command(msg)
        return False

    def _command(self, msg: Any) -> None:
        cmd = msg.command
        self.stats.commands[cmd] = self.stats.commands.get(cmd, 0) + 1
        params = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        ok, denied = mavlink2.MAV_RESULT_ACCEPTED, mavlink2.MAV_RESULT_DENIED
        if cmd == mavlink2.MAV_CMD_COMPONENT_ARM_DISARM:
            if params[0] not in (0.0, 1.0):
                self._ack(cmd, denied, *src)
                return
            self.armed = params[0] == 1.0
            if not self.armed:
                self.demand = self.idle()
            self._ack(cmd, ok, *src)
            self.send_heartbeat()
        elif cmd == mavlink2.MAV_CMD_INJECT_FAILURE:
            try:
                self.vehicle.inject_failure(params)
            except LookupError:
                self._ack(cmd, mavlink2.MAV_RESULT_UNSUPPORTED, *src)
                return
            except ValueError:
                self._ack(cmd, denied, *src)
                return
            self._ack(cmd, ok, *src)
        elif cmd == mavlink2.MAV_CMD_REQUEST_MESSAGE:
            wanted = int(params[0]) if math.isfinite(params[0]) else -1
            if wanted in (mavlink2.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN, mavlink2.MAVLINK_MSG_ID_HOME_POSITION):
                self._ack(cmd, ok, *src)
                self.send_origin()
            elif wanted in self.intervals_s:
                self._ack(cmd, ok, *src)
                self._send_stream(wanted, self.vehicle.nav())
            else:
                self._ack(cmd, mavlink2.MAV_RESULT_UNSUPPORTED, *src)
        elif cmd == mavlink2.MAV_CMD_SET_MESSAGE_INTERVAL:
            wanted = int(params[0]) if math.isfinite(params[0]) else -1
            interval_us = params[1]
            if wanted not in self.intervals_s or not math.isfinite(interval_us):
                self._ack(cmd, mavlink2.MAV_RESULT_UNSUPPORTED, *src)
                return
            self.intervals_s[wanted] = -1.0 if interval_us < 0 else interval_us / 1e6
            self._ack(cmd, ok, *src)
        else:
            self._ack(cmd, mavlink2.MAV_RESULT_UNSUPPORTED, *src)

    # -------------------------------------------------------------------- loop
    def start(self) -> None:
        """Before the loop: the first truth row (with the idle command) and the first frame."""
        if self.record is not None and len(self.record) == 0:
            self._record_row(self.idle())
        self.send_frame()

    def advance(self, cmd: Any) -> None:
        """One period of the vehicle under ``cmd`` (the world's loop calls this; see world_peer)."""
        if self.armed:
            self.armed_s += self.vehicle.dt_s
        self.vehicle.step(cmd)
        self.stats.steps += 1
        if self.record is not None:
            self._record_row(cmd)
        if self.vehicle.crashed() and not self._crash_reported:
            self._crash_reported = True
            self._send(mavlink2.MAVLink_statustext_message(
                mavlink2.MAV_SEVERITY_CRITICAL, f"sitl: crashed at t = {self.vehicle.crash_t_s:.2f} s".encode()))
            self.send_heartbeat()

    def _record_row(self, cmd: Any) -> None:
        assert self.record is not None
        self.record.append(self.vehicle.record_row(cmd))

    def recv(self, timeout_s: float) -> Any | None:
        """The next message, waiting up to ``timeout_s``; with 0, what has come only (never a wait)."""
        try:
            if timeout_s <= 0.0:
                # not recv_match(timeout=0): it returns None unread whenever time.time() moved between its
                # two reads of the clock, so a waiting datagram was left (and select() saw it ready) until
                # two reads happened to agree: the world loop span on a core (most under load)
                return self.conn.recv_match(blocking=False)
            return self.conn.recv_match(blocking=True, timeout=timeout_s)
        except (OSError, ValueError, IndexError, KeyError, TypeError, struct_error):
            # pymavlink may raise on a malformed packet; count it and carry on
            self.stats.rx_bad += 1
            return None
