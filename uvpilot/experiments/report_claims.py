"""A claim the thesis states in words, in a form a report row can be checked against.

The thesis often says what a figure shows without a number: "the cross-track error is
significantly eliminated by the proposed guidance law" (3.1.4.2), "the control inputs ... obey the
actuator limitation" (4.1.3.3). A scenario file may restate such a claim in one of a small closed set
of forms (``claims:`` in :mod:`uvpilot.loading.scenarios`), beside the thesis's words, which the row
keeps showing:

- ``lower_than: CONTROLLER`` / ``higher_than: CONTROLLER``: ours is below / above that controller's
  value of the same scenario and metric (strictly);
- ``same_as: CONTROLLER``: ours is within :data:`SAME_TOLERANCE` (30 %, the report's "reproduced"
  tolerance) of that controller's value ("almost the same");
- ``below: X`` / ``above: X``: a bound the thesis states ("< 0.1", "beyond +-30"): ours is below / above X
  (a range cell by its largest / smallest end);
- ``within: [LO, HI]``: ours, or both ends of a range cell, lie in [LO, HI] ("within [0, 0.05]");
- ``equals: WORDS``: the cell reads exactly WORDS (an outcome: ``crash: "no"``).

A cell is read as the report prints it (:func:`uvpilot.experiments.report_cells.cell_text`): a
number; ``K of N`` as the fraction K / N; ``[A, B]`` as a range. :func:`check` says whether the claim
holds, is refuted, or cannot be read off the cells, and why in a line. How that becomes a verdict is
:mod:`uvpilot.experiments.report_verdict`'s rule.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Union

__all__ = ["CLAIM_KINDS", "COMPARISONS", "BOUNDS", "SAME_TOLERANCE", "Claim", "ClaimCheck", "read_cell", "check"]

#: ours against another controller's value of the same scenario and metric
COMPARISONS = ("lower_than", "higher_than", "same_as")
#: ours against a bound the thesis states
BOUNDS = ("below", "above", "within")
#: every form a claim may take
CLAIM_KINDS = (*COMPARISONS, *BOUNDS, "equals")
#: "almost the same" read as within the report's reproduction tolerance (report_verdict.TOLERANCE)
SAME_TOLERANCE = 0.3

_NUM = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
_NUMBER = re.compile(rf"^{_NUM}$")
_FRACTION = re.compile(r"^(\d+) of (\d+)$")
_RANGE = re.compile(rf"^\[({_NUM}), ({_NUM})\]$")

Operand = Union[str, float, tuple[float, float]]


@dataclass(frozen=True)
class Claim:
    """One claim: its form (one of :data:`CLAIM_KINDS`) and what it is against.

    ``operand`` is a controller's name for a comparison, a number for ``below``/``above``, a
    ``(lo, hi)`` pair for ``within`` and the words for ``equals``.
    """

    kind: str
    operand: Operand

    def __post_init__(self) -> None:
        if self.kind not in CLAIM_KINDS:
            raise ValueError(f"a claim is one of {', '.join(CLAIM_KINDS)}; got {self.kind!r}")
        if self.kind in COMPARISONS or self.kind == "equals":
            if not isinstance(self.operand, str) or not self.operand.strip():
                raise ValueError(f"{self.kind} takes {'a controller' if self.kind != 'equals' else 'words'}")
        elif self.kind == "within":
            if not (isinstance(self.operand, tuple) and len(self.operand) == 2
                    and all(math.isfinite(v) for v in self.operand) and self.operand[0] <= self.operand[1]):
                raise ValueError(f"within takes [lo, hi] with lo <= hi; got {self.operand!r}")
        elif isinstance(self.operand, (str, tuple)) or not math.isfinite(self.operand):
            raise ValueError(f"{self.kind} takes a finite number; got {self.operand!r}")

    @property
    def against(self) -> str | None:
        """The controller a comparison is against (None for a bound or an outcome)."""
        return str(self.operand) if self.kind in COMPARISONS else None

    def __str__(self) -> str:
        op = self.operand
        if self.kind == "within":
            assert isinstance(op, tuple)
            return f"within [{op[0]:g}, {op[1]:g}]"
        if self.kind == "equals":
            return f"equals {op!r}"
        name = self.kind.replace("_", " ")
        return f"{name} {op:g}" if isinstance(op, float) else f"{name} {op}"


@dataclass(frozen=True)
class ClaimCheck:
    """What :func:`check` found: ``holds`` True / False, or None when the cells cannot say; ``why`` in a line."""

    holds: bool | None
    why: str
    #: when ``holds`` is None: the row's own cell was the one that could not be read (not the other controller's)
    ours_unreadable: bool = False


def read_cell(text: str) -> float | tuple[float, float] | None:
    """A printed cell as a number, ``K of N`` as K / N, ``[A, B]`` as (A, B); None for anything else."""
    t = text.strip()
    if _NUMBER.match(t):
        x = float(t)
        return x if math.isfinite(x) else None
    m = _FRACTION.match(t)
    if m and int(m.group(2)) > 0:
        return int(m.group(1)) / int(m.group(2))
    m = _RANGE.match(t)
    if m:
        return float(m.group(1)), float(m.group(2))
    return None


def check(claim: Claim, ours: str, theirs: str | None = None) -> ClaimCheck:
    """Whether ``claim`` holds of the cell ``ours``; ``theirs``: the compared controller's cell (comparisons).

    ``theirs`` is None when no row of that controller exists in the scenario and metric.
    """
    if claim.kind == "equals":
        holds = ours.strip() == str(claim.operand)
        return ClaimCheck(holds, f"ours {ours!r} {'is' if holds else 'is not'} {claim.operand!r}")
    value = read_cell(ours)
    if value is None:
        return ClaimCheck(None, f"ours is not a number: {ours}", ours_unreadable=True)
    if claim.kind in BOUNDS:
        lo, hi = value if isinstance(value, tuple) else (value, value)
        if claim.kind == "below":
            bound = float(claim.operand)  # type: ignore[arg-type]
            holds = hi < bound
            return ClaimCheck(holds, f"ours {ours} {'<' if holds else '>='} {bound:g}")
        if claim.kind == "above":
            bound = float(claim.operand)  # type: ignore[arg-type]
            holds = lo > bound
            return ClaimCheck(holds, f"ours {ours} {'>' if holds else '<='} {bound:g}")
        a, b = claim.operand  # type: ignore[misc]
        holds = a <= lo and hi <= b
        return ClaimCheck(holds, f"ours {ours} {'inside' if holds else 'outside'} [{a:g}, {b:g}]")
    other = claim.against
    if theirs is None:
        return ClaimCheck(None, f"no {other} row to compare with")
    their_value = read_cell(theirs)
    if isinstance(value, tuple):
        return ClaimCheck(None, f"ours is a range, not one number: {ours}", ours_unreadable=True)
    if their_value is None or isinstance(their_value, tuple):
        return ClaimCheck(None, f"{other}'s is not a number: {theirs}")
    if claim.kind == "lower_than":
        holds = value < their_value
        sign = "<" if holds else ">="
    elif claim.kind == "higher_than":
        holds = value > their_value
        sign = ">" if holds else "<="
    else:
        holds = (value == their_value if their_value == 0.0
                 else abs(value - their_value) <= SAME_TOLERANCE * abs(their_value))
        sign = "within 30 % of" if holds else "not within 30 % of"
    return ClaimCheck(holds, f"ours {ours} {sign} {other}'s {theirs}")
