"""The thesis report's verdict rule (uvpilot/experiments/report_verdict.py) on hand-made rows."""

from __future__ import annotations

import pytest

from uvpilot.experiments.report_claims import Claim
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


# ---------------------------------------------------------------- claims in words, in a checkable form

def test_an_ordering_claim_that_holds_is_the_same_direction_and_says_what_held() -> None:
    # the thesis's words stay in the thesis cell; 0.34 < 0.46 bears out "lower than los"
    got = _verdicts(_row("alos", "eliminated by ALOS", 0.3432, claim=Claim("lower_than", "los")),
                    _row("los", "eliminated by ALOS", 0.4629, claim=Claim("higher_than", "alos")))
    assert got == [("same direction", "holds: ours 0.3432 < los's 0.4629"),
                   ("same direction", "holds: ours 0.4629 > alos's 0.3432")]


def test_a_refuted_claim_is_not_reproduced_with_the_check_as_its_reason() -> None:
    # 4.4's mass case: both laws 0.2682, so "remarkably smaller" is refuted (equal is not smaller)
    got = _verdicts(_row("proposed", "remarkably smaller", 0.2682, claim=Claim("lower_than", "lqr")),
                    _row("lqr", "remarkably smaller", 0.2682))
    assert got[0] == ("not reproduced", "refuted: ours 0.2682 >= lqr's 0.2682")
    # a row's own note is still the reason printed
    got = _verdicts(_row("proposed", "smaller", 0.3, claim=Claim("lower_than", "lqr"), note="saturated"),
                    _row("lqr", "smaller", 0.2))
    assert got[0] == ("not reproduced", "saturated")


def test_a_claimed_size_against_a_crash_is_not_reproduced_and_a_crashed_rival_is_not_comparable() -> None:
    got = _verdicts(_row("adaptive", "smaller", "crashed at 30.73 s", claim=Claim("lower_than", "normal")),
                    _row("normal", "larger", 48.95, claim=Claim("higher_than", "adaptive")))
    assert got[0] == ("not reproduced", "ours is not a number: crashed at 30.73 s")
    assert got[1] == ("not comparable", "the claim (higher than adaptive) cannot be checked: "
                                        "adaptive's is not a number: crashed at 30.73 s")
    # nothing of the named controller in the scenario and metric
    assert _verdicts(_row("a", "smaller", 1.0, claim=Claim("lower_than", "b")))[0] == (
        "not comparable", "the claim (lower than b) cannot be checked: no b row to compare with")


@pytest.mark.parametrize("claim, ours, verdict", [
    (Claim("below", 0.1), 0.2172, "not reproduced"),      # 4.1 scenario 2: "less than 0.1 m" of overshoot
    (Claim("below", 0.1), 0.0999, "same direction"),
    (Claim("above", 0.6), 0.233, "not reproduced"),       # "over 0.6 m"
    (Claim("above", 30.0), 416.2, "same direction"),      # a rudder command beyond +-30 deg
    (Claim("within", (0.0, 0.05)), "[0.0282, 0.0415]", "same direction"),  # a range cell by both ends
    (Claim("within", (0.0, 0.05)), "[-0.001, 0.0415]", "not reproduced"),
    (Claim("equals", "no"), "no", "same direction"),      # an outcome that holds is never "reproduced"
    (Claim("equals", "no"), "yes", "not reproduced"),
])
def test_a_bound_or_an_outcome_is_checked_on_the_printed_cell(claim: Claim, ours: object, verdict: str) -> None:
    assert _verdicts(_row("a", "words", ours, claim=claim))[0][0] == verdict


def test_k_of_n_reads_as_a_fraction_and_same_as_is_within_30_percent() -> None:
    got = _verdicts(_row("adaptive", "holds", "20 of 20", claim=Claim("higher_than", "normal")),
                    _row("normal", "crashes", "0 of 20", claim=Claim("lower_than", "adaptive")))
    assert [v for v, _ in got] == ["same direction", "same direction"]
    # "almost the same": 0.0146 is within 30 % of 0.0115 (1.27x); 0.0139 against 0.0121 too; 0.02 is not
    assert _verdicts(_row("p", "almost the same", 0.0146, claim=Claim("same_as", "b")),
                     _row("b", "almost the same", 0.0115))[0][0] == "same direction"
    assert _verdicts(_row("p", "almost the same", 0.02, claim=Claim("same_as", "b")),
                     _row("b", "almost the same", 0.0115))[0][0] == "not reproduced"


def test_a_number_of_the_thesis_is_judged_as_a_number_even_with_a_claim() -> None:
    assert _verdicts(_row("a", 0.28, 0.25, claim=Claim("below", 0.1)))[0] == ("reproduced", "")


def test_a_claim_takes_only_the_closed_set_of_forms() -> None:
    with pytest.raises(ValueError, match="one of lower_than"):
        Claim("faster_than", "b")
    with pytest.raises(ValueError, match="lo <= hi"):
        Claim("within", (0.05, 0.0))
    with pytest.raises(ValueError, match="finite number"):
        Claim("below", float("nan"))
