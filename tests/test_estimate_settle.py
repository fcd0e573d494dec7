"""The settled-fault-estimate detector (uvpilot.fdd.estimate_settle) on hand-built estimate sequences.

Every sequence is sampled at dt = 0.1 s; with settle_s = 5 s a window that starts at sample k
has lasted 5 s at sample k + 50, where the detector fires (time 0.1 (k + 50) s).
"""

from __future__ import annotations

import math

import pytest

from uvpilot.fdd.estimate_settle import EstimateSettle, EstimateSettleParams

DT_S = 0.1
PARAMS = EstimateSettleParams(threshold=0.7, settle_s=5.0, band=0.05, rearm_change=0.1)


def _fires(values: list[float], params: EstimateSettleParams = PARAMS) -> list[tuple[int, float]]:
    """(sample index, level) of every firing over ``values``."""
    det = EstimateSettle(params)
    out = []
    for k, v in enumerate(values):
        level, _ = det.step(DT_S, v)
        if level is not None:
            out.append((k, level))
    return out


def test_a_constant_faulty_level_fires_once_after_settle_s() -> None:
    # window from sample 0; 5 s later is sample 50; 30 s of samples, one firing at the level itself
    assert _fires([0.42] * 300) == [(50, pytest.approx(0.42, abs=1e-12))]


@pytest.mark.parametrize("level", [1.0, 0.75, 0.7])
def test_a_healthy_or_mild_estimate_never_fires(level: float) -> None:
    assert _fires([level] * 300) == []  # 0.7 is not below the threshold 0.7


def test_a_ramp_down_fires_settle_s_after_it_stops_moving() -> None:
    # 1.0 for samples 0-39, then a ramp down 0.029 a sample reaching 0.42 at sample 59, then 0.42. Below 0.7
    # from sample 50; while ramping a window restarts every second sample (2 x 0.029 > 0.05). The ramp's last
    # samples within 0.05 of 0.42 are 58 (0.449) and 59: the last window starts at 58 or 59 -> fires at 108
    # or 109; its mean is 0.42 plus at most 0.029/51.
    values = [1.0] * 40 + [1.0 - 0.029 * k for k in range(1, 21)] + [0.42] * 200
    [(k, level)] = _fires(values)
    assert k in (108, 109)
    assert 0.42 - 1e-12 <= level <= 0.42 + 0.029 / 51 + 1e-12


def test_noise_within_the_band_settles_and_beyond_it_does_not() -> None:
    within = [0.42 + (0.02 if k % 2 else -0.02) for k in range(300)]  # spread 0.04 <= 0.05
    [(k, level)] = _fires(within)
    assert k == 50 and level == pytest.approx(0.42, abs=0.02 / 51 + 1e-12)  # 51 samples, 26 low and 25 high
    beyond = [0.42 + (0.03 if k % 2 else -0.03) for k in range(300)]  # spread 0.06 > 0.05: never still
    assert _fires(beyond) == []


def test_it_fires_once_per_settled_level() -> None:
    # 0.42 settles (fires at 50); 0.48 settles at 150 but lies 0.06 from 0.42, within rearm_change 0.1: the
    # same level; 0.25 (0.17 from 0.42) is a new one: it fires settle_s after it began (sample 200 + 50);
    # a recovery to 1.0 is above the threshold: nothing more
    values = [0.42] * 100 + [0.48] * 100 + [0.25] * 100 + [1.0] * 100
    fired = _fires(values)
    assert [k for k, _ in fired] == [50, 250]
    assert [lv for _, lv in fired] == [pytest.approx(0.42), pytest.approx(0.25)]


def test_a_transient_away_and_back_to_the_same_level_fires_nothing_more() -> None:
    # a turn disturbs the estimate for 1 s (to 0.9, above the threshold, then 0.3, 0.12 below the level);
    # it settles back at 0.43 (0.01 from 0.42): no second re-design
    values = [0.42] * 100 + [0.9] * 5 + [0.3] * 5 + [0.43] * 100
    assert [k for k, _ in _fires(values)] == [50]


def test_a_nan_estimate_restarts_the_window() -> None:
    values = [0.42] * 30 + [math.nan] + [0.42] * 100  # 3 s, a gap, then 5 s more from sample 31
    assert [k for k, _ in _fires(values)] == [81]


def test_reset_forgets_the_window_and_the_fired_level() -> None:
    det = EstimateSettle(PARAMS)
    for _ in range(60):
        det.step(DT_S, 0.42)
    assert det.fired_level == pytest.approx(0.42)
    det.reset()
    assert det.fired_level is None and det.window_s == 0.0
    levels = [det.step(DT_S, 0.42)[0] for _ in range(51)]
    assert levels[:50] == [None] * 50 and levels[50] == pytest.approx(0.42)


def test_diagnostics_say_how_long_the_window_is_and_whether_it_is_armed() -> None:
    det = EstimateSettle(PARAMS)
    for _ in range(20):
        _, diag = det.step(DT_S, 0.42)
    assert diag["settle_window_s"] == pytest.approx(1.9) and diag["settle_fired"] == 0.0
    assert math.isnan(diag["settle_level"])
    for _ in range(31):
        _, diag = det.step(DT_S, 0.42)
    assert diag["settle_fired"] == 1.0 and diag["settle_level"] == pytest.approx(0.42)


@pytest.mark.parametrize("kwargs", [{"threshold": 0.0}, {"threshold": 1.2}, {"settle_s": 0.0},
                                    {"settle_s": math.inf}, {"band": -0.1}, {"rearm_change": 0.05},
                                    {"threshold": math.nan}])
def test_bad_parameters_are_refused(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        EstimateSettleParams(**kwargs)


def test_a_bad_time_step_is_refused() -> None:
    with pytest.raises(ValueError, match="dt_s"):
        EstimateSettle(PARAMS).step(0.0, 0.42)
