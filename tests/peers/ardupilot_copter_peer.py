"""A scripted ArduCopter in flight: the GUIDED rules uvpilot's Copter adapter relies on.

Rules checked (ArduPilot dev docs, "Copter Commands in Guided Mode"; GUID_TIMEOUT, GUID_OPTIONS):
- SET_POSITION_TARGET_LOCAL_NED only in GUIDED; frame 1, 7, 8 or 9; position, velocity
  and acceleration each all three axes or none; at least one of them (yaw alone is
  refused); the force bit (512) is not supported.
- SET_ATTITUDE_TARGET only in GUIDED; thrust used (bit 64 clear); with the attitude
  ignored (bit 128) all three body rates must be used; thrust in [0, 1] when
  GUID_OPTIONS bit 3 (8) is set.
- GUID_TIMEOUT (3 s default): a velocity or attitude target not renewed -> stop and hold.
The vehicle starts airborne at --altitude m, holding in LOITER.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from firmware import FirmwarePeer, Target, mav, parse_args, yaw_target  # noqa: E402

GUIDED, LOITER = 4, 5


class CopterPeer(FirmwarePeer):
    autopilot = mav.MAV_AUTOPILOT_ARDUPILOTMEGA
    vehicle_type = mav.MAV_TYPE_QUADROTOR
    mode_names = {0: "STABILIZE", 2: "ALT_HOLD", 3: "AUTO", GUIDED: "GUIDED", LOITER: "LOITER", 6: "RTL",
                  9: "LAND", 17: "BRAKE"}
    initial_mode = LOITER
    controlled_modes = frozenset({GUIDED})
    other_mode = LOITER
    holonomic = True

    def __init__(self, args: Any, **link: Any) -> None:
        self.start_down_m = -args.altitude
        super().__init__(args, **link)
        self.timed_target_t: float | None = None
        self.attitude_targets = 0
        self.rates_seen: list[list[float]] = []

    def on_mode_change(self) -> None:
        self.timed_target_t = None

    def on_setpoint(self, m: Any, t: float) -> None:
        if not self.accepts(m, ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET"),
                            "is not a Copter GUIDED input", GUIDED):
            return
        if m.get_type() == "SET_ATTITUDE_TARGET":
            self.attitude(m, t)
            return
        mask = m.type_mask
        if m.coordinate_frame not in (1, 7, 8, 9):
            self.violation("frame", f"coordinate_frame {m.coordinate_frame}")
            return
        groups = (mask & 0b111, mask & 0b111000, mask & 0b111000000)
        full = (0b111, 0b111000, 0b111000000)
        if any(g not in (0, f) for g, f in zip(groups, full)):
            self.violation("partial_axes", f"type_mask {mask}: Copter needs all three axes")
            return
        if mask & 512:
            self.violation("force", f"type_mask {mask}: force setpoints unsupported")
            return
        use_pos, use_vel, use_acc = (g == 0 for g in groups)
        if not (use_pos or use_vel or use_acc):
            self.violation("yaw_only", f"type_mask {mask}: yaw or yaw rate alone is refused")
            return
        tgt = yaw_target(m)
        if use_pos:
            tgt.position_ne = (m.x, m.y) if m.coordinate_frame == 1 else (self.vehicle.n + m.x, self.vehicle.e + m.y)
            self.vehicle.d = m.z if m.coordinate_frame == 1 else self.vehicle.d
            self.timed_target_t = None  # GUID_TIMEOUT does not apply to position targets
        else:
            tgt.velocity_ne = (m.vx, m.vy) if use_vel else (0.0, 0.0)
            if use_vel and abs(m.vz) > 1e-6:
                self.violation("vz", f"vz {m.vz} asked of a test that holds altitude")
            self.timed_target_t = t
        self.target = tgt

    def attitude(self, m: Any, t: float) -> None:
        mask = m.type_mask
        if mask & 64:
            self.violation("throttle_ignored", f"type_mask {mask}: Copter needs thrust")
            return
        if mask & 128 and mask & 0b111:
            self.violation("rates_partial", f"type_mask {mask}: attitude ignored but not all rates given")
            return
        if self.args.guid_options & 8 and not 0.0 <= m.thrust <= 1.0:
            self.violation("thrust_range", f"thrust {m.thrust} outside 0..1")
        self.attitude_targets += 1
        self.rates_seen.append([m.body_roll_rate, m.body_pitch_rate, m.body_yaw_rate, m.thrust])
        self.target = Target(velocity_ne=(self.vehicle.vn, self.vehicle.ve), yaw_rate_rad_s=m.body_yaw_rate)
        self.timed_target_t = t

    def supervise(self, t: float) -> None:
        if self.mode == GUIDED and self.timed_target_t is not None and t - self.timed_target_t > self.args.guid_timeout:
            self.violation("guid_timeout", f"no target for {t - self.timed_target_t:.2f} s (GUID_TIMEOUT)")
            self.target = None
            self.timed_target_t = None

    def report_extra(self) -> dict[str, Any]:
        return {"ignored_not_guided": self.ignored, "attitude_targets": self.attitude_targets,
                "rates_seen": self.rates_seen[:20]}


def _extra(p: Any) -> None:
    p.add_argument("--altitude", type=float, default=10.0)
    p.add_argument("--guid-timeout", type=float, default=3.0, help="GUID_TIMEOUT, s")
    p.add_argument("--guid-options", type=int, default=8, help="GUID_OPTIONS")


if __name__ == "__main__":
    CopterPeer(parse_args(__doc__ or "", _extra)).run()
