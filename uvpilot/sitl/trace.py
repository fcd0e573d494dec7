"""A preallocated table of GNC and truth signals, one row per control step, written as CSV."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

import numpy as np

from uvpilot.errors import MissionError
from uvpilot.loading.files import read_text

__all__ = ["Trace", "TRACE_COLUMNS", "QUAD_TRACE_COLUMNS", "decision_columns", "quad_decision_columns"]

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
