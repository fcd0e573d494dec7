"""A scripted PX4 boat: the OFFBOARD rules uvpilot's PX4 adapter relies on.

Rules checked (PX4 user guide, "Offboard Mode"; COM_OF_LOSS_T):
- Every SET_POSITION_TARGET_LOCAL_NED / SET_ATTITUDE_TARGET is proof of life, in any mode.
- MAV_CMD_DO_SET_MODE to OFFBOARD (param2 = 6) is refused (TEMPORARILY_REJECTED,
  violation "offboard_before_stream") unless the stream has run for more than 1 s
  with no gap longer than COM_OF_LOSS_T.
- In OFFBOARD, no setpoint for COM_OF_LOSS_T (--of-loss-t, 1.0 s) -> failsafe to
  AUTO_LOITER (violation "offboard_lost").
- SET_POSITION_TARGET_LOCAL_NED: frame LOCAL_NED (1) or BODY_NED (8) only; x/y and vx/vy
  come in pairs; the force bit is unsupported; something must be used.
- SET_ATTITUDE_TARGET: thrust used. SET_ACTUATOR_CONTROL_TARGET: not handled since
  PX4 v1.14 (violation "unsupported").
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))
from firmware import FirmwarePeer, Target, mav, parse_args, yaw_target  # noqa: E402


def custom(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


OFFBOARD = custom(6)
LOITER = custom(4, 3)
POSCTL = custom(3)
MISSION = custom(4, 4)
PRESTREAM_S = 1.0


class Px4Peer(FirmwarePeer):
    autopilot = mav.MAV_AUTOPILOT_PX4
    vehicle_type = mav.MAV_TYPE_SURFACE_BOAT
    mode_names = {OFFBOARD: "OFFBOARD", LOITER: "AUTO_LOITER", POSCTL: "POSCTL", MISSION: "AUTO_MISSION",
                  custom(1): "MANUAL"}
    initial_mode = LOITER
    controlled_modes = frozenset({OFFBOARD})
    other_mode = POSCTL

    def __init__(self, args: Any, **link: Any) -> None:
        super().__init__(args, **link)
        self.stream_start: float | None = None
        self.stream_last: float | None = None
        self.pending: Target | None = None
        self.offboard_refusals = 0

    def mode_request(self, m: Any) -> tuple[int, int | None]:
        mode = custom(int(m.param2), int(m.param3))
        if mode not in self.mode_names:
            return mav.MAV_RESULT_DENIED, None
        if mode == OFFBOARD:
            t = self.now()
            fresh = self.stream_last is not None and t - self.stream_last <= self.args.of_loss_t
            long_enough = self.stream_start is not None and t - self.stream_start > PRESTREAM_S
            if not (fresh and long_enough):
                self.offboard_refusals += 1
                ran = 0.0 if self.stream_start is None else t - self.stream_start
                self.violation("offboard_before_stream", f"OFFBOARD asked after {ran:.2f} s of setpoints")
                return mav.MAV_RESULT_TEMPORARILY_REJECTED, None
            self.target = self.pending
        return mav.MAV_RESULT_ACCEPTED, mode

    def set_mode(self, m: int, by: str) -> None:
        super().set_mode(m, by)
        if m == OFFBOARD:
            self.target = self.pending

    def on_setpoint(self, m: Any, t: float) -> None:
        mtype = m.get_type()
        if mtype not in ("SET_POSITION_TARGET_LOCAL_NED", "SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT"):
            self.violation("unsupported", f"{mtype}: PX4 >= 1.14 takes no MAVLink actuator setpoints")
            return
        if self.stream_last is None or t - self.stream_last > self.args.of_loss_t:
            self.stream_start = t
        self.stream_last = t
        tgt = self.local_ned(m) if mtype == "SET_POSITION_TARGET_LOCAL_NED" else self.attitude(m)
        if tgt is None:
            return
        self.pending = tgt
        if self.mode == OFFBOARD:
            self.target = tgt

    def local_ned(self, m: Any) -> Target | None:
        mask = m.type_mask
        if m.coordinate_frame not in (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_NED):
            self.violation("frame", f"coordinate_frame {m.coordinate_frame}: PX4 takes 1 or 8")
            return None
        if mask & 0b11 not in (0, 0b11) or mask & 0b11000 not in (0, 0b11000):
            self.violation("partial_xy", f"type_mask {mask}")
            return None
        if mask & 512:
            self.violation("force", f"type_mask {mask}: force unsupported")
            return None
        use_pos, use_vel = not mask & 0b11, not mask & 0b11000
        use_acc = mask & 0b111000000 != 0b111000000
        if not (use_pos or use_vel or use_acc):
            self.violation("empty", f"type_mask {mask}: no position, velocity or acceleration")
            return None
        tgt = yaw_target(m)
        if use_pos:
            tgt.position_ne = (m.x, m.y)
        elif use_vel:
            tgt.velocity_ne = (m.vx, m.vy)
        return tgt

    def attitude(self, m: Any) -> Target | None:
        if m.type_mask & 64:
            self.violation("throttle_ignored", f"type_mask {m.type_mask}: PX4 needs thrust")
            return None
        return Target(speed_mps=m.thrust * self.vehicle.max_speed, yaw_rate_rad_s=m.body_yaw_rate)

    def supervise(self, t: float) -> None:
        if self.mode == OFFBOARD and (self.stream_last is None or t - self.stream_last > self.args.of_loss_t):
            self.violation("offboard_lost", f"no setpoint for {t - (self.stream_last or 0.0):.2f} s")
            self.set_mode(LOITER, "COM_OF_LOSS_T failsafe")

    def report_extra(self) -> dict[str, Any]:
        return {"offboard_refusals": self.offboard_refusals, "stream_start_t": self.stream_start}


def _extra(p: Any) -> None:
    p.add_argument("--of-loss-t", type=float, default=1.0, help="COM_OF_LOSS_T, s")


if __name__ == "__main__":
    Px4Peer(parse_args(__doc__ or "", _extra)).run()
