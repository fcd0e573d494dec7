"""The settled-fault-estimate detector (uvpilot.fdd.estimate_settle) on hand-built estimate sequences.

Every sequence is sampled at dt = 0.1 s; with settle_s = 5 s a window that starts at sample k
has lasted 5 s at sample k + 50, where the detector fires (time 0.1 (k + 50) s).
"""

from __future__ import annotations

import math

import pytest

from uvpilot.fdd.estimate_settle import EstimateSettle, EstimateSettleParams, SettledEffectiveness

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
    # then a recovery to 1.0 (sample 300) settles settle_s later: healthy again, 1
    values = [0.42] * 100 + [0.48] * 100 + [0.25] * 100 + [1.0] * 100
    fired = _fires(values)
    assert [k for k, _ in fired] == [50, 250, 350]
    assert [lv for _, lv in fired] == [pytest.approx(0.42), pytest.approx(0.25), 1.0]


def test_a_recovery_fires_healthy_once_and_the_same_fault_coming_back_fires_again() -> None:
    # 0.5 settles at 50; 0.97 from sample 100 (above the threshold, 0.47 above 0.5) settles at 150: 1 (the
    # healthy design, not the mean 0.97); the fault comes back at 200 and fires again at 250
    values = [0.5] * 100 + [0.97] * 100 + [0.5] * 100 + [0.97] * 30
    assert _fires(values) == [(50, pytest.approx(0.5, abs=1e-12)), (150, 1.0), (250, pytest.approx(0.5, abs=1e-12))]


def test_an_estimate_that_wanders_just_above_the_threshold_is_no_recovery() -> None:
    # a fault at 0.65 (just below 0.7); its estimate then sits at 0.72 for 20 s: above the threshold, but
    # within rearm_change (0.1) of 0.65. At 0.9 (a new window: 0.18 from 0.72) it is 0.25 above: a recovery,
    # settle_s after sample 300
    values = [0.65] * 100 + [0.72] * 200 + [0.9] * 100
    assert _fires(values) == [(50, pytest.approx(0.65, abs=1e-12)), (350, 1.0)]


def test_a_recovery_must_stop_moving_too() -> None:
    noisy = [0.95 + (0.03 if k % 2 else -0.03) for k in range(200)]  # spread 0.06 > band 0.05: never still
    assert [k for k, _ in _fires([0.5] * 100 + noisy)] == [50]


def test_after_a_recovery_the_diagnostics_have_no_faulty_level() -> None:
    det = EstimateSettle(PARAMS)
    for v in [0.5] * 60 + [1.0] * 51:
        fired, diag = det.step(DT_S, v)
    assert fired == 1.0 and diag["settle_fired"] == 1.0 and math.isnan(diag["settle_level"])
    assert det.fired_level is None
    _, diag = det.step(DT_S, 1.0)
    assert diag["settle_window_s"] == 0.0  # healthy and designed so: no window runs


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


# ---------------------------------------------------------------- several channels of one design

def _asks(rows: list[list[float]], params: EstimateSettleParams = PARAMS) -> list[tuple[int, tuple, tuple]]:
    """(sample index, effectiveness to design for, channels changed) of every request over ``rows``."""
    watch = SettledEffectiveness(params, len(rows[0]))
    out = []
    for k, row in enumerate(rows):
        got = watch.step(DT_S, row)
        if got is not None:
            out.append((k, *got))
    return out


def test_one_channel_settling_asks_for_it_alone_and_the_others_stay_healthy() -> None:
    # channel 1 at 0.5 from sample 0: it settles at sample 50, as alone (the test above)
    [(k, lam, changed)] = _asks([[1.0, 0.5, 0.98, 1.0]] * 300)
    assert (k, lam, changed) == (50, (1.0, pytest.approx(0.5, abs=1e-12), 1.0, 1.0), (1,))


