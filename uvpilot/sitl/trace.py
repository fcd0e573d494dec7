"""A preallocated table of GNC and truth signals, one row per control step, written as CSV.

:class:`Trace` keeps every row; :class:`ThinnedTrace` keeps one row in ``every`` (a long fleet run's, whose
full table would not fit in memory) and, like a :class:`Trace`, the reductions of every row that a run's
summary reads (:class:`ColumnReduction`).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvpilot.errors import MissionError
from uvpilot.loading.files import read_text

__all__ = ["Trace", "ThinnedTrace", "ColumnReduction", "BlockReductions", "TRACE_COLUMNS", "QUAD_TRACE_COLUMNS",
           "decision_columns", "quad_decision_columns"]

#: (name, meaning) - the CSV header is the names
TRACE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "time since boot, s"),
    ("north_m", "true north position, m"),
    ("east_m", "true east position, m"),
    ("psi_rad", "true heading, rad"),
    ("u_mps", "true surge (ground, body x), m/s"),
    ("v_mps", "true sway (ground, body y), m/s"),
    ("r_rad_s", "true yaw rate, rad/s"),
    ("crab_rad", "true crab angle atan2(v, u), rad"),
    ("psi_d_rad", "heading command, rad"),
    ("xtrack_m", "cross-track error (15), m"),
    ("gamma_rad", "path angle (14), rad"),
    ("lookahead_m", "lookahead distance, m"),
    ("beta_hat_rad", "sideslip estimate, rad"),
    ("target_index", "route index of the waypoint being flown to"),
    ("steering_cmd", "normalised steering demand"),
    ("throttle_cmd", "normalised throttle demand"),
    ("rudder", "steering actuator output (rad or N)"),
    ("rudder_saturated", "1 when the steering actuator is at its limit"),
    ("thrust_n", "propulsion output, N"),
    ("tau_r_nm", "commanded yaw moment, N m"),
)


#: the columns of a quadrotor run (``uvpilot sim`` of a quadrotor mission, its SITL truth)
QUAD_TRACE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t_s", "time since boot, s"),
    ("north_m", "true north position, m"),
    ("east_m", "true east position, m"),
    ("up_m", "true altitude above home, m"),
    ("vn_mps", "true north velocity, m/s"),
    ("ve_mps", "true east velocity, m/s"),
    ("vu_mps", "true climb rate, m/s"),
    ("roll_rad", "true roll (NED/FRD), rad"),
    ("pitch_rad", "true pitch (NED/FRD), rad"),
    ("psi_rad", "true heading, rad"),
    ("north_ref_m", "reference (carrot) north, m"),
    ("east_ref_m", "reference (carrot) east, m"),
    ("up_ref_m", "reference (carrot) altitude, m"),
    ("psi_d_rad", "heading reference, rad"),
    ("xtrack_m", "horizontal cross-track error from the leg (15), m"),
    ("alt_error_m", "altitude minus the leg's at the vehicle's projection, m"),
    ("wp_dist_m", "distance to the point being flown to, m"),
    ("lookahead_m", "distance from the vehicle to the carrot, m"),
    ("target_index", "route index of the point being flown to"),
    ("cmd_front", "normalised demand of the front motor"),
    ("cmd_rear", "normalised demand of the rear motor"),
    ("cmd_left", "normalised demand of the left motor"),
    ("cmd_right", "normalised demand of the right motor"),
    ("pwm_front", "applied PWM of the front motor"),
    ("pwm_rear", "applied PWM of the rear motor"),
    ("pwm_left", "applied PWM of the left motor"),
    ("pwm_right", "applied PWM of the right motor"),
    ("thrust_front_n", "delivered thrust of the front motor, N"),
    ("thrust_rear_n", "delivered thrust of the rear motor, N"),
    ("thrust_left_n", "delivered thrust of the left motor, N"),
    ("thrust_right_n", "delivered thrust of the right motor, N"),
    ("motor_saturated", "1 when a motor's PWM is at its amplitude or rate limit"),
    ("mass_kg", "total mass, kg"),
    ("effectiveness", "battery thrust effectiveness"),
)


def quad_decision_columns(out: Any) -> dict[str, float]:
    """A quadrotor GNC's side of a row (a :class:`uvpilot.vehicles.quadrotor.pipeline.QuadGncOutput`)."""
    c = out.command
    row = {"cmd_front": c.front, "cmd_rear": c.rear, "cmd_left": c.left, "cmd_right": c.right}
    ref = out.reference_neu
    if out.guidance is not None:
        g = out.guidance
        row.update({
            "north_ref_m": float(ref[0]), "east_ref_m": float(ref[1]), "up_ref_m": float(ref[2]),
            "psi_d_rad": g.heading_cmd_rad, "xtrack_m": g.xtrack_m, "alt_error_m": out.vertical_error_m,
            "wp_dist_m": g.wp_dist_m, "lookahead_m": g.lookahead_m, "target_index": float(g.target_index),
        })
    return row


