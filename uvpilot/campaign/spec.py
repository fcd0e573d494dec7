"""A fault campaign as read from its file: the base mission and the axes its cases vary.

An axis is a :class:`Grid` (its values in order, every one a case) or a :class:`Uniform`
range (a value drawn for each sample from the campaign's seeded generator). Values are in
internal units (radians for the ``_deg`` keys of the file).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from uvpilot.vehicles.campaign_case import CaseSettings

__all__ = ["Grid", "Uniform", "Axis", "FaultAxes", "CampaignSpec", "Case"]


@dataclass(frozen=True)
class Grid:
    """Every one of ``values``, in order."""

    values: tuple[float, ...]

    def __post_init__(self) -> None:
        if not self.values:
            raise ValueError("a grid axis needs at least one value")


@dataclass(frozen=True)
class Uniform:
    """A value drawn uniformly from [low, high] for each sample."""

    low: float
    high: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low <= self.high):
            raise ValueError(f"a random axis needs finite low <= high, got [{self.low}, {self.high}]")


Axis = Grid | Uniform


@dataclass(frozen=True)
class FaultAxes:
    """One ``faults:`` entry: a fault kind on each of ``targets``, of each size and onset.

    ``value`` None: the kind takes no size (an outage; a stuck actuator frozen where it is).
    """

    kind: str
    targets: tuple[str, ...]
    value: Axis | None
    start_s: Axis
    end_s: float = math.inf


@dataclass(frozen=True)
class CampaignSpec:
    """A campaign: the base mission (a :class:`uvpilot.mission.Mission` with a sim world) and its axes.

    ``faults`` empty: the cases are fault-free. ``seeds``, ``current_*``, ``waves``, ``starts``
    None: the base mission's own. ``waves`` holds the alternatives (a wave record's object, or
    None for calm water). ``samples`` cases are drawn per grid point with the generator seeded
    by ``sample_seed``. ``fingerprint`` identifies the spec and its base mission (a results
    directory holds the cases of one fingerprint).
    """

    source: str
    name: str
    mission: Any
    laws: tuple[str, ...]
    faults: tuple[FaultAxes, ...] = ()
    seeds: tuple[int, ...] | None = None
    current_speed_mps: Axis | None = None
    current_direction_rad: Axis | None = None
    waves: tuple[Any, ...] | None = None
    starts: tuple[Any, ...] | None = None
    samples: int = 1
    sample_seed: int = 0
    duration_s: float | None = None
    drop_disturbances: bool = False
    fingerprint: str = ""


@dataclass(frozen=True)
class Case:
    """One case: its place in the campaign's order, its id (a hash of ``params``), what it sets
    on the base mission, and ``params``, the flat columns of its result row."""

    index: int
    case_id: str
    settings: CaseSettings
    params: dict[str, Any] = field(compare=False)
