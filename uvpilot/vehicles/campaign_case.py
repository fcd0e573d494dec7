"""What a fault campaign may vary on a vehicle kind's mission, and how a case is put into it: the
case's settings and the protocol of a kind's campaign axes (:func:`uvpilot.vehicles.campaign_axes.campaign_axes`
finds a kind's).

A campaign (``uvpilot campaign``, :mod:`uvpilot.campaign`) varies a base mission's fault,
control law, current, waves, start state and seed. Which of these a kind has, and where
they live in its mission, is the kind's own business: each kind that can be studied has a
``campaign.py`` with one :class:`CampaignAxes`, and :func:`campaign_axes` finds it for a
kind's object. A case's settings (:class:`CaseSettings`) go into the mission with
``dataclasses.replace`` only: nothing is read or written.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from uvpilot.schema_fields import Record

__all__ = ["CaseFault", "CaseSettings", "CampaignAxes"]


@dataclass(frozen=True)
class CaseFault:
    """One actuator fault (11) of a case: its kind, the actuator (or motor) it hits, size and window."""

    kind: str
    target: str
    value: float | None
    start_s: float
    end_s: float


@dataclass(frozen=True)
class CaseSettings:
    """What one case sets on the base mission. None: the base mission's own.

    ``waves`` is a wave record's object, None for the base's, or ``calm`` True for none at all.
    """

    law: str
    fault: CaseFault | None
    seed: int | None = None
    duration_s: float | None = None
    current_speed_mps: float | None = None
    current_direction_rad: float | None = None
    waves: Any = None
    calm: bool = False
    start: Any = None
    drop_disturbances: bool = False


class CampaignAxes(Protocol):
    """A kind's campaign axes.

    Attributes
    ----------
    fault_target_key, fault_targets:
        The key that names a fault's actuator in the kind's ``sim.faults[]`` (``actuator``,
        ``motor``) and its choices.
    laws:
        Every control law of the kind.
    current, waves, start:
        The records of the kind's current, waves and start state (None: the kind has none).

    A kind whose compiled pipeline flies a whole observed run in one call (``fly_observed``) also
    gives ``true_fault_column(plant, target, columns)`` and ``rate_limited_column(columns)``: the two
    readings below at every step, from the run's columns (:meth:`uvpilot.campaign.metrics.CaseProbe.take_columns`).
    """

    fault_target_key: str
    fault_targets: tuple[str, ...]
    laws: tuple[str, ...]
    current: Record | None
    waves: Record | None
    start: Record

    def law_problem(self, mission: Any, law: str) -> str | None:
        """Why ``mission``'s vehicle cannot fly ``law`` (None: it can)."""

    def stuck_bounds(self, mission: Any, target: str) -> tuple[float | None, float | None]:
        """The (lowest, highest) position a stuck ``target`` can be stuck at, in its unit."""

    def apply(self, mission: Any, settings: CaseSettings) -> Any:
        """``mission`` with ``settings`` in it (the case's fault replaces the base mission's faults)."""

    def estimate_key(self, mission: Any, law: str, target: str) -> str | None:
        """The diagnostics key of ``law``'s estimate of ``target``'s fault (None: it estimates none)."""

    def true_fault(self, plant: Any, target: str) -> float:
        """The injected fault of ``target`` now, in the unit and sense of :meth:`estimate_key`'s estimate."""

    def rate_limited(self, plant: Any) -> bool | None:
        """True while a rate limit held the steering back in the last step (None: not traced)."""

    def saturated_s(self, summary: Any) -> float:
        """Time an actuator spent at its amplitude limit in a run, s."""

