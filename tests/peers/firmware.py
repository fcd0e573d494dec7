"""The part every scripted firmware peer shares: link, clock, telemetry, commands, report.

A peer is one process: it sends HEARTBEAT (its autopilot, vehicle type and
custom mode), streams LOCAL_POSITION_NED + ATTITUDE (same time_boot_ms, at the
rate MAV_CMD_SET_MESSAGE_INTERVAL asks, 10 Hz before that), GLOBAL_POSITION_INT
and SYSTEM_TIME, answers arm / mode / interval / origin commands with
COMMAND_ACK, and moves a small kinematic vehicle toward what the firmware rules
in the subclass decide. On SIGTERM it writes a JSON report: counts per message
type, per setpoint type the type masks, frames and min / max / median interval,
the mode timeline, the mode commands with their results, and every violation of
a firmware rule it checks.

Triggers: ``--reboot-after S`` / ``--take-control-after S`` / ``--dropout-after S``
fire S seconds after the vehicle first enters the firmware's controlled mode (GUIDED,
MANUAL or OFFBOARD): a reboot is ``--reboot-silence`` seconds without any message, then
boot time restarts at 0, disarmed, in the initial mode, stream rates reset; a
take-over switches to ``other_mode`` as another ground station would; a dropout is
``--dropout-s`` seconds in which the radio carries nothing either way while the
firmware runs on (its boot time goes on, its last target is flown until its own
timeout).

A peer is a process (``run()``: real time, a UDP link), or, for runs in simulated
time, an object a test steps: ``FirmwarePeer(args, link=..., clock=...)`` with a
link whose ``mav`` packs what the peer sends, ``handle(msg)`` for each message in,
and ``step()`` after each advance of ``clock``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import statistics
import time
from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

_UNIX_AT_BOOT_S = 1.7e9  # SYSTEM_TIME's Unix time: a fixed start, so stepped runs repeat
ORIGIN_LAT_DEG = 47.0
ORIGIN_LON_DEG = 8.0
SETPOINT_TYPES = ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET", "RC_CHANNELS_OVERRIDE",
                  "SET_ACTUATOR_CONTROL_TARGET", "SET_POSITION_TARGET_GLOBAL_INT")


def wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


@dataclass
class Target:
    """What the vehicle is asked to do: any of speed + heading / yaw rate, NED velocity, a position."""

    speed_mps: float = 0.0
    heading_rad: float | None = None
    yaw_rate_rad_s: float | None = None
    velocity_ne: tuple[float, float] | None = None
    position_ne: tuple[float, float] | None = None


def yaw_target(m: Any) -> Target:
    """A Target with a LOCAL_NED setpoint's yaw (type_mask bit 1024 clear), else its yaw rate (bit 2048 clear)."""
    tgt = Target()
    if not m.type_mask & 1024:
        tgt.heading_rad = m.yaw
    elif not m.type_mask & 2048:
        tgt.yaw_rate_rad_s = m.yaw_rate
    return tgt


