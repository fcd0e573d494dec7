"""A preallocated table of GNC and truth signals, one row per control step, written as CSV."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["Trace", "TRACE_COLUMNS", "decision_columns"]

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


def decision_columns(command: Any, guidance: Any | None, tau_r_nm: float = math.nan) -> dict[str, float]:
    """The GNC's side of a row: demands, and the guidance's signals while a route is flown."""
    row = {"steering_cmd": command.steering, "throttle_cmd": command.throttle, "tau_r_nm": tau_r_nm}
    if guidance is not None and not guidance.finished:
        g = guidance
        row.update({
            "psi_d_rad": g.heading_cmd_rad, "xtrack_m": g.xtrack_m, "gamma_rad": g.path_angle_rad,
            "lookahead_m": g.lookahead_m, "beta_hat_rad": g.sideslip_est_rad,
            "target_index": float(g.target_index),
        })
    return row


class Trace:
    """Columns are numpy arrays grown by doubling (amortised O(1) append, no vstack)."""

    def __init__(self, capacity: int = 1024) -> None:
        self.names = tuple(n for n, _ in TRACE_COLUMNS)
        self._data = np.full((max(16, capacity), len(self.names)), np.nan)
        self._n = 0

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
        with Path(path).open(newline="") as fh:
            rows = list(csv.reader(fh))
        header, body = rows[0], rows[1:]
        tr = Trace(len(body) + 1)
        for row in body:
            tr.append({h: (float(x) if x != "" else math.nan) for h, x in zip(header, row)})
        return tr
