"""A scripted ArduPilot Rover / boat: the GUIDED and MANUAL rules uvpilot's Rover adapter relies on.

Rules checked (ArduPilot dev docs, "Rover Commands in Guided Mode"; RC_OVERRIDE_TIME;
the source: Rover/mode.cpp, Rover/GCS_MAVLink_Rover.cpp, Rover/mode_guided.cpp):
- While armed, a mode that needs a position estimate (GUIDED, AUTO, RTL) is refused,
  DO_SET_MODE answered MAV_RESULT_FAILED with the STATUSTEXT "Flight mode change failed",
  until ``--position-ok-after`` seconds after arming (the moment ArduPilot's EKF starts
  using GPS; 0: at once). Disarmed, every mode is taken (Mode::enter skips its checks).
- EKF_STATUS_REPORT (ardupilotmega) at 2 Hz tells the same: attitude and velocities estimated,
  and until the position is good the filter in constant-position mode without a horizontal
  position; from then on an absolute horizontal position (``--no-ekf-report``: none sent, as
  a firmware whose stream was not asked for).
- SET_POSITION_TARGET_LOCAL_NED only in GUIDED (else ignored and counted); frame 1, 7, 8
  or 9; x and y both used or both ignored, vx and vy likewise; acceleration unsupported;
  at least one of position, velocity, yaw, yaw rate. The speed is |(vx, vy)| limited to
  WP_SPEED; with velocity alone the heading is the velocity's direction; with velocity and
  a yaw or yaw rate, vx < 0 means reverse (the speed is negative: the boat points along
  the yaw and goes astern), in LOCAL_NED too (counted as ``reverse_targets``).
- SET_ATTITUDE_TARGET only in GUIDED; the throttle must be used (bit 64 clear); yaw rate
  used when bit 4 is clear, else the quaternion's yaw; speed = thrust * WP_SPEED.
- PARAM_REQUEST_READ of WP_SPEED (``--wp-speed``) is answered with PARAM_VALUE.
- GUIDED: no new target for 3 s -> the vehicle stops (violation "guided_timeout").
- RC_CHANNELS_OVERRIDE only from SYSID_MYGCS; 0 releases a channel, UINT16_MAX leaves
  it; in MANUAL, channel 1 steers and channel 3 drives; an override older than
  RC_OVERRIDE_TIME (3 s) is released (violation "rc_override_expired").
- SET_ACTUATOR_CONTROL_TARGET is not an ArduPilot input (violation "unsupported").
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from firmware import FirmwarePeer, Target, mav, parse_args  # noqa: E402
from pymavlink.dialects.v20 import ardupilotmega  # noqa: E402

MANUAL, HOLD, AUTO, GUIDED = 0, 4, 10, 15
GUIDED_TIMEOUT_S = 3.0
NEEDS_POSITION = frozenset({AUTO, 11, GUIDED})  # AUTO, RTL, GUIDED


class RoverPeer(FirmwarePeer):
    autopilot = mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    vehicle_type = mav.MAV_TYPE_SURFACE_BOAT
    mode_names = {MANUAL: "MANUAL", HOLD: "HOLD", AUTO: "AUTO", 11: "RTL", GUIDED: "GUIDED"}
    initial_mode = HOLD
    controlled_modes = frozenset({GUIDED, MANUAL})
    other_mode = HOLD

    def __init__(self, args: Any, **link: Any) -> None:
        super().__init__(args, **link)
        self.last_target_t: float | None = None
        self.next_ekf = 0.0
        self.rc: dict[int, int] = {}
        self.rc_t: float | None = None
        self.timeouts = 0
        self.pwm_seen: dict[int, list[int]] = {}
        self.reverse_targets = 0
        self.mode_refusals = 0
        self.speed_targets: list[float] = []
        self.params["WP_SPEED"] = args.wp_speed

    def position_ok(self) -> bool:
        """The EKF's horizontal position is good: ``--position-ok-after`` s after arming (always, disarmed)."""
        return self.armed_t is None or self.now() - self.armed_t >= self.args.position_ok_after

    def telemetry(self, t: float) -> None:
        super().telemetry(t)
        if self.args.no_ekf_report or t < self.next_ekf:
            return
        self.next_ekf = t + 0.5
        a = ardupilotmega
        flags = a.EKF_ATTITUDE | a.EKF_VELOCITY_HORIZ | a.EKF_VELOCITY_VERT | a.EKF_POS_VERT_ABS
        flags |= a.EKF_POS_HORIZ_ABS | a.EKF_POS_HORIZ_REL if self.position_ok() else a.EKF_CONST_POS_MODE
        self.send(a.MAVLink_ekf_status_report_message(flags, 0.1, 0.1, 0.1, 0.05, 0.0, 0.0))

    def on_mode_change(self) -> None:
        self.last_target_t = None

    def mode_request(self, m: Any) -> tuple[int, int | None]:
        custom = int(m.param2)
        if custom in NEEDS_POSITION and self.armed and not self.position_ok():
            self.mode_refusals += 1
            self.send(mav.MAVLink_statustext_message(mav.MAV_SEVERITY_WARNING, b"Flight mode change failed"))
            return mav.MAV_RESULT_FAILED, None
        return super().mode_request(m)

    def on_setpoint(self, m: Any, t: float) -> None:
        mtype = m.get_type()
        if mtype == "RC_CHANNELS_OVERRIDE":
            self.rc_override(m, t)
            return
        if not self.accepts(m, ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET"),
                            "is not an ArduPilot Rover input", GUIDED):
            return
        if mtype == "SET_ATTITUDE_TARGET":
            self.attitude(m, t)
        else:
            self.local_ned(m, t)

    def local_ned(self, m: Any, t: float) -> None:
        mask = m.type_mask
        if m.coordinate_frame not in (1, 7, 8, 9):
            self.violation("frame", f"coordinate_frame {m.coordinate_frame}")
            return
        pos, vel = mask & 0b11, mask & 0b11000
        if pos not in (0, 0b11) or vel not in (0, 0b11000):
            self.violation("partial_xy", f"type_mask {mask}: x and y must come together")
            return
        if mask & 0b111000000 != 0b111000000:
            self.violation("acceleration", f"type_mask {mask}: Rover does not support acceleration")
            return
        use_pos, use_vel = pos == 0, vel == 0
        use_yaw, use_rate = not mask & 1024, not mask & 2048
        if not (use_pos or use_vel or use_yaw or use_rate):
            self.violation("empty", f"type_mask {mask} uses nothing")
            return
        tgt = Target()
        psi = self.vehicle.psi
        body = m.coordinate_frame in (8, 9)
        if use_pos:
            if m.coordinate_frame == 1:
                tgt.position_ne = (m.x, m.y)
            else:
                tgt.position_ne = (self.vehicle.n + m.x, self.vehicle.e + m.y)
        else:
            if use_vel:
                speed = min(math.hypot(m.vx, m.vy), self.args.wp_speed)
                if (use_yaw or use_rate) and m.vx < 0:
                    speed = -speed  # Rover drives astern on a yaw with vx < 0, whatever the frame
                    self.reverse_targets += 1
                tgt.speed_mps = speed
                self.speed_targets.append(speed)
                if not body:
                    norm = math.hypot(m.vx, m.vy)
                    k = abs(speed) / norm if norm > 0 else 0.0
                    tgt.velocity_ne = (k * m.vx, k * m.vy)
            if use_yaw:
                tgt.heading_rad = m.yaw + (psi if body else 0.0)
                tgt.velocity_ne = None
            elif use_rate:
                tgt.yaw_rate_rad_s = m.yaw_rate
                tgt.velocity_ne = None
        self.target = tgt
        self.last_target_t = t

    def attitude(self, m: Any, t: float) -> None:
        if m.type_mask & 64:
            self.violation("throttle_ignored", f"type_mask {m.type_mask}: Rover needs the thrust field")
            return
        speed = max(-1.0, min(1.0, m.thrust)) * self.args.wp_speed
        self.speed_targets.append(speed)
        if m.type_mask & 4:
            w, x, y, z = m.q
            heading = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
            self.target = Target(speed_mps=speed, heading_rad=heading)
        else:
            self.target = Target(speed_mps=speed, yaw_rate_rad_s=m.body_yaw_rate)
        self.last_target_t = t

    def rc_override(self, m: Any, t: float) -> None:
        if m.get_srcSystem() != self.args.mygcs:
            self.violation("rc_not_mygcs", f"override from system {m.get_srcSystem()}, SYSID_MYGCS {self.args.mygcs}")
            return
        for ch in range(1, 9):
            v = getattr(m, f"chan{ch}_raw")
            if v == 0:
                self.rc.pop(ch, None)
            elif v != 65535:
                self.rc[ch] = v
                self.pwm_seen.setdefault(ch, []).append(v)
        self.rc_t = t if self.rc else None
        if self.mode == MANUAL:
            self.manual_target()

    def manual_target(self) -> None:
        steer = (self.rc.get(1, 1500) - 1500) / 400.0
        throttle = (self.rc.get(3, 1500) - 1500) / 400.0
        self.target = Target(speed_mps=throttle * self.vehicle.max_speed, yaw_rate_rad_s=0.6 * steer)

    def supervise(self, t: float) -> None:
        if self.mode == GUIDED and self.last_target_t is not None and t - self.last_target_t > GUIDED_TIMEOUT_S:
            self.timeouts += 1
            self.violation("guided_timeout", f"no target for {t - self.last_target_t:.2f} s in GUIDED")
            self.target = None
            self.last_target_t = None
        if self.rc_t is not None and t - self.rc_t > self.args.rc_override_time:
            if self.mode == MANUAL:
                self.violation("rc_override_expired", f"override {t - self.rc_t:.2f} s old")
            self.rc.clear()
            self.rc_t = None
            if self.mode == MANUAL:
                self.target = None

    def report_extra(self) -> dict[str, Any]:
        pwm = {str(ch): {"min": min(v), "max": max(v)} for ch, v in self.pwm_seen.items()}
        return {"ignored_not_guided": self.ignored, "guided_timeouts": self.timeouts, "rc_pwm": pwm,
                "reverse_targets": self.reverse_targets, "mode_refusals": self.mode_refusals}


def _extra(p: Any) -> None:
    p.add_argument("--wp-speed", type=float, default=2.0, help="WP_SPEED, m/s")
    p.add_argument("--mygcs", type=int, default=1, help="SYSID_MYGCS")
    p.add_argument("--rc-override-time", type=float, default=3.0, help="RC_OVERRIDE_TIME, s")
    p.add_argument("--position-ok-after", type=float, default=0.0,
                   help="s after arming until GUIDED / AUTO / RTL are taken (the EKF's 'using GPS')")
    p.add_argument("--no-ekf-report", action="store_true", help="send no EKF_STATUS_REPORT")


def rover_args(argv: list[str]) -> Any:
    """The options of a stepped run (no port, no report file)."""
    return parse_args(__doc__ or "", _extra, ["--port", "0", "--report", "-", *argv])


if __name__ == "__main__":
    RoverPeer(parse_args(__doc__ or "", _extra)).run()
