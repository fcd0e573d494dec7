"""Which telemetry message is due when: default rates, MAV_CMD_SET_MESSAGE_INTERVAL changes.

Pure: time comes in as an argument. ``set_interval`` follows the command's meaning:
interval -1 stops the stream, 0 restores the default, a positive number of microseconds
sets the period (limited to ``max_rate_hz``).
"""

from __future__ import annotations

import math
from typing import Iterable, Mapping

from pymavlink.dialects.v20 import common as mavlink2

__all__ = ["StreamSchedule", "DEFAULT_INTERVALS_S", "vehicle_intervals_s"]

DEFAULT_INTERVALS_S: Mapping[int, float] = {
    mavlink2.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink2.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink2.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    mavlink2.MAVLINK_MSG_ID_HOME_POSITION: 5.0,
    mavlink2.MAVLINK_MSG_ID_ATTITUDE: 0.2,
    mavlink2.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 0.2,
    mavlink2.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 0.2,
    mavlink2.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT: 0.2,
}



def vehicle_intervals_s(fault_rate_hz: float) -> dict[int, float]:
    """The defaults with the fault estimates' NAMED_VALUE_FLOATs at ``fault_rate_hz`` (0: stopped until asked)."""
    return {**DEFAULT_INTERVALS_S,
            mavlink2.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 1.0 / fault_rate_hz if fault_rate_hz > 0 else -1.0}


class StreamSchedule:
    def __init__(self, defaults: Mapping[int, float] = DEFAULT_INTERVALS_S, max_rate_hz: float = 50.0) -> None:
        self.defaults = dict(defaults)
        self.min_interval_s = 1.0 / max_rate_hz
        self.intervals_s: dict[int, float] = dict(self.defaults)  # <= 0: stopped
        self._next: dict[int, float] = {}

    def supports(self, msg_id: int) -> bool:
        return msg_id in self.defaults

    def set_interval(self, msg_id: int, interval_us: float) -> int:
        """Apply MAV_CMD_SET_MESSAGE_INTERVAL; returns the MAV_RESULT to acknowledge with."""
        if not self.supports(msg_id):
            return mavlink2.MAV_RESULT_UNSUPPORTED
        if not math.isfinite(interval_us) or (interval_us < 0 and interval_us != -1):
            return mavlink2.MAV_RESULT_DENIED
        if interval_us == -1:
            self.intervals_s[msg_id] = -1.0
        elif interval_us == 0:
            self.intervals_s[msg_id] = self.defaults[msg_id]
        else:
            self.intervals_s[msg_id] = max(self.min_interval_s, interval_us / 1e6)
        self._next.pop(msg_id, None)
        return mavlink2.MAV_RESULT_ACCEPTED

    def interval_us(self, msg_id: int) -> int:
        """For MESSAGE_INTERVAL replies: -1 stopped, 0 not available, else microseconds."""
        if not self.supports(msg_id):
            return 0
        v = self.intervals_s[msg_id]
        return -1 if v <= 0 else int(round(v * 1e6))

    def due(self, now_s: float) -> list[int]:
        """Streams due at ``now_s`` (each is then rescheduled one period later)."""
        out = []
        for msg_id, period in self.intervals_s.items():
            if period <= 0:
                continue
            nxt = self._next.get(msg_id, now_s)
            if now_s >= nxt:
                out.append(msg_id)
                # keep the phase, but never schedule into the past after a stall
                self._next[msg_id] = max(nxt + period, now_s + 0.5 * period)
        return out

    def next_due_s(self, now_s: float) -> float:
        times = [self._next.get(m, now_s) for m, p in self.intervals_s.items() if p > 0]
        return min(times, default=now_s + 1.0)

    def active(self) -> Iterable[int]:
        return (m for m, p in self.intervals_s.items() if p > 0)