class Vehicle:
    """A boat-like kinematic vehicle: first-order surge speed, heading P law with a rate limit.

    ``holonomic`` (a multirotor) tracks a NED velocity directly and yaw separately.
    """

    def __init__(self, *, holonomic: bool = False, down_m: float = 0.0, max_speed_mps: float = 3.0) -> None:
        self.n = self.e = 0.0
        self.d = down_m
        self.psi = 0.0
        self.u = 0.0
        self.r = 0.0
        self.vn = self.ve = 0.0
        self.holonomic = holonomic
        self.max_speed = max_speed_mps

    def step(self, dt: float, tgt: Target | None) -> None:
        tgt = tgt or Target()
        psi_d, u_d, r_d = tgt.heading_rad, tgt.speed_mps, tgt.yaw_rate_rad_s
        vel = tgt.velocity_ne
        if tgt.position_ne is not None:
            dn, de = tgt.position_ne[0] - self.n, tgt.position_ne[1] - self.e
            dist = math.hypot(dn, de)
            u_d = min(2.0, 0.5 * dist)
            vel = (u_d * dn / dist, u_d * de / dist) if dist > 1e-6 else (0.0, 0.0)
            if psi_d is None and dist > 0.5:
                psi_d = math.atan2(de, dn)
        if vel is not None and not self.holonomic:
            u_d = math.hypot(*vel)
            if psi_d is None and u_d > 0.05:
                psi_d = math.atan2(vel[1], vel[0])
        if r_d is None:
            r_d = 0.0 if psi_d is None else max(-0.6, min(0.6, 1.0 * wrap(psi_d - self.psi)))
        self.r += (r_d - self.r) * min(1.0, dt / 0.3)
        self.psi = wrap(self.psi + self.r * dt)
        if self.holonomic:
            vn_d, ve_d = vel if vel is not None else (u_d * math.cos(self.psi), u_d * math.sin(self.psi))
            k = min(1.0, dt / 1.0)
            self.vn += (vn_d - self.vn) * k
            self.ve += (ve_d - self.ve) * k
        else:
            u_d = max(-self.max_speed, min(self.max_speed, u_d))
            self.u += (u_d - self.u) * min(1.0, dt / 1.0)
            self.vn, self.ve = self.u * math.cos(self.psi), self.u * math.sin(self.psi)
        self.n += self.vn * dt
        self.e += self.ve * dt


