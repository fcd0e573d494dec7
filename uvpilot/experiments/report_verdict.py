"""The verdict of each thesis-report row, by a rule fixed before any row was judged, and the counts per section.

A row sets the thesis's value of a metric beside ours. Its verdict is read from the two cells as
the report prints them (:func:`uvpilot.experiments.report_markdown.cell_text`), so the checked-in
Markdown and a fresh report give the same verdicts:

- ``reproduced``: both are numbers and ours is within 30 % of the thesis's
  (``|ours - thesis| <= 0.3 |thesis|``; a thesis value of 0 needs ours to be 0);
- ``same direction``: both are numbers, ours is not within 30 %, and against every other controller
  of the same scenario and metric whose thesis value is a number and differs, ours are ordered as
  the thesis's are (at least one such controller);
- ``not reproduced``: the thesis gives a number and ours is another (outside 30 %, ordered otherwise
  or with nothing to order against) or is not a number (``crashed at 30.98 s``);
- ``not comparable``: the thesis gives no number (``-``) or states its claim in words.

The last two carry a one-line reason: the row's own note where it has one (why ours differ),
otherwise what the rule found. The rule does not read words: a claim the thesis makes only in
words ("eliminated by ALOS against LOS") is ``not comparable`` unless the row also carries it in a
structured form (a :class:`uvpilot.experiments.report_claims.Claim`, the scenario file's
``claims:``), added after the rule above and judged thus:

- the thesis's words stay in the thesis cell; the row's ``claim`` is checked against the printed
  cells (:func:`uvpilot.experiments.report_claims.check`): ours, and for a comparison the cell of
  the named controller in the same section, scenario and metric;
- a claim that holds is ``same direction``, whatever its form (an ordering, a bound, an outcome
  such as ``crash: no``): the issue's ``reproduced`` is a number within 30 % of the thesis's, and
  words carry no number to be within 30 % of; its reason says what held;
- a claim that is refuted is ``not reproduced``, as is one our own cell cannot answer (a crash where
  the thesis claims a size: ``crashed at 30.69 s`` is not below anything);
- a comparison whose other controller's cell is not a number (it crashed) or has no row is
  ``not comparable``, saying so;
- a row whose thesis value is a number is judged by the number, never by a claim (the loader
  refuses a claim there).

Where a row has its own note, the note is the reason printed, as for every row.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

from uvpilot.experiments.report_cells import cell_text
from uvpilot.experiments.report_claims import Claim, check

__all__ = ["VERDICTS", "REPRODUCED", "SAME_DIRECTION", "NOT_REPRODUCED", "NOT_COMPARABLE", "TOLERANCE",
           "judge", "with_verdicts", "section_counts"]

REPRODUCED, SAME_DIRECTION = "reproduced", "same direction"
NOT_REPRODUCED, NOT_COMPARABLE = "not reproduced", "not comparable"
VERDICTS = (REPRODUCED, SAME_DIRECTION, NOT_REPRODUCED, NOT_COMPARABLE)
#: ours within this fraction of the thesis's value is "reproduced"
TOLERANCE = 0.3
_NUMBER = re.compile(r"^-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?$")


def _number(v: Any) -> float | None:
    """The cell's number when the whole cell is one (finite), else None."""
    text = cell_text(v).strip()
    return float(text) if _NUMBER.match(text) else None


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def _judge_claim(claim: Claim, row: Mapping[str, Any], others: Sequence[Mapping[str, Any]],
                 note: str) -> tuple[str, str]:
    """(verdict, reason) of a row whose thesis value is words with a structured ``claim``."""
    theirs = next((cell_text(o["ours"]) for o in others if str(o["controller"]) == claim.against), None)
    found = check(claim, cell_text(row["ours"]), theirs)
    if found.holds:
        return SAME_DIRECTION, note or f"holds: {found.why}"
    if found.holds is None and not found.ours_unreadable:
        return NOT_COMPARABLE, note or f"the claim ({claim}) cannot be checked: {found.why}"
    return NOT_REPRODUCED, note or (f"refuted: {found.why}" if found.holds is False else found.why)


def judge(row: Mapping[str, Any], others: Sequence[Mapping[str, Any]]) -> tuple[str, str]:
    """(verdict, reason) of ``row``; ``others``: the other rows of its section, scenario and metric."""
    thesis, ours = _number(row["thesis"]), _number(row["ours"])
    note = str(row.get("note") or "")
    claim = row.get("claim")
    if thesis is None and isinstance(claim, Claim):
        return _judge_claim(claim, row, others, note)
    if thesis is None:
        text = cell_text(row["thesis"])
        why = "the thesis gives no number" if text == "-" else "the thesis's claim is in words"
        return NOT_COMPARABLE, note or why
    if ours is None:
        return NOT_REPRODUCED, note or f"ours is not a number: {cell_text(row['ours'])}"
    if (thesis == 0.0 and ours == 0.0) or (thesis != 0.0 and abs(ours - thesis) <= TOLERANCE * abs(thesis)):
        return REPRODUCED, ""
    agree, disagree = [], []
    for o in others:
        t_o, o_o = _number(o["thesis"]), _number(o["ours"])
        if t_o is None or o_o is None or t_o == thesis:
            continue
        (agree if _sign(ours - o_o) == _sign(thesis - t_o) else disagree).append(str(o["controller"]))
    if agree and not disagree:
        return SAME_DIRECTION, ""
    ratio = f"{ours / thesis:.3g}x the thesis's" if thesis != 0.0 else "the thesis's is 0"
    if disagree:
        why = f"ours {cell_text(row['ours'])} ({ratio}); ordered against {', '.join(disagree)} unlike the thesis"
    else:
        why = f"ours {cell_text(row['ours'])} against {cell_text(row['thesis'])} ({ratio}), nothing to order against"
    return NOT_REPRODUCED, note or why


def with_verdicts(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` each with ``verdict`` and ``reason`` (:func:`judge` against its scenario and metric)."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for r in rows:
        groups.setdefault((str(r["section"]), str(r["scenario"]), str(r["metric"])), []).append(r)
    out = []
    for r in rows:
        group = groups[(str(r["section"]), str(r["scenario"]), str(r["metric"]))]
        verdict, reason = judge(r, [o for o in group if o is not r and o["controller"] != r["controller"]])
        out.append({**r, "verdict": verdict, "reason": reason})
    return out


def section_counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, Counter[str]]:
    """Per section (in the rows' order), how many rows have each verdict (rows from :func:`with_verdicts`)."""
    counts: dict[str, Counter[str]] = {}
    for r in rows:
        counts.setdefault(str(r["section"]), Counter())[str(r["verdict"])] += 1
    return counts

