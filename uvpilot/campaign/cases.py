"""A campaign's axes expanded into its cases, in one deterministic order.

The order, outermost first: each ``faults:`` entry in file order (a fault-free campaign
has one fault-free entry), its targets, sizes and onsets; the current's speeds and
directions; the wave alternatives; the start states; the seeds; the samples; and the
laws innermost, so consecutive cases fly the same world with each law in turn and every
law meets exactly the same faults. Grid axes take each of their values; the random axes of
a grid point are drawn once per sample (the same draw for every law) from
``numpy.random.default_rng(sample_seed)``, in this order, so the list is the same on every
machine and for every prefix (``--cases N`` is the first N).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from uvpilot.campaign.spec import Axis, CampaignSpec, Case, FaultAxes, Grid, Uniform
from uvpilot.schema_fields import degrees_of
from uvpilot.vehicles.campaign_case import CaseFault, CaseSettings

__all__ = ["expand", "case_id", "PARAM_COLUMNS"]

#: the parameter columns of every row, in order
PARAM_COLUMNS = ("case_index", "case_id", "law", "fault_kind", "fault_target", "fault_value", "fault_start_s",
                 "fault_end_s", "current_speed_mps", "current_direction_deg", "waves", "start", "seed", "sample")


def case_id(params: dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of the case's parameters (floats by ``repr``: the exact double)."""
    text = json.dumps({k: (repr(v) if isinstance(v, float) else v) for k, v in sorted(params.items())})
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _grid(axis: Axis | None) -> tuple[Any, ...]:
    """The values a grid point takes on ``axis``: its values, or a placeholder a sample replaces."""
    if axis is None:
        return (None,)
    return axis.values if isinstance(axis, Grid) else (axis,)


def _draw(v: Any, rng: np.random.Generator) -> Any:
    return float(rng.uniform(v.low, v.high)) if isinstance(v, Uniform) else v


def _fault_points(spec: CampaignSpec) -> Iterator[tuple[FaultAxes | None, str | None, Any, Any]]:
    if not spec.faults:
        yield None, None, None, None
        return
    for fa in spec.faults:
        for target, value, start in itertools.product(fa.targets, _grid(fa.value), _grid(fa.start_s)):
            yield fa, target, value, start


def expand(spec: CampaignSpec) -> list[Case]:
    """Every case of ``spec``, in the campaign's order (module docstring)."""
    rng = np.random.default_rng(spec.sample_seed)
    waves = (None,) if spec.waves is None else tuple(range(len(spec.waves)))
    starts = (None,) if spec.starts is None else tuple(range(len(spec.starts)))
    seeds = (None,) if spec.seeds is None else spec.seeds
    out: list[Case] = []
    for fa, target, value0, start0 in _fault_points(spec):
        env = itertools.product(_grid(spec.current_speed_mps), _grid(spec.current_direction_rad), waves, starts,
                                seeds, range(spec.samples))
        for speed0, direction0, wave_i, start_i, seed, sample in env:
            value, onset = _draw(value0, rng), _draw(start0, rng)
            speed, direction = _draw(speed0, rng), _draw(direction0, rng)
            fault = None if fa is None else CaseFault(fa.kind, target or "", value, onset, fa.end_s)
            for law in spec.laws:
                out.append(_case(spec, len(out), law, fault, speed, direction, wave_i, start_i, seed, sample))
    return out


def _case(spec: CampaignSpec, index: int, law: str, fault: CaseFault | None, speed: float | None,
          direction: float | None, wave_i: int | None, start_i: int | None, seed: int | None, sample: int) -> Case:
    wave = None if wave_i is None else spec.waves[wave_i]  # type: ignore[index]
    settings = CaseSettings(
        law=law, fault=fault, seed=seed, duration_s=spec.duration_s, current_speed_mps=speed,
        current_direction_rad=direction, waves=wave, calm=wave_i is not None and wave is None,
        start=None if start_i is None else spec.starts[start_i],  # type: ignore[index]
        drop_disturbances=spec.drop_disturbances)
    nan = math.nan
    params: dict[str, Any] = {
        "law": law,
        "fault_kind": "none" if fault is None else fault.kind,
        "fault_target": "" if fault is None else fault.target,
        "fault_value": nan if fault is None or fault.value is None else float(fault.value),
        "fault_start_s": nan if fault is None else float(fault.start_s),
        "fault_end_s": nan if fault is None else float(fault.end_s),
        "current_speed_mps": nan if speed is None else float(speed),
        "current_direction_deg": nan if direction is None else degrees_of(direction),
        "waves": -1 if wave_i is None else wave_i,
        "start": -1 if start_i is None else start_i,
        "seed": -1 if seed is None else int(seed),
        "sample": sample,
    }
    cid = case_id(params)
    return Case(index, cid, settings, {"case_index": index, "case_id": cid, **params})