class FirmwarePeer:
    """Base class: subclasses set the identity, modes and the setpoint rules."""

    autopilot: int = mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    vehicle_type: int = mav.MAV_TYPE_SURFACE_BOAT
    mode_names: dict[int, str] = {}
    initial_mode: int = 0
    controlled_modes: frozenset[int] = frozenset()
    other_mode: int = 0
    holonomic = False
    start_down_m = 0.0

    def __init__(self, args: argparse.Namespace, link: Any = None, clock: Any = time.monotonic) -> None:
        self.args = args
        self.clock = clock
        self.conn = link if link is not None else mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{args.port}", source_system=1, source_component=1, dialect="common")
        self.t0 = clock()
        self.boot0 = self.t0
        self.mode = self.initial_mode
        self.armed = False
        self.vehicle = Vehicle(holonomic=self.holonomic, down_m=self.start_down_m)
        self.target: Target | None = None
        self.interval_s = 0.1
        self.next_tel = self.next_hb = self.next_slow = 0.0
        self.counts: Counter[str] = Counter()
        self.masks: dict[str, Counter[int]] = defaultdict(Counter)
        self.frames: dict[str, Counter[int]] = defaultdict(Counter)
        self.last_rx: dict[str, float] = {}
        self.intervals: dict[str, list[float]] = defaultdict(list)
        self.violations: list[dict[str, Any]] = []
        self.violation_counts: Counter[str] = Counter()
        self.modes: list[dict[str, Any]] = [{"t": 0.0, "mode": self.mode_name(self.mode), "by": "boot"}]
        self.mode_commands: list[dict[str, Any]] = []
        self.first_setpoint_t: float | None = None
        self.ignored = 0  # setpoints that arrived outside the mode that takes them
        self.entered_control_t: float | None = None
        self.reboots = 0
        self.take_overs = 0
        self.silent_until = -1.0
        self.deaf_until = -1.0  # a dropout: nothing in either direction, the firmware running on
        self.dropouts = 0
        self.armed_t: float | None = None
        self.params: dict[str, float] = {}  # what PARAM_REQUEST_READ is answered from
        self.param_reads: list[str] = []
        self.stop = False
        self.fired: set[str] = set()
        self._last_step_t = 0.0
        if link is None:
            signal.signal(signal.SIGTERM, self._on_term)
            signal.signal(signal.SIGINT, self._on_term)

    # ------------------------------------------------------------ helpers
    def _on_term(self, *_: Any) -> None:
        self.stop = True

    def now(self) -> float:
        return self.clock() - self.t0

    def boot_ms(self) -> int:
        return int(round((self.clock() - self.boot0) * 1000))

    def offline(self) -> bool:
        """Nothing goes out or comes in (rebooting, or a radio dropout)."""
        t = self.now()
        return t < self.silent_until or t < self.deaf_until

    def mode_name(self, m: int) -> str:
        return self.mode_names.get(m, str(m))

    def violation(self, rule: str, detail: str) -> None:
        self.violation_counts[rule] += 1
        if len(self.violations) < 200:
            self.violations.append({"t": round(self.now(), 3), "rule": rule, "detail": detail})

    def set_mode(self, m: int, by: str) -> None:
        if m == self.mode:
            return
        self.mode = m
        self.modes.append({"t": round(self.now(), 3), "mode": self.mode_name(m), "by": by})
        if m in self.controlled_modes and self.entered_control_t is None:
            self.entered_control_t = self.now()
        self.target = None
        self.on_mode_change()

    def send(self, msg: Any) -> None:
        if self.offline():
            return
        self.conn.mav.send(msg)

    def ack(self, command: int, result: int, m: Any) -> None:
        self.send(mav.MAVLink_command_ack_message(command, result, 0, 0, m.get_srcSystem(), m.get_srcComponent()))

    # ------------------------------------------------------------ firmware hooks
    def on_mode_change(self) -> None:
        """Reset per-mode state (subclasses)."""

    def mode_request(self, m: Any) -> tuple[int, int | None]:
        """(MAV_RESULT, new custom mode or None) for a MAV_CMD_DO_SET_MODE."""
        custom = int(m.param2)
        if custom in self.mode_names:
            return mav.MAV_RESULT_ACCEPTED, custom
        return mav.MAV_RESULT_DENIED, None

    def on_setpoint(self, m: Any, t: float) -> None:
        """Check one setpoint against the firmware's rules and maybe set ``self.target``."""

    def accepts(self, m: Any, inputs: tuple[str, ...], refusal: str, mode: int) -> bool:
        """``m`` is one of ``inputs`` (else violation "unsupported") and came in ``mode`` (else counted ignored)."""
        if m.get_type() not in inputs:
            self.violation("unsupported", f"{m.get_type()} {refusal}")
            return False
        if self.mode != mode:
            self.ignored += 1
            return False
        return True

    def supervise(self, t: float) -> None:
        """Timeouts (GUID_TIMEOUT, RC_OVERRIDE_TIME, COM_OF_LOSS_T)."""

    def report_extra(self) -> dict[str, Any]:
        return {}

    # ------------------------------------------------------------ loop
    def handle(self, m: Any) -> None:
        mtype = m.get_type()
        if mtype == "BAD_DATA":
            return
        self.counts[mtype] += 1
        t = self.now()
        if mtype in SETPOINT_TYPES:
            if self.first_setpoint_t is None:
                self.first_setpoint_t = t
            if mtype in self.last_rx:
                self.intervals[mtype].append(t - self.last_rx[mtype])
            self.last_rx[mtype] = t
            if hasattr(m, "type_mask"):
                self.masks[mtype][int(m.type_mask)] += 1
            if hasattr(m, "coordinate_frame"):
                self.frames[mtype][int(m.coordinate_frame)] += 1
            if (m.target_system, m.target_component) not in ((1, 1), (1, 0), (0, 0)):
                self.violation("target", f"{mtype} addressed to {m.target_system}/{m.target_component}")
            self.on_setpoint(m, t)
        elif mtype == "COMMAND_LONG":
            self.command(m)
        elif mtype == "PARAM_REQUEST_READ":
            self.param_read(m)

    def param_read(self, m: Any) -> None:
        """PARAM_VALUE for a parameter this firmware has (by name, or by index when param_index >= 0)."""
        names = sorted(self.params)
        name = m.param_id if isinstance(m.param_id, str) else m.param_id.decode(errors="replace")
        name = name.rstrip("\x00")
        if m.param_index >= 0:
            name = names[m.param_index] if m.param_index < len(names) else ""
        self.param_reads.append(name)
        if name not in self.params:
            return  # an unknown name is not answered (ArduPilot's GCS_Param)
        self.send(mav.MAVLink_param_value_message(name.encode(), self.params[name], mav.MAV_PARAM_TYPE_REAL32,
                                                  len(names), names.index(name)))

    def command(self, m: Any) -> None:
        c = m.command
        if c == mav.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = m.param1 == 1.0
            self.armed_t = self.now() if self.armed else None
            self.ack(c, mav.MAV_RESULT_ACCEPTED, m)
        elif c == mav.MAV_CMD_DO_SET_MODE:
            result, new = self.mode_request(m)
            self.mode_commands.append({"t": round(self.now(), 3), "param2": m.param2, "param3": m.param3,
                                       "result": int(result)})
            self.ack(c, result, m)
            if new is not None:
                self.set_mode(new, "command")
        elif c == mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            if int(m.param1) in (mav.MAVLINK_MSG_ID_LOCAL_POSITION_NED, mav.MAVLINK_MSG_ID_ATTITUDE) and m.param2 > 0:
                self.interval_s = m.param2 / 1e6  # both streams are sent together
            self.ack(c, mav.MAV_RESULT_ACCEPTED, m)
        elif c == mav.MAV_CMD_REQUEST_MESSAGE and int(m.param1) == mav.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN:
            self.ack(c, mav.MAV_RESULT_ACCEPTED, m)
            self.send(mav.MAVLink_gps_global_origin_message(int(ORIGIN_LAT_DEG * 1e7), int(ORIGIN_LON_DEG * 1e7), 0))
        else:
            self.ack(c, mav.MAV_RESULT_UNSUPPORTED, m)

    def telemetry(self, t: float) -> None:
        v = self.vehicle
        if t >= self.next_hb:
            self.next_hb = t + 1.0
            base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
            self.send(mav.MAVLink_heartbeat_message(self.vehicle_type, self.autopilot, base, self.mode,
                                                    mav.MAV_STATE_ACTIVE if self.armed else mav.MAV_STATE_STANDBY, 3))
        if t >= self.next_tel:
            self.next_tel = t + self.interval_s
            ms = self.boot_ms()
            self.send(mav.MAVLink_local_position_ned_message(ms, v.n, v.e, v.d, v.vn, v.ve, 0.0))
            self.send(mav.MAVLink_attitude_message(ms, 0.0, 0.0, v.psi, 0.0, 0.0, v.r))
        if t >= self.next_slow:
            self.next_slow = t + 0.2
            ms = self.boot_ms()
            lat = ORIGIN_LAT_DEG + math.degrees(v.n / 6378137.0)
            lon = ORIGIN_LON_DEG + math.degrees(v.e / (6378137.0 * math.cos(math.radians(ORIGIN_LAT_DEG))))
            self.send(mav.MAVLink_global_position_int_message(
                ms, int(lat * 1e7), int(lon * 1e7), 0, int(-v.d * 1000), int(v.vn * 100), int(v.ve * 100), 0,
                int(math.degrees(v.psi) % 360 * 100)))
            self.send(mav.MAVLink_system_time_message(int((_UNIX_AT_BOOT_S + self.now()) * 1e6), ms))

    def triggers(self, t: float) -> None:
        if self.entered_control_t is None:
            return
        since = t - self.entered_control_t
        if self.args.reboot_after is not None and "reboot" not in self.fired and since >= self.args.reboot_after:
            self.fired.add("reboot")
            self.reboots += 1
            self.silent_until = t + self.args.reboot_silence
            self.target = None
            self.on_mode_change()  # a powered-off firmware keeps no timers
            self.modes.append({"t": round(t, 3), "mode": "REBOOT", "by": "trigger"})
        if "reboot" in self.fired and "booted" not in self.fired and t >= self.silent_until:
            self.fired.add("booted")
            self.boot0 = self.clock()
            self.armed = False
            self.interval_s = 0.1
            self.mode = -1
            self.set_mode(self.initial_mode, "reboot")
        if self.args.dropout_after is not None and "dropout" not in self.fired and since >= self.args.dropout_after:
            self.fired.add("dropout")
            self.dropouts += 1
            self.deaf_until = t + self.args.dropout_s
            self.modes.append({"t": round(t, 3), "mode": "DROPOUT", "by": "trigger"})
        if (self.args.take_control_after is not None and "take" not in self.fired
                and since >= self.args.take_control_after):
            self.fired.add("take")
            self.take_overs += 1
            self.set_mode(self.other_mode, "other client")

    def receive(self, m: Any) -> None:
        """One message from the link (lost while offline)."""
        if not self.offline():
            self.handle(m)

    def step(self) -> None:
        """Triggers, the firmware's timeouts, the vehicle and the telemetry up to ``clock()`` now."""
        t = self.now()
        self.triggers(t)
        if t >= self.silent_until:
            self.supervise(t)
        moving = self.armed and self.mode in self.controlled_modes and t >= self.silent_until
        self.vehicle.step(t - self._last_step_t, self.target if moving else None)
        self._last_step_t = t
        self.telemetry(t)

    def run(self) -> None:
        self._last_step_t = self.now()
        while not self.stop:
            while True:
                m = self.conn.recv_match(blocking=False)
                if m is None:
                    break
                self.receive(m)
            self.step()
            time.sleep(0.005)
        self.write_report()

    def write_report(self) -> None:
        Path(self.args.report).write_text(json.dumps(self.report(), indent=1))

    def report(self) -> dict[str, Any]:
        sp = {}
        for k in SETPOINT_TYPES:
            iv = self.intervals.get(k, [])
            if not self.counts.get(k):
                continue
            sp[k] = {"count": self.counts[k], "masks": {str(a): b for a, b in self.masks[k].items()},
                     "frames": {str(a): b for a, b in self.frames[k].items()},
                     "interval_s": {"n": len(iv), "min": min(iv) if iv else None, "max": max(iv) if iv else None,
                                    "median": statistics.median(iv) if iv else None}}
        v = self.vehicle
        report = {"counts": dict(self.counts), "setpoints": sp, "violations": self.violations,
                  "violation_counts": dict(self.violation_counts), "modes": self.modes,
                  "mode_commands": self.mode_commands, "first_setpoint_t": self.first_setpoint_t,
                  "entered_control_t": self.entered_control_t, "reboots": self.reboots,
                  "take_overs": self.take_overs, "final_mode": self.mode_name(self.mode), "armed": self.armed,
                  "position_ne": [v.n, v.e], "down_m": v.d,
                  "last_rx_t": {k: round(x, 3) for k, x in self.last_rx.items()},
                  "dropouts": self.dropouts, "param_reads": self.param_reads,
                  **self.report_extra()}
        return report


def parse_args(description: str, extra: Any = None, argv: list[str] | None = None) -> argparse.Namespace:
    """The peer's options (``argv`` None: the command line; a stepped run passes its own, port and report 0)."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--port", type=int, required=True, help="the daemon's udpin port on 127.0.0.1")
    p.add_argument("--report", required=True, help="JSON report written on SIGTERM")
    p.add_argument("--reboot-after", type=float, default=None)
    p.add_argument("--reboot-silence", type=float, default=3.0)
    p.add_argument("--take-control-after", type=float, default=None)
    p.add_argument("--dropout-after", type=float, default=None, help="radio dropout S s after taking control")
    p.add_argument("--dropout-s", type=float, default=3.0, help="how long the dropout lasts, s")
    if extra is not None:
        extra(p)
    return p.parse_args(argv)