def test_losses_that_settle_together_are_one_request_at_the_present_estimates() -> None:
    # channel 0 settles at sample 50; channels 2 and 3 are still moving down then (0.60 and 0.63 at sample 50,
    # their windows restarted by the ramp): designed at those present values, within rearm_change (0.1) of
    # where they then settle (0.55), so their own settling asks for nothing more
    rows = [[0.5, 1.0, max(0.55, 0.85 - 0.005 * k), max(0.55, 0.88 - 0.005 * k)] for k in range(300)]
    [(k, lam, changed)] = _asks(rows)
    assert k == 50 and changed == (0, 2, 3)
    assert lam == (pytest.approx(0.5, abs=1e-12), 1.0, pytest.approx(0.6, abs=1e-12), pytest.approx(0.63, abs=1e-12))


def test_a_second_channel_failing_later_asks_again_and_keeps_the_first_at_its_level() -> None:
    # channel 3 settles at 0.5 (sample 50); channel 0 fails at sample 100 and settles at 0.4 (sample 150)
    rows = [[1.0 if k < 100 else 0.4, 1.0, 1.0, 0.5] for k in range(300)]
    first, second = _asks(rows)
    assert first == (50, (1.0, 1.0, 1.0, pytest.approx(0.5, abs=1e-12)), (3,))
    assert second == (150, (pytest.approx(0.4, abs=1e-12), 1.0, 1.0, pytest.approx(0.5, abs=1e-12)), (0,))


def test_a_channel_that_settles_again_near_its_designed_level_asks_nothing_and_a_worse_one_does() -> None:
    # channel 0 settles at 0.5; a transient (0.3 for 1 s), back at 0.55 (within 0.1 of 0.5): nothing;
    # then down to 0.35, more than 0.1 from the designed 0.5: asked again, at 0.35
    rows = [[0.5], ] * 100 + [[0.3]] * 10 + [[0.55]] * 100 + [[0.35]] * 100
    asks = _asks(rows)
    assert [(k, changed) for k, _, changed in asks] == [(50, (0,)), (110 + 100 + 50, (0,))]
    assert asks[1][1] == (pytest.approx(0.35, abs=1e-12),)


def test_a_channel_that_recovers_asks_for_itself_at_1_and_the_others_keep_their_levels() -> None:
    # channel 1 at 0.5 and channel 3 at 0.6 from sample 0: one request at 50; channel 1 recovers at sample 100
    # (to 0.98): a request at 150 for it alone, at 1; channel 3 stays designed at 0.6
    rows = [[1.0, 0.5 if k < 100 else 0.98, 1.0, 0.6] for k in range(300)]
    first, second = _asks(rows)
    assert first == (50, (1.0, pytest.approx(0.5, abs=1e-12), 1.0, pytest.approx(0.6, abs=1e-12)), (1, 3))
    assert second == (150, (1.0, 1.0, 1.0, pytest.approx(0.6, abs=1e-12)), (1,))


def test_a_channel_taken_along_at_its_present_estimate_recovers_too() -> None:
    # channel 2 is still moving down when channel 0 settles (sample 50): designed at its present 0.6 without
    # having settled itself; it comes back to 1.0 at sample 200: asked for at 1, settle_s later
    rows = [[0.5, 1.0, max(0.55, 0.85 - 0.005 * k) if k < 200 else 1.0, 1.0] for k in range(400)]
    first, second = _asks(rows)
    assert first[0] == 50 and first[2] == (0, 2) and first[1][2] == pytest.approx(0.6, abs=1e-12)
    assert second == (250, (pytest.approx(0.5, abs=1e-12), 1.0, 1.0, 1.0), (2,))


def test_reset_is_the_healthy_design_again_and_a_wrong_row_is_refused() -> None:
    watch = SettledEffectiveness(PARAMS, 2)
    for _ in range(51):
        got = watch.step(DT_S, [0.5, 1.0])
    assert got is not None and watch.designed == (pytest.approx(0.5), 1.0)
    watch.reset()
    assert watch.designed == (1.0, 1.0)
    with pytest.raises(ValueError, match="expected 2 estimates, got 3"):
        watch.step(DT_S, [1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match="n_channels"):
        SettledEffectiveness(PARAMS, 0)
