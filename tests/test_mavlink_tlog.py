"""The .tlog writer: byte layout, and read back by pymavlink and mavlogdump.py."""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.mavlink.tlog import TlogWriter

pytestmark = pytest.mark.timeout(60)

T0_US = 1_717_243_200_000_000  # 2024-06-01 12:00:00 UTC in microseconds


def _packets() -> list[tuple[bytes, int, str]]:
    mav = mavlink2.MAVLink(None, 1, 1)
    msgs = [
        mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC,
                                           0, 4, mavlink2.MAV_STATE_ACTIVE, 3),
        mavlink2.MAVLink_attitude_message(1000, 0.0, 0.0, 1.25, 0.0, 0.0, 0.5),
        mavlink2.MAVLink_local_position_ned_message(1000, 12.5, -3.0, 0.0, 1.0, 0.5, 0.0),
        mavlink2.MAVLink_heartbeat_message(mavlink2.MAV_TYPE_SURFACE_BOAT, mavlink2.MAV_AUTOPILOT_GENERIC,
                                           0, 4, mavlink2.MAV_STATE_ACTIVE, 3),
    ]
    out = []
    for i, m in enumerate(msgs):
        out.append((m.pack(mav), T0_US + 250_000 * i, m.get_type()))
        mav.seq += 1
    return out


def _write(path: Path) -> list[tuple[bytes, int, str]]:
    pk = _packets()
    with TlogWriter(path) as tlog:
        for data, t_us, _ in pk:
            tlog.write(data, t_us)
    return pk


def test_layout_is_big_endian_usec_then_packet(tmp_path: Path) -> None:
    pk = _write(tmp_path / "a.tlog")
    expected = b"".join(t.to_bytes(8, "big") + data for data, t, _ in pk)
    assert (tmp_path / "a.tlog").read_bytes() == expected


def test_pymavlink_reads_it_back(tmp_path: Path) -> None:
    from pymavlink import mavutil

    pk = _write(tmp_path / "b.tlog")
    conn = mavutil.mavlink_connection(str(tmp_path / "b.tlog"))
    try:
        got = []
        while (m := conn.recv_match()) is not None:
            got.append((m.get_type(), round(m._timestamp * 1e6)))
    finally:
        conn.close()
    assert got == [(name, t) for _, t, name in pk]
    conn = mavutil.mavlink_connection(str(tmp_path / "b.tlog"))
    try:
        lp = conn.recv_match(type="LOCAL_POSITION_NED")
        assert (lp.x, lp.y) == (12.5, -3.0)
    finally:
        conn.close()


def test_mavlogdump_prints_the_message_types(tmp_path: Path) -> None:
    _write(tmp_path / "c.tlog")
    tool = Path(sys.executable).parent / "mavlogdump.py"
    assert tool.exists()
    env = dict(os.environ, TZ="UTC")
    run = subprocess.run([sys.executable, str(tool), str(tmp_path / "c.tlog")],
                         capture_output=True, text=True, timeout=60, env=env)
    assert run.returncode == 0, run.stderr
    # lines read "2024-06-01 12:00:00.25: ATTITUDE {...}"
    rows = [ln.split(": ", 1) for ln in run.stdout.splitlines() if ln.strip()]
    assert [(stamp, rest.split(" ", 1)[0]) for stamp, rest in rows] == [
        ("2024-06-01 12:00:00.00", "HEARTBEAT"),
        ("2024-06-01 12:00:00.25", "ATTITUDE"),
        ("2024-06-01 12:00:00.50", "LOCAL_POSITION_NED"),
        ("2024-06-01 12:00:00.75", "HEARTBEAT"),
    ]


def test_flushes_on_write_after_interval_and_refuses_after_close(tmp_path: Path) -> None:
    path = tmp_path / "d.tlog"
    tlog = TlogWriter(path, flush_interval_s=1e-9)  # every write is past the interval
    data, t, _ = _packets()[0]
    tlog.write(data, t)
    assert path.stat().st_size == 8 + len(data)  # on disk before close
    tlog.close()
    tlog.close()
    with pytest.raises(ValueError):
        tlog.write(data, t)


def test_quiet_buffer_is_flushed_by_timer_in_event_loop(tmp_path: Path) -> None:
    path = tmp_path / "e.tlog"

    async def run() -> tuple[int, int]:
        tlog = TlogWriter(path, flush_interval_s=0.3)
        data, t, _ = _packets()[0]
        tlog.write(data, t)  # first write is inside the interval: buffered
        before = path.stat().st_size
        await asyncio.sleep(0.6)
        after = path.stat().st_size
        tlog.close()
        return before, after

    before, after = asyncio.run(run())
    assert before == 0 and after == 8 + 21
