"""The daemon's machine-readable run summary: loop timing, link counters, mission state.

Pure except for :func:`write_run_summary` / :func:`read_run_summary`, which only
touch the file they are given. The daemon writes ``<log_dir>/<stamp>-stats.json`` at
shutdown and on SIGUSR1 (see docs/mavlink.md, "Hostile input"); tests and
``benchmarks/bench_daemon.py`` read it back.

The file is one JSON object::

    {"schema": 1, "rate_hz": 50.0, "lockstep": false, "uptime_s": ...,
     "gnc": {"steps": ..., "deadline_misses": ..., "ticks": ...,
             "period_s": {"count", "mean", "p50", "p95", "p99", "max"},
             "period_histogram": {"bin_s": 0.0001, "counts": {"<bin>": n, ...}}},
     "gcs": {"messages": ..., "commands": ..., "rejected": ..., "refused": ...},
     "autopilot_losses": ...,
     "links": {"gcs": {"rx_packets", "rx_bad", "rx_unknown", "rx_overflow",
                       "tx_packets", "tx_dropped", "tx_bytes"}, "autopilot": {...}},
     "mission": {"state": ..., "state_name": ..., "mode": ..., "items": ..., "current_seq": ...}}

Statistics of an empty sample (lockstep, or a run too short for one period) are
``null``: JSON has no NaN.

The histogram (bin ``k`` holds periods in ``[k, k + 1) * bin_s``) makes windows
measurable: two summaries taken with SIGUSR1 before and after some event subtract
(:func:`histogram_difference`) to the periods between them, whose percentiles
:func:`histogram_percentiles` gives to within one bin (0.1 ms).

Building a summary costs about 20 ms per 100 000 periods (numpy sort), which the
daemon spends on its event loop.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from uvpilot.mavlink.transport import EndpointStats

__all__ = [
    "SCHEMA_VERSION",
    "LoopPeriodStats",
    "HISTOGRAM_BIN_S",
    "period_histogram",
    "histogram_difference",
    "histogram_percentiles",
    "link_counters",
    "build_run_summary",
    "write_run_summary",
    "read_run_summary",
]

SCHEMA_VERSION = 1
#: width of a loop-period histogram bin, s
HISTOGRAM_BIN_S = 1e-4


@dataclass(frozen=True)
class LoopPeriodStats:
    """Order statistics of the measured GNC loop periods, seconds (NaN when there are none)."""

    count: int
    mean: float
    p50: float
    p95: float
    p99: float
    max: float

    @classmethod
    def from_periods(cls, periods_s: Sequence[float]) -> "LoopPeriodStats":
        """Percentiles by numpy's default linear interpolation between order statistics.

        Raises
        ------
        ValueError
            If a period is negative or not finite (a clock error, not a slow loop).
        """
        a = np.asarray(periods_s, dtype=float)
        if a.size == 0:
            return cls(0, math.nan, math.nan, math.nan, math.nan, math.nan)
        if not np.isfinite(a).all() or np.any(a < 0):
            raise ValueError("loop periods must be finite and >= 0 s")
        p50, p95, p99 = np.percentile(a, [50.0, 95.0, 99.0])
        return cls(int(a.size), float(a.mean()), float(p50), float(p95), float(p99), float(a.max()))

    def as_json(self) -> dict[str, float | int | None]:
        return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in asdict(self).items()}


def period_histogram(periods_s: Sequence[float], bin_s: float = HISTOGRAM_BIN_S) -> dict[str, Any]:
    """Sparse histogram of periods: ``{"bin_s": w, "counts": {str(k): n}}``, bin k = floor(period / w)."""
    if not bin_s > 0:
        raise ValueError(f"bin_s must be > 0, got {bin_s}")
    a = np.asarray(periods_s, dtype=float)
    if a.size and (not np.isfinite(a).all() or np.any(a < 0)):
        raise ValueError("loop periods must be finite and >= 0 s")
    # a millionth of a bin of slack: 0.045 / 1e-4 is 449.999... in binary, and belongs in bin 450
    bins, counts = np.unique(np.floor(a / bin_s + 1e-6).astype(np.int64), return_counts=True)
    return {"bin_s": float(bin_s), "counts": {str(int(b)): int(c) for b, c in zip(bins, counts)}}


def histogram_difference(after: Mapping[str, Any], before: Mapping[str, Any]) -> dict[str, Any]:
    """The periods added between two histograms of the same run (``after`` minus ``before``).

    Raises
    ------
    ValueError
        If the bin widths differ or ``before`` is not contained in ``after``.
    """
    if after["bin_s"] != before["bin_s"]:
        raise ValueError("histograms with different bin widths")
    out = dict(after["counts"])
    for k, n in before["counts"].items():
        left = out.get(k, 0) - n
        if left < 0:
            raise ValueError(f"bin {k}: 'before' has more periods than 'after'; not the same run")
        if left:
            out[k] = left
        else:
            out.pop(k, None)
    return {"bin_s": after["bin_s"], "counts": out}


def histogram_percentiles(hist: Mapping[str, Any], qs: Sequence[float]) -> list[float]:
    """Percentile q = the centre of the first bin whose cumulative count reaches q % of all (NaN if empty)."""
    w = float(hist["bin_s"])
    items = sorted((int(k), int(n)) for k, n in hist["counts"].items())
    total = sum(n for _, n in items)
    if total == 0:
        return [math.nan for _ in qs]
    bins = np.array([k for k, _ in items], dtype=float)
    cum = np.cumsum([n for _, n in items])
    out = []
    for q in qs:
        if not 0 <= q <= 100:
            raise ValueError(f"percentile {q} outside [0, 100]")
        i = int(np.searchsorted(cum, max(1.0, q / 100.0 * total) - 1e-9))
        out.append(float((bins[i] + 0.5) * w))
    return out


def link_counters(stats: EndpointStats, tx_bytes: int) -> dict[str, int]:
    """One link's counters; ``tx_bytes`` is what the endpoint's MAVLink instance packed."""
    out = {k: int(v) for k, v in asdict(stats).items()}
    out["tx_bytes"] = int(tx_bytes)
    return out


def build_run_summary(
    *,
    rate_hz: float,
    lockstep: bool,
    uptime_s: float,
    gnc_steps: int,
    deadline_misses: int,
    loop_periods_s: Sequence[float],
    gcs_messages: int,
    gcs_commands: int,
    gcs_rejected: int,
    gcs_refused: int,
    autopilot_losses: int,
    links: Mapping[str, Mapping[str, int]],
    mission: Mapping[str, Any],
) -> dict[str, Any]:
    """The summary object (module docstring); ``gnc.ticks`` is periods + 1 when the timer ran.

    Parameters
    ----------
    rate_hz:
        Nominal GNC rate; the timer's nominal period is 1 / rate_hz.
    uptime_s:
        Wall time from the daemon's start to this summary.
    gcs_messages:
        Messages from ground stations that reached the daemon's handler.
    gcs_rejected:
        Of those, dropped because a value could not be used (the handler raised).
    gcs_refused:
        Commands answered with a COMMAND_ACK other than MAV_RESULT_ACCEPTED.
    links:
        Per link, the counters of :func:`link_counters`.
    mission:
        Mission state at the time of the summary.
    """
    if not rate_hz > 0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    periods = LoopPeriodStats.from_periods(loop_periods_s)
    return {
        "schema": SCHEMA_VERSION,
        "rate_hz": float(rate_hz),
        "lockstep": bool(lockstep),
        "uptime_s": float(uptime_s),
        "gnc": {
            "steps": int(gnc_steps),
            "deadline_misses": int(deadline_misses),
            "ticks": periods.count + 1 if periods.count else 0,
            "period_s": periods.as_json(),
            "period_histogram": period_histogram(loop_periods_s),
        },
        "gcs": {"messages": int(gcs_messages), "commands": int(gcs_commands),
                "rejected": int(gcs_rejected), "refused": int(gcs_refused)},
        "autopilot_losses": int(autopilot_losses),
        "links": {name: dict(c) for name, c in links.items()},
        "mission": dict(mission),
    }


def write_run_summary(path: str | Path, summary: Mapping[str, Any]) -> None:
    """Write atomically (a reader never sees half a file): temporary file, then rename."""
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    os.replace(tmp, p)


def read_run_summary(path: str | Path) -> dict[str, Any]:
    """Read a summary back.

    Raises
    ------
    ValueError
        If the file is not a summary of this schema.
    """
    data = json.loads(Path(path).read_text())
    if not isinstance(data, dict) or data.get("schema") != SCHEMA_VERSION:
        raise ValueError(f"{path}: not a uvpilot run summary (schema {SCHEMA_VERSION})")
    return data