def decision_columns(command: Any, guidance: Any | None, tau_r_nm: float = math.nan) -> dict[str, float]:
    """The GNC's side of a row: demands, and the guidance's signals while a route is flown.

    A quadrotor's :class:`MotorCommand` has no steering or throttle: those are NaN.
    """
    row = {"steering_cmd": getattr(command, "steering", math.nan), "throttle_cmd": getattr(command, "throttle", math.nan),
           "tau_r_nm": tau_r_nm}
    if guidance is not None and not guidance.finished:
        g = guidance
        row.update({
            "psi_d_rad": g.heading_cmd_rad, "xtrack_m": g.xtrack_m, "gamma_rad": g.path_angle_rad,
            "lookahead_m": g.lookahead_m, "beta_hat_rad": g.sideslip_est_rad,
            "target_index": float(g.target_index),
        })
    return row


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class ColumnReduction:
    """One column's reductions over every row a run recorded: what a run's summary reads.

    ``rows`` and ``finite`` count the rows and the finite values; ``finite_sq_sum`` and ``finite_abs_max`` are
    over the finite values (NaN: none); ``abs_max``, ``max`` and ``min`` over every row, NaN when any row is
    (numpy's ``max``); ``nansum`` the sum of the non-NaN values; ``last`` the last row's value and
    ``last_finite`` the last finite one (NaN: none).
    """

    rows: int
    finite: int
    finite_sq_sum: float
    finite_abs_max: float
    abs_max: float
    max: float
    min: float
    nansum: float
    last: float
    last_finite: float

    @property
    def finite_rms(self) -> float:
        """The RMS of the finite values (NaN: none)."""
        return math.sqrt(self.finite_sq_sum / self.finite) if self.finite else math.nan

    @classmethod
    def of(cls, values: np.ndarray) -> "ColumnReduction":
        """The reductions of ``values``, each as numpy computes it on the whole column (the RMS's sum of squares
        is ``np.sum(x * x)``, so ``finite_rms`` is ``sqrt(mean(x * x))`` to the bit)."""
        col = np.asarray(values, dtype=float)
        x = col[np.isfinite(col)]
        if not col.size:
            return cls(0, 0, 0.0, math.nan, math.nan, math.nan, math.nan, 0.0, math.nan, math.nan)
        return cls(rows=int(col.size), finite=int(x.size), finite_sq_sum=float(np.sum(x * x)),
                   finite_abs_max=float(np.max(np.abs(x))) if x.size else math.nan,
                   abs_max=float(np.max(np.abs(col))), max=float(np.max(col)), min=float(np.min(col)),
                   nansum=float(np.nansum(col)), last=float(col[-1]),
                   last_finite=float(x[-1]) if x.size else math.nan)


