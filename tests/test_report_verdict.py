"""The thesis report's verdict rule (uvpilot/experiments/report_verdict.py) on hand-made rows."""

from __future__ import annotations

import pytest

from uvpilot.experiments.report_verdict import section_counts, with_verdicts


def _row(controller: str, thesis, ours, metric: str = "max error, m", **kw):  # type: ignore[no-untyped-def]
    return {"section": "3.2", "scenario": "s1", "metric": metric, "controller": controller, "thesis": thesis,
            "ours": ours, **kw}


def _verdicts(*rows):  # type: ignore[no-untyped-def]
    return [(r["verdict"], r["reason"]) for r in with_verdicts(rows)]


@pytest.mark.parametrize("ours, verdict", [(1.29, "reproduced"), (0.71, "reproduced"), (1.31, "not reproduced"),
                                           (0.69, "not reproduced"), (1.0, "reproduced")])
def test_within_30_percent_of_the_thesis_is_reproduced(ours: float, verdict: str) -> None:
    [(v, _)] = _verdicts(_row("a", 1.0, ours))
    assert v == verdict


def test_a_zero_of_the_thesis_is_reproduced_only_by_a_zero() -> None:
    assert _verdicts(_row("a", 0.0, 0.0))[0][0] == "reproduced"
    assert _verdicts(_row("a", 0.0, 1e-9))[0] == ("not reproduced",
                                                 "ours 1e-09 against 0 (the thesis's is 0), nothing to order against")


def test_outside_30_percent_but_ordered_as_the_thesis_is_the_same_direction() -> None:
    # the thesis: a 0.28 < b 0.5; ours 1.6 < 3.0, both far off but in the thesis's order
    got = _verdicts(_row("a", 0.28, 1.6), _row("b", 0.5, 3.0))
    assert got == [("same direction", ""), ("same direction", "")]
    # ordered the other way: not reproduced, saying against whom
    got = _verdicts(_row("a", 0.28, 3.0), _row("b", 0.5, 1.6))
    assert got[0] == ("not reproduced", "ours 3 (10.7x the thesis's); ordered against b unlike the thesis")
    # a controller of another metric or with the same thesis value is not something to order against
    got = _verdicts(_row("a", 0.28, 1.6), _row("b", 0.28, 3.0), _row("c", 0.5, 3.0, metric="other"))
    assert [v for v, _ in got] == ["not reproduced", "not reproduced", "not reproduced"]


def test_words_or_no_number_are_not_comparable_and_a_note_is_the_reason() -> None:
    got = _verdicts(_row("a", "eliminated by ALOS (Fig. 3.6)", 0.3), _row("b", None, 0.3),
                    _row("c", 1.0, "crashed at 30.98 s"), _row("d", 1.0, float("nan")),
                    _row("e", 1.0, 5.0, note="the thrust cannot hold it"))
    assert got == [("not comparable", "the thesis's claim is in words"),
                   ("not comparable", "the thesis gives no number"),
                   ("not reproduced", "ours is not a number: crashed at 30.98 s"),
                   ("not reproduced", "ours is not a number: nan"),
                   ("not reproduced", "the thrust cannot hold it")]


def test_the_counts_per_section_keep_the_rows_order_of_sections() -> None:
    rows = with_verdicts([_row("a", 1.0, 1.1), dict(_row("a", None, 1.0), section="4.4"), _row("b", 1.0, 9.0)])
    counts = section_counts(rows)
    assert list(counts) == ["3.2", "4.4"]
    assert counts["3.2"] == {"reproduced": 1, "not reproduced": 1} and counts["4.4"] == {"not comparable": 1}
