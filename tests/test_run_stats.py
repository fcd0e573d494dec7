"""The daemon's run summary: percentiles by hand, JSON round trip, and what the daemon writes."""

from __future__ import annotations

import asyncio
import json
import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from uvpilot.loading.catalogue import load_vessel
from uvpilot.loading.configs import load_config
from uvpilot.mavlink.transport import EndpointStats
from uvpilot.service.run_stats import (
    SCHEMA_VERSION,
    LoopPeriodStats,
    build_run_summary,
    link_counters,
    read_run_summary,
    write_run_summary,
)

ROOT = Path(__file__).resolve().parents[1]


def _summary(periods: list[float], **kw: object) -> dict:
    args: dict = dict(rate_hz=50.0, lockstep=False, uptime_s=3.0, gnc_steps=140, deadline_misses=2,
                      loop_periods_s=periods, gcs_messages=30, gcs_commands=4, gcs_rejected=1, gcs_refused=2,
                      autopilot_losses=0, links={"gcs": link_counters(EndpointStats(rx_packets=30, rx_bad=5), 900)},
                      mission={"state": 5, "state_name": "MISSION_STATE_COMPLETE", "mode": "HOLD", "items": 3,
                               "current_seq": 0})
    args.update(kw)
    return build_run_summary(**args)


def test_percentiles_of_1_to_100_ms_by_hand() -> None:
    # sorted sample x_k = k ms, k = 1..100; numpy's linear rule puts percentile q at index q/100 * 99:
    # p50 -> 49.5 -> (50 + 51)/2 = 50.5 ms; p95 -> 94.05 -> 95.05 ms; p99 -> 98.01 -> 99.01 ms
    periods = [k * 1e-3 for k in range(100, 0, -1)]  # order must not matter
    s = LoopPeriodStats.from_periods(periods)
    assert s.count == 100
    assert s.p50 == pytest.approx(50.5e-3, abs=1e-12)
    assert s.p95 == pytest.approx(95.05e-3, abs=1e-12)
    assert s.p99 == pytest.approx(99.01e-3, abs=1e-12)
    assert s.max == pytest.approx(100e-3, abs=1e-15)
    assert s.mean == pytest.approx(50.5e-3, abs=1e-12)  # (1 + 100)/2 ms


def test_a_steady_50_hz_loop_with_one_stall() -> None:
    # 999 periods of 20 ms and one of 120 ms: the median and p99 stay 20 ms (the stall is the top 0.1 %),
    # the max shows it, and the mean is (999 * 20 + 120) / 1000 = 20.1 ms
    s = LoopPeriodStats.from_periods([0.02] * 999 + [0.12])
    assert (s.p50, s.p99, s.max) == (pytest.approx(0.02), pytest.approx(0.02), pytest.approx(0.12))
    assert s.mean == pytest.approx(0.0201)


@pytest.mark.parametrize("bad", [[0.02, math.nan], [0.02, math.inf], [-0.001]])
def test_clock_errors_are_refused(bad: list[float]) -> None:
    with pytest.raises(ValueError):
        LoopPeriodStats.from_periods(bad)


def test_summary_layout_and_json_round_trip(tmp_path: Path) -> None:
    s = _summary([0.02, 0.021, 0.019])
    assert s["schema"] == SCHEMA_VERSION
    assert s["gnc"]["ticks"] == 4  # three periods lie between four ticks
    assert s["gnc"]["period_s"]["p50"] == pytest.approx(0.02)
    assert s["links"]["gcs"] == {"rx_packets": 30, "rx_bad": 5, "rx_unknown": 0, "rx_overflow": 0,
                                 "tx_packets": 0, "tx_dropped": 0, "tx_bytes": 900}
    assert s["gcs"] == {"messages": 30, "commands": 4, "rejected": 1, "refused": 2}
    path = tmp_path / "run-stats.json"
    write_run_summary(path, s)
    assert read_run_summary(path) == s
    assert not (tmp_path / "run-stats.json.tmp").exists()  # renamed into place


def test_lockstep_summary_has_no_periods_and_is_strict_json(tmp_path: Path) -> None:
    s = _summary([], lockstep=True)
    assert s["gnc"]["ticks"] == 0
    assert s["gnc"]["period_s"] == {"count": 0, "mean": None, "p50": None, "p95": None, "p99": None, "max": None}
    path = tmp_path / "s.json"
    write_run_summary(path, s)
    assert "NaN" not in path.read_text()  # JSON has no NaN; null instead


def test_bad_rate_and_foreign_files_are_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        _summary([], rate_hz=0.0)
    p = tmp_path / "other.json"
    p.write_text(json.dumps({"schema": 99}))
    with pytest.raises(ValueError):
        read_run_summary(p)


def test_daemon_writes_its_summary_with_counters_and_mission_state(tmp_path: Path) -> None:
    from uvpilot.service.daemon import Daemon, VehicleContext

    cfg = load_config(ROOT / "config/usv-sitl.yaml")
    vehicle = VehicleContext.build(cfg, load_vessel(cfg.vessel))
    daemon = Daemon([vehicle])
    assert vehicle.stats_path is None
    daemon.write_stats()  # no log directory: nothing to write, no error
    vehicle.stats_path = tmp_path / "x-stats.json"
    vehicle.stats.gnc_steps = 7
    vehicle.stats.loop_periods_s.extend([0.02, 0.03])
    vehicle.stats.gcs_refused = 3

    async def with_endpoint() -> None:
        from uvpilot.mavlink.transport import open_endpoint

        vehicle.gcs_ep = await open_endpoint("udpin:127.0.0.1:0", source_system=1, source_component=1, name="gcs")
        vehicle.gcs_ep.stats.rx_bad = 11
        daemon.write_stats()
        vehicle.gcs_ep.close()

    asyncio.run(with_endpoint())
    s = read_run_summary(tmp_path / "x-stats.json")
    assert s["gnc"]["steps"] == 7 and s["gnc"]["ticks"] == 3
    assert s["gnc"]["period_s"]["max"] == pytest.approx(0.03)
    assert s["gcs"]["refused"] == 3
    assert s["links"]["gcs"]["rx_bad"] == 11 and "autopilot" not in s["links"]
    assert s["mission"] == {"state": mavlink2.MISSION_STATE_NO_MISSION, "state_name": "MISSION_STATE_NO_MISSION",
                            "mode": "HOLD", "items": 0, "current_seq": 0}


def test_histogram_windows_subtract_and_give_percentiles_to_one_bin() -> None:
    from uvpilot.service.run_stats import histogram_difference, histogram_percentiles, period_histogram

    before = [0.02] * 100  # a quiet start
    window = [0.0201] * 97 + [0.025, 0.030, 0.045]  # 100 periods under load
    h_before, h_after = period_histogram(before), period_histogram(before + window)
    assert h_before["counts"] == {"200": 100}  # bin k holds [k, k + 1) * 0.1 ms
    diff = histogram_difference(h_after, h_before)
    assert sum(diff["counts"].values()) == 100
    p50, p99, p100 = histogram_percentiles(diff, [50, 99, 100])
    # 50th of 100 sorted is 20.1 ms (bin 201, centre 20.15 ms); the 99th is 30 ms (bin 300); the max 45 ms
    assert p50 == pytest.approx(0.02015) and p99 == pytest.approx(0.03005) and p100 == pytest.approx(0.04505)
    with pytest.raises(ValueError):
        histogram_difference(h_before, h_after)  # not contained: a different run
    assert all(math.isnan(v) for v in histogram_percentiles(histogram_difference(h_before, h_before), [50]))
