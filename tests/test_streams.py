"""Telemetry stream schedule: MAV_CMD_SET_MESSAGE_INTERVAL semantics, by stepping time."""

from __future__ import annotations

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.supervisor.streams import StreamSchedule

ATT = mavlink2.MAVLINK_MSG_ID_ATTITUDE


def count(s: StreamSchedule, msg_id: int, t_end: float, dt: float = 0.001) -> int:
    n, t = 0, 0.0
    while t < t_end:
        n += msg_id in s.due(t)
        t += dt
    return n


def test_default_rate_is_5_hz():
    assert count(StreamSchedule(), ATT, 10.0) == 50


def test_set_interval_changes_the_rate_stops_and_restores():
    s = StreamSchedule()
    assert s.set_interval(ATT, 50_000) == mavlink2.MAV_RESULT_ACCEPTED  # 20 Hz
    assert count(s, ATT, 10.0) == 200 and s.interval_us(ATT) == 50_000
    assert s.set_interval(ATT, -1) == mavlink2.MAV_RESULT_ACCEPTED
    assert count(s, ATT, 5.0) == 0 and s.interval_us(ATT) == -1
    assert s.set_interval(ATT, 0) == mavlink2.MAV_RESULT_ACCEPTED
    assert count(s, ATT, 10.0) == 50


def test_rates_are_capped_and_bad_requests_refused():
    s = StreamSchedule(max_rate_hz=50.0)
    s.set_interval(ATT, 1)  # 1 MHz asked: 50 Hz given
    assert count(s, ATT, 2.0) == 100
    assert s.set_interval(9999, 100_000) == mavlink2.MAV_RESULT_UNSUPPORTED
    assert s.set_interval(ATT, float("nan")) == mavlink2.MAV_RESULT_DENIED
    assert s.set_interval(ATT, -5) == mavlink2.MAV_RESULT_DENIED


def test_a_stall_does_not_cause_a_burst():
    s = StreamSchedule()
    s.due(0.0)
    assert s.due(10.0) == [m for m in s.active()]  # once each after 10 s of silence, not 50 times
    assert ATT not in s.due(10.05)