class BlockReductions:
    """The reductions of every column of a block of rows (shape (n, columns)), as arrays over the columns:
    what :class:`ColumnReduction` holds for one column, computed for all at once, and joined block after block
    (:meth:`then`) as the rows of a long run arrive."""

    def __init__(self, rows: int, finite: np.ndarray, finite_sq_sum: np.ndarray, finite_abs_max: np.ndarray,
                 abs_max: np.ndarray, max_: np.ndarray, min_: np.ndarray, nansum: np.ndarray, last: np.ndarray,
                 last_finite: np.ndarray) -> None:
        self.rows = rows
        self.finite, self.finite_sq_sum, self.finite_abs_max = finite, finite_sq_sum, finite_abs_max
        self.abs_max, self.max, self.min, self.nansum = abs_max, max_, min_, nansum
        self.last, self.last_finite = last, last_finite

    @classmethod
    def empty(cls, n_columns: int) -> "BlockReductions":
        nan = np.full(n_columns, np.nan)
        zero = np.zeros(n_columns)
        return cls(0, np.zeros(n_columns, dtype=np.int64), zero, nan, nan, nan, nan, zero, nan, nan)

    @classmethod
    def of(cls, block: np.ndarray) -> "BlockReductions":
        """The reductions of each column of ``block`` (at least one row)."""
        x = np.asarray(block, dtype=float)
        n = x.shape[0]
        fin = np.isfinite(x)
        counts = fin.sum(axis=0)
        has = counts > 0
        ax = np.abs(x)
        last_at = n - 1 - np.argmax(fin[::-1], axis=0)  # each column's last finite row (0 where none)
        return cls(rows=n, finite=counts, finite_sq_sum=np.where(fin, x * x, 0.0).sum(axis=0),
                   finite_abs_max=np.where(has, np.where(fin, ax, -np.inf).max(axis=0), np.nan),
                   abs_max=ax.max(axis=0), max_=x.max(axis=0), min_=x.min(axis=0), nansum=np.nansum(x, axis=0),
                   last=x[-1].copy(), last_finite=np.where(has, x[last_at, np.arange(x.shape[1])], np.nan))

    def then(self, later: "BlockReductions") -> "BlockReductions":
        """The reductions of these rows followed by ``later``'s (sums add: an RMS over blocks agrees with the
        whole column's to the rounding of its sum; the maxima propagate NaN as numpy's do)."""
        if not later.rows:
            return self
        if not self.rows:
            return later
        return BlockReductions(
            rows=self.rows + later.rows, finite=self.finite + later.finite,
            finite_sq_sum=self.finite_sq_sum + later.finite_sq_sum,
            finite_abs_max=np.fmax(self.finite_abs_max, later.finite_abs_max),
            abs_max=np.maximum(self.abs_max, later.abs_max), max_=np.maximum(self.max, later.max),
            min_=np.minimum(self.min, later.min), nansum=self.nansum + later.nansum, last=later.last,
            last_finite=np.where(later.finite > 0, later.last_finite, self.last_finite))

    def column(self, j: int) -> ColumnReduction:
        """Column ``j``'s reductions."""
        return ColumnReduction(
            rows=self.rows, finite=int(self.finite[j]), finite_sq_sum=float(self.finite_sq_sum[j]),
            finite_abs_max=float(self.finite_abs_max[j]), abs_max=float(self.abs_max[j]), max=float(self.max[j]),
            min=float(self.min[j]), nansum=float(self.nansum[j]), last=float(self.last[j]),
            last_finite=float(self.last_finite[j]))


class Trace:
    """Columns are numpy arrays grown by doubling (amortised O(1) append, no vstack)."""

    def __init__(self, capacity: int = 1024, columns: tuple[tuple[str, str], ...] = TRACE_COLUMNS) -> None:
        self.names = tuple(n for n, _ in columns)
        self._data = np.full((max(16, capacity), len(self.names)), np.nan)
        self._n = 0

    @classmethod
    def over(cls, rows: np.ndarray, n: int, columns: tuple[tuple[str, str], ...] = TRACE_COLUMNS) -> "Trace":
        """A trace whose first ``n`` rows are ``rows`` (shape (capacity, columns), written by a compiled
        run), taken as they are: no copy; later appends go on after them."""
        if rows.ndim != 2 or rows.shape[1] != len(columns) or not 0 <= n <= rows.shape[0]:
            raise ValueError(f"rows must have shape (>= {n}, {len(columns)}), got {rows.shape}")
        trace = cls.__new__(cls)
        trace.names = tuple(name for name, _ in columns)
        trace._data = rows
        trace._n = n
        return trace

    def __len__(self) -> int:
        return self._n

    def append(self, row: dict[str, float]) -> None:
        if self._n == self._data.shape[0]:
            grown = np.full((2 * self._data.shape[0], len(self.names)), np.nan)
            grown[: self._n] = self._data[: self._n]
            self._data = grown
        r = self._data[self._n]
        for j, name in enumerate(self.names):
            r[j] = row.get(name, math.nan)
        self._n += 1

    def append_rows(self, rows: np.ndarray) -> None:
        """Append a block of rows whose columns are :attr:`names` in order (a compiled run's rows)."""
        block = np.asarray(rows, dtype=float)
        if block.ndim != 2 or block.shape[1] != len(self.names):
            raise ValueError(f"rows must have shape (n, {len(self.names)}), got {block.shape}")
        need = self._n + block.shape[0]
        if need > self._data.shape[0]:
            grown = np.full((max(need, 2 * self._data.shape[0]), len(self.names)), np.nan)
            grown[: self._n] = self._data[: self._n]
            self._data = grown
        self._data[self._n:need] = block
        self._n = need

    def reduction(self, name: str) -> ColumnReduction:
        """Column ``name``'s reductions over every row (what a run's summary reads)."""
        return ColumnReduction.of(self.column(name))

    @property
    def has_altitude(self) -> bool:
        return "up_m" in self.names

    def column(self, name: str) -> np.ndarray:
        return self._data[: self._n, self.names.index(name)]

    def write_csv(self, path: str | Path) -> None:
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = p.with_suffix(p.suffix + ".tmp")
        with tmp.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(self.names)
            for row in self._data[: self._n]:
                w.writerow(["" if math.isnan(x) else repr(float(x)) for x in row])
        tmp.replace(p)

    @staticmethod
    def read_csv(path: str | Path) -> "Trace":
        """A trace written by :meth:`write_csv`: a boat's or a quadrotor's columns, another kind's as the file has them.

        Raises MissionError naming the file (and the line) for a file that is empty, not
        UTF-8 text, not a GNC table (no ``t_s``, ``north_m``, ``east_m`` columns) or holds a
        cell that is not a number.
        """
        text = read_text(path, max_bytes=None)  # a log is as long as its run
        rows = list(csv.reader(io.StringIO(text)))
        if not rows or not rows[0]:
            raise MissionError("the file is empty; expected a GNC CSV log (uvpilot sim --log)", file=str(path))
        header, body = rows[0], rows[1:]
        missing = [c for c in ("t_s", "north_m", "east_m") if c not in header]
        if missing:
            raise MissionError(f"not a uvpilot GNC CSV log: no {', '.join(missing)} column; its header is "
                               f"{len(header)} columns starting {header[:3]}", file=str(path), line=1)
        quad = tuple(n for n, _ in QUAD_TRACE_COLUMNS)
        if tuple(header) == quad:
            columns = QUAD_TRACE_COLUMNS
        elif set(header) <= {n for n, _ in TRACE_COLUMNS}:
            columns = TRACE_COLUMNS
        else:  # another kind's table (a fixed-wing's): the file's own columns
            columns = tuple((h, "") for h in header)
        tr = Trace(len(body) + 1, columns)
        for line, row in enumerate(body, start=2):
            try:
                tr.append({h: (float(x) if x != "" else math.nan) for h, x in zip(header, row)})
            except ValueError:
                bad = next(x for x in row if x != "" and not _is_float(x))
                raise MissionError(f"expected numbers, got {bad[:40]!r}", file=str(path), line=line) from None
        if not len(tr):
            raise MissionError("the log has a header but no rows", file=str(path))
        return tr


