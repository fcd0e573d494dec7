"""A 10 000 packet/s telemetry flood at the ground-station port while a real-time mission flies.

Another process sends valid MAVLink 2 HEARTBEAT (from other systems), ATTITUDE,
GLOBAL_POSITION_INT, RADIO_STATUS and PARAM_VALUE at 10 000/s for 5 s. The window
is bracketed by two SIGUSR1 run summaries of the daemon, so the loop periods and
steps counted are those inside the flood. Run with ``-s`` for the figures.

The benchmark (benchmarks/bench_daemon.py) floods for 10 s during a 32 m mission; the test
floods for 5 s (250 ticks of 50 Hz, 50 000 packets of the same kinds at the same rate)
during a mission that outlasts the window by a few seconds, and so ends sooner.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import load_bench_daemon

pytestmark = [pytest.mark.slow, pytest.mark.asyncio, pytest.mark.timeout(150)]

# the flight runner and traffic sender live in the benchmark, which times the same flights
bench = load_bench_daemon()

#: two legs, about 19 m at 1.5 m/s: some 13 s of flight, the vehicle turning once inside the flood
#: window, which opens about 1 s after the start (the sender's start) and lasts 5 s
FLOOD_MISSION = bench.SHORT_MISSION.replace("  - [15, 0]\n  - [30, 8]\n", "  - [10, 0]\n  - [18, 5]\n")
assert FLOOD_MISSION != bench.SHORT_MISSION


async def test_gnc_loop_keeps_its_rate_under_a_telemetry_flood(tmp_path: Path) -> None:
    f = await bench.fly(tmp_path, "flood", rate_hz=10_000.0, traffic_s=5.0, seed=1, mission_yaml=FLOOD_MISSION)
    w = f.window
    print(f"\nflood: sent {f.sender['sent']} in {f.sender['elapsed_s']:.2f} s ({f.send_rate:.0f}/s wanted 10000); "
          f"daemon handled {w['gcs_messages']} ({w['gcs_messages'] / w['window_s']:.0f}/s), "
          f"queue drops {w['rx_overflow']}; loop p50 {1e3 * w['p50_s']:.2f} ms p99 {1e3 * w['p99_s']:.2f} ms "
          f"max {1e3 * w['max_s']:.2f} ms; {w['ticks']} ticks, {w['steps']} steps in {w['window_s']:.2f} s; "
          f"{w['deadline_misses']} deadline misses")
    assert f.daemon_alive and f.exit_codes == (0, 0), f.logs
    assert f.completed, f.logs
    assert bench.same_mission(f.uploaded, f.downloaded)
    assert f.sender["sent"] > 10_000 and f.sender["errors"] == 0  # the flood ran (its rate is reported, not asserted)
    assert w["rx_packets"] > 10_000 and w["rx_bad"] == 0  # it reached the daemon, and it was all valid MAVLink 2
    # the loop kept its rate: at 50 Hz a window of T s holds 50 T ticks, and the vehicle flew (one GNC step per
    # tick) through all of it; 10 % slack for the scheduler of a shared machine, not a speed bound
    expected = 50.0 * w["window_s"]
    assert w["ticks"] >= 0.9 * expected and w["steps"] >= 0.9 * expected, (w, expected)
