"""A thinned trace (uvpilot.sitl.trace.ThinnedTrace) keeps one row in ``every`` and the reductions of every
row (ColumnReduction), so a run's summary read from it is the summary of every row it was given."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from uvpilot.sitl.summary import summarise, summarise_quad
from uvpilot.sitl.trace import QUAD_TRACE_COLUMNS, TRACE_COLUMNS, BlockReductions, ColumnReduction, ThinnedTrace, Trace
from uvpilot.vehicles.fixedwing.run_summary import summarise_fixedwing


def _column(rng: np.random.Generator, n: int) -> np.ndarray:
    x = rng.normal(0.0, 3.0, n)
    x[rng.random(n) < 0.1] = np.nan
    x[rng.random(n) < 0.02] = np.inf
    return x


def test_the_reductions_of_a_column_by_hand():
    r = ColumnReduction.of(np.array([1.0, np.nan, -3.0, 2.0, np.nan]))
    assert (r.rows, r.finite, r.finite_sq_sum, r.finite_abs_max) == (5, 3, 14.0, 3.0)
    assert r.finite_rms == math.sqrt(14.0 / 3.0) and r.nansum == 0.0
    assert math.isnan(r.abs_max) and math.isnan(r.max) and math.isnan(r.min)  # numpy's max: NaN with a NaN row
    assert math.isnan(r.last) and r.last_finite == 2.0
    clean = ColumnReduction.of(np.array([1.0, -3.0, 2.0]))
    assert (clean.abs_max, clean.max, clean.min, clean.last) == (3.0, 2.0, -3.0, 2.0)
    empty = ColumnReduction.of(np.zeros(0))
    assert empty.rows == 0 and math.isnan(empty.finite_rms)
    block = BlockReductions.of(np.array([[1.0], [-3.0], [2.0]]))
    assert BlockReductions.empty(1).then(block).column(0) == clean == block.then(BlockReductions.empty(1)).column(0)


@pytest.mark.parametrize("seed", range(5))
def test_reductions_of_blocks_joined_are_each_whole_columns(seed):
    rng = np.random.default_rng(seed)
    rows = np.column_stack([_column(rng, 2000) for _ in range(6)])
    rows[:, 5] = np.nan  # a column with no finite value
    rows[1500:, 4] = np.nan  # and one whose last blocks have none
    cuts = np.sort(rng.choice(np.arange(1, rows.shape[0]), size=int(rng.integers(1, 40)), replace=False))
    joined = BlockReductions.empty(6)
    for block in np.split(rows, cuts):
        joined = joined.then(BlockReductions.of(block))
    for j in range(6):
        got, whole = joined.column(j), ColumnReduction.of(rows[:, j])
        # the sums are added block by block (numpy sums pairwise): equal to their rounding, the rest to the bit
        for name in ("finite_sq_sum", "nansum"):
            assert getattr(got, name) == pytest.approx(getattr(whole, name), rel=1e-12, abs=1e-12), (j, name)
        for f in dataclasses.fields(whole):
            if f.name not in ("finite_sq_sum", "nansum"):
                assert np.array_equal(getattr(got, f.name), getattr(whole, f.name), equal_nan=True), (j, f.name)


@pytest.mark.parametrize("every, block_rows", [(1, 7), (3, 1024), (25, 7), (25, 512), (1000, 64)])
def test_a_thinned_trace_keeps_rows_0_every_2_every_and_reduces_every_row(every, block_rows):
    rng = np.random.default_rng(every * 7 + block_rows)
    names = [n for n, _ in TRACE_COLUMNS]
    rows = np.column_stack([_column(rng, 3001) for _ in names])
    full = Trace(columns=TRACE_COLUMNS)
    full.append_rows(rows)
    by_row, by_block = ThinnedTrace(every, block_rows=block_rows), ThinnedTrace(every, block_rows=block_rows)
    for r in rows[:1500]:
        by_row.append(dict(zip(names, r)))
    by_row.append_rows(rows[1500:2200])  # rows one at a time, then a block, then one at a time again
    for r in rows[2200:]:
        by_row.append(dict(zip(names, r)))
    for a, b in ((0, 37), (37, 1600), (1600, 1601), (1601, 3001)):
        by_block.append_rows(rows[a:b])
    for thin in (by_row, by_block):
        assert len(thin) == len(range(0, 3001, every)) and thin.rows_seen == 3001
        for name in names:
            assert np.array_equal(thin.column(name), full.column(name)[::every], equal_nan=True), name
            got, want = thin.reduction(name), full.reduction(name)
            assert got.rows == want.rows and got.finite == want.finite
            assert got.finite_sq_sum == pytest.approx(want.finite_sq_sum, rel=1e-12)
            assert np.array_equal([got.abs_max, got.max, got.min, got.last, got.last_finite, got.finite_abs_max],
                                  [want.abs_max, want.max, want.min, want.last, want.last_finite, want.finite_abs_max],
                                  equal_nan=True), name


def test_a_thinned_trace_refuses_rows_of_the_wrong_width_and_a_bad_period():
    with pytest.raises(ValueError, match="every and block_rows must be >= 1"):
        ThinnedTrace(0)
    with pytest.raises(ValueError, match=r"rows must have shape \(n, "):
        ThinnedTrace(5).append_rows(np.zeros((3, 2)))


def test_a_thinned_trace_writes_its_kept_rows_as_csv(tmp_path):
    names = [n for n, _ in TRACE_COLUMNS]
    rows = np.arange(10 * len(names), dtype=float).reshape(10, len(names))
    thin = ThinnedTrace(4, block_rows=3)
    for r in rows:
        thin.append(dict(zip(names, r)))
    thin.write_csv(tmp_path / "t.csv")
    back = Trace.read_csv(tmp_path / "t.csv")
    assert np.array_equal(np.column_stack([back.column(n) for n in names]), rows[[0, 4, 8]])


def _kind_rows(columns, n: int, seed: int, dt_s: float, flag: str, **shaped) -> np.ndarray:
    """Rows of a kind's trace: random values with NaN and inf, the time column every ``dt_s``, the saturation
    column ``flag`` 0 or 1, and each column named in ``shaped`` made by its function of (rng, n)."""
    rng = np.random.default_rng(seed)
    names = [name for name, _ in columns]
    rows = np.column_stack([_column(rng, n) for _ in names])
    rows[:, names.index("t_s")] = np.arange(n) * dt_s
    rows[:, names.index(flag)] = rng.random(n) < 0.3
    for name, make in shaped.items():
        rows[:, names.index(name)] = make(rng, n)
    return rows


def _traces(columns, rows: np.ndarray, every: int) -> tuple[Trace, ThinnedTrace]:
    full, thin = Trace(columns=columns), ThinnedTrace(every, columns, block_rows=100)
    full.append_rows(rows)
    thin.append_rows(rows)
    return full, thin


def _same_summary(a, b) -> None:
    da, db = a.as_dict(), b.as_dict()
    assert da.keys() == db.keys()
    for k in da:
        if isinstance(da[k], float):
            assert db[k] == pytest.approx(da[k], rel=1e-12, nan_ok=True), k
        else:
            assert db[k] == da[k], k


def test_each_kinds_summary_of_a_thinned_trace_is_the_summary_of_every_row():
    from uvpilot.vehicles.fixedwing.kind import FixedWingKind

    kw = dict(completed=True, reached=3, total=4, dt_s=0.02, wall_time_s=1.0)
    full, thin = _traces(TRACE_COLUMNS, _kind_rows(TRACE_COLUMNS, 2345, 1, 0.02, "rudder_saturated"), 25)
    _same_summary(summarise(full, **kw), summarise(thin, **kw))
    assert summarise(full, **kw).rudder_saturated_s > 0.0
    full, thin = _traces(QUAD_TRACE_COLUMNS, _kind_rows(QUAD_TRACE_COLUMNS, 2345, 2, 0.01, "motor_saturated"), 10)
    _same_summary(summarise_quad(full, **kw), summarise_quad(thin, **kw))
    fw_columns = FixedWingKind().trace_columns()
    # up_m finite (the altitude error is over every row), phi_rad a bank angle
    fw_rows = _kind_rows(fw_columns, 2345, 3, 0.02, "surface_saturated",
                         up_m=lambda rng, n: 300.0 + rng.normal(0.0, 5.0, n),
                         phi_rad=lambda rng, n: rng.normal(0.0, 0.3, n))
    full, thin = _traces(fw_columns, fw_rows, 50)
    fkw = dict(kw, altitude_m=300.0)
    _same_summary(summarise_fixedwing(full, **fkw), summarise_fixedwing(thin, **fkw))
    assert summarise_fixedwing(thin, **fkw).altitude_error_max_m == float(np.max(np.abs(full.column("up_m") - 300.0)))