class ThinnedTrace(Trace):
    """A trace that keeps one row in ``every`` (rows 0, every, 2 every, ... of the run) and the reductions of
    every row (:meth:`reduction`), so a long run's summary is the same as with every row kept (its RMS to the
    rounding of the sum) in ``1 / every`` of the memory.

    Rows come one at a time (:meth:`append`) or in blocks (:meth:`append_rows`) and are reduced ``block_rows``
    at a time (the block is made at the first single row); :meth:`column` and the CSV are the kept rows, room
    for ``capacity`` of them made at once (more grow it by doubling).
    """

    def __init__(self, every: int, columns: tuple[tuple[str, str], ...] = TRACE_COLUMNS,
                 block_rows: int = 1024, capacity: int = 16) -> None:
        if every < 1 or block_rows < 1:
            raise ValueError(f"every and block_rows must be >= 1, got {every!r}, {block_rows!r}")
        super().__init__(capacity, columns)
        self.every = int(every)
        self.rows_seen = 0
        self._block_rows = int(block_rows)
        self._block: np.ndarray | None = None
        self._in_block = 0
        self._reductions = BlockReductions.empty(len(self.names))

    def append(self, row: dict[str, float]) -> None:
        if self._block is None:
            self._block = np.full((self._block_rows, len(self.names)), np.nan)
        r = self._block[self._in_block]
        for j, name in enumerate(self.names):
            r[j] = row.get(name, math.nan)
        self._in_block += 1
        if self._in_block == self._block.shape[0]:
            self._flush()

    def append_rows(self, rows: np.ndarray) -> None:
        block = np.asarray(rows, dtype=float)
        if block.ndim != 2 or block.shape[1] != len(self.names):
            raise ValueError(f"rows must have shape (n, {len(self.names)}), got {block.shape}")
        self._flush()
        self._take(block)

    def _flush(self) -> None:
        if self._in_block:
            assert self._block is not None
            self._take(self._block[:self._in_block])
            self._in_block = 0

    def _take(self, block: np.ndarray) -> None:
        if not block.shape[0]:
            return
        first = (-self.rows_seen) % self.every  # the block's first row that is a multiple of every in the run
        Trace.append_rows(self, block[first::self.every])
        self._reductions = self._reductions.then(BlockReductions.of(block))
        self.rows_seen += block.shape[0]

    def __len__(self) -> int:
        self._flush()
        return self._n

    def column(self, name: str) -> np.ndarray:
        self._flush()
        return super().column(name)

    def reduction(self, name: str) -> ColumnReduction:
        self._flush()
        return self._reductions.column(self.names.index(name))

    def write_csv(self, path: str | Path) -> None:
        self._flush()
        super().write_csv(path)
