"""What a campaign case is scored on beyond the run's summary, read step by step as it flies.

:class:`CaseProbe` is the ``observe`` of :func:`uvpilot.sitl.inprocess.run_mission`: it sees
each step's plant, pipeline and output after the pipeline's step and keeps

- the time a rate limit held the steering back (where the kind traces it);
- the fault-estimate error: the RMS over the steps the injected fault is active of the law's
  estimate (its diagnostics key, :meth:`CampaignAxes.estimate_key`) less the injected fault in
  the same unit and sense (:meth:`CampaignAxes.true_fault`), for a law that estimates one;
- the first time any detection flag ``DET_<channel>`` of the pipeline's fault telemetry
  (:class:`uvpilot.vehicles.fault_report.FaultReport`) is 1, for a law that has one.

A compiled pipeline that flies the whole run in one call records those readings as columns
instead and hands them to :meth:`CaseProbe.take_columns` after the run; the result is the same.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from uvpilot.vehicles.campaign_case import CampaignAxes, CaseFault

__all__ = ["CaseProbe", "METRIC_COLUMNS"]

#: the metric columns of every row, in order (an error row has NaN, False and its message)
METRIC_COLUMNS = ("error", "survived", "completed", "waypoints_reached", "waypoints_total", "sim_time_s",
                  "xtrack_rms_m", "xtrack_max_m", "saturated_s", "rate_limited_s", "fault_estimate_rms",
                  "detects", "detected", "detect_t_s", "time_to_detect_s", "false_alarm")


class CaseProbe:
    """Reads one run step by step (see the module docstring)."""

    def __init__(self, axes: CampaignAxes, mission: Any, law: str, fault: CaseFault | None) -> None:
        self._axes = axes
        self._fault = fault
        self._key = None if fault is None else axes.estimate_key(mission, law, fault.target)
        self._det_keys: tuple[str, ...] | None = None
        self.plant: Any = None
        self.steps = 0
        self.rate_limited_steps = 0
        self._rate_traced = True
        self._err2 = 0.0
        self._err_n = 0
        self.detect_t_s = math.nan

    def __call__(self, plant: Any, pipeline: Any, out: Any) -> None:
        self.plant = plant
        self.steps += 1
        t_s = plant.t_s
        if self._rate_traced:
            limited = self._axes.rate_limited(plant)
            if limited is None:
                self._rate_traced = False
            elif limited:
                self.rate_limited_steps += 1
        f = self._fault
        if self._key is not None and f is not None and f.start_s <= t_s < f.end_s:
            est = out.diag.get(self._key, math.nan)
            if math.isfinite(est):
                e = est - self._axes.true_fault(plant, f.target)
                self._err2 += e * e
                self._err_n += 1
        if self._det_keys is None:
            self._det_keys = tuple(k for k in pipeline.fault_estimates() if k.startswith("DET_"))
        if self._det_keys and math.isnan(self.detect_t_s):
            flags = pipeline.fault_estimates()
            if any(flags[k] == 1.0 for k in self._det_keys):
                self.detect_t_s = t_s

    def take_columns(self, plant: Any, pipeline: Any, columns: Mapping[str, np.ndarray]) -> None:
        """The same reading from a whole run's columns, one value per step, after the run: ``t_s``, the
        law's diagnostics by key (NaN where a step gave none), ``detected`` (the fault report's any
        ``DET_`` flag after the step) and what the axes read the actuators from
        (:meth:`UsvAxes.rate_limited_column`, :meth:`UsvAxes.true_fault_column`)."""
        self.plant = plant
        t_s = np.asarray(columns["t_s"])
        self.steps = len(t_s)
        limited = self._axes.rate_limited_column(columns)
        self._rate_traced = limited is not None
        self.rate_limited_steps = int(np.count_nonzero(limited)) if limited is not None else 0
        f = self._fault
        if self._key is not None and f is not None:
            if self._key not in columns:
                raise ValueError(f"the run's columns have no {self._key!r}, the law's fault estimate")
            est = np.asarray(columns[self._key])
            use = (f.start_s <= t_s) & (t_s < f.end_s) & np.isfinite(est)
            e = est[use] - self._axes.true_fault_column(plant, f.target, columns)[use]
            self._err_n = int(e.size)
            self._err2 = float(np.cumsum(e * e)[-1]) if e.size else 0.0  # summed in step order, as __call__ does
        self._det_keys = tuple(k for k in pipeline.fault_estimates() if k.startswith("DET_"))
        if self._det_keys:
            hits = np.flatnonzero(np.asarray(columns["detected"]) == 1.0)
            self.detect_t_s = float(t_s[hits[0]]) if hits.size else math.nan

    def result(self, dt_s: float) -> dict[str, Any]:
        """The probe's columns: rate_limited_s, fault_estimate_rms, detects (the law has detection flags),
        detected, detect_t_s, time_to_detect_s, false_alarm (a detection before the fault's onset, or in a
        fault-free case)."""
        f = self._fault
        onset = math.nan if f is None else f.start_s
        detected = not math.isnan(self.detect_t_s)
        early = detected and (f is None or self.detect_t_s < onset)
        return {
            "rate_limited_s": self.rate_limited_steps * dt_s if self._rate_traced else math.nan,
            "fault_estimate_rms": math.sqrt(self._err2 / self._err_n) if self._err_n else math.nan,
            "detects": bool(self._det_keys),
            "detected": detected,
            "detect_t_s": self.detect_t_s,
            "time_to_detect_s": self.detect_t_s - onset if detected and not early else math.nan,
            "false_alarm": early,
        }
