"""docs/thesis-results.md, the figures README.md and docs/*.md quote from it, and its Markdown writer.

docs/thesis-results.md is generated (``uvpilot thesis-report --markdown docs/thesis-results.md``).
Prose quotes a figure of it as ``<!-- report: KEY -->NUMBER``
(uvpilot/experiments/report_markdown.py). Three kinds of test:

- every quoted figure equals the file's cell, rounded as the prose rounds it (fast);
- a fresh report of some scenario files equals the file's rows for them: this is what
  finds a stale file after a code change. Measured on 2 cores with the session's warm
  synthesis cache, the sections take 2-10 s each for 4.1, 4.2, 4.4 and 4.4.5, 10 s for 4.3,
  22 s for 3.2 and 16 s for 3.1.4: about 65 s for the whole report (2.5 min cold), more
  than the suite's remaining budget. Regenerated here, about 35 s together: the files of
  4.2 without a noise-seed sweep (and one of the two trim-deviation readings), 4.4 and 4.4.5,
  4.1's scenarios 1-2 and 4.3's scenario 2 (one per runner variant),
  3.2's scenario 1 (8 s, both amplitudes) and its design-model twin (3 s), 3.1.4's scenario 2 (3 s) and 5.3's (under 1 s). Not regenerated,
  for time: 4.1-scenario3 and 4.3-scenario1 (the same runners as their siblings), 4.2's scenario 2
  and its C = 1 m twin (about 20 s each with their 20-seed sweeps; tests/test_quad_aftc.py flies six
  of the seeds), 4.2-scenario1b-trim, 3.2's scenarios 2-3 (both models) and 3.1.4's scenario 1 and long
  legs (about 25 s). Regenerate the whole
  file with the command above after any change to what the scenarios fly;
- the writer and the quote checker on hand-made rows.
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

import pytest

from uvpilot.cli import main
from uvpilot.experiments.report_markdown import (VERSIONED, QuotedFigure, check_quoted, installed_versions,
                                                 quoted_figures, read_markdown, row_key, write_markdown)

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "thesis-results.md"
#: the prose that quotes the report (the results file itself is not prose)
PROSE = [ROOT / "README.md", *sorted(p for p in (ROOT / "docs").glob("*.md") if p != RESULTS)]
#: regenerated in the suite (see the module docstring for why these)
FRESH = ("3.1.4-scenario2", "3.2-scenario1", "3.2-scenario1-design", "4.1-scenario1", "4.1-scenario2",
         "4.2-scenario1a", "4.2-scenario1b", "4.2-scenario3", "4.2-scenario1b-feasible", "4.2-scenario1a-trim",
         "4.3-scenario2", "4.4-scenario1", "4.4-scenario2", "4.4.5-takeoff", "5.3-single-uav")
_NUM = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


@pytest.fixture(scope="module")
def checked_in() -> list[dict[str, str]]:
    return read_markdown(RESULTS.read_text(encoding="utf-8"), str(RESULTS))


# ---------------------------------------------------------------- (a) the quotes

def test_every_figure_quoted_in_the_readme_and_docs_is_the_reports(checked_in):
    figures = [f for p in PROSE for f in quoted_figures(p.read_text(encoding="utf-8"), p.name)]
    assert check_quoted(figures, checked_in) == []
    # each results section of the README quotes the report (a section whose marks were lost fails here)
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for heading, section in (("## Results against the thesis (section 3.1.4)", "3.1.4"),
                             ("## Fault-tolerant control of the USV", "3.2"),
                             ("## Fault-tolerant control of the USV", "4.3"),
                             ("## Fault-tolerant control of the USV", "4.4"),
                             ("### Quadrotor thesis missions", "4.1"),
                             ("### Quadrotor thesis missions", "4.2"),
                             ("### Quadrotor thesis missions", "4.4.5")):
        body = readme.split(heading, 1)[1].split("\n## ", 1)[0]
        assert any(f.key.startswith(section + " | ") for f in quoted_figures(body, "README.md")), (heading, section)


def test_the_results_file_names_the_versions_installed():
    # the numbers are only this file's on these versions (make install takes them from constraints.txt)
    text = RESULTS.read_text(encoding="utf-8")
    have = installed_versions()
    for name in VERSIONED:
        assert f"| {name} | {have[name]} |" in text, name
    assert "uvpilot thesis-report --markdown docs/thesis-results.md" in text.split("\n## ", 1)[0]


# ---------------------------------------------------------------- (b) a fresh report

def _same_cell(fresh: str, stored: str) -> bool:
    """Equal text; numbers within the 4 significant digits the cells print (plus one unit of rounding)."""
    a, b = _NUM.split(fresh), _NUM.split(stored)
    na, nb = _NUM.findall(fresh), _NUM.findall(stored)
    return a == b and len(na) == len(nb) and all(
        math.isclose(float(x), float(y), rel_tol=2e-3, abs_tol=1e-3) for x, y in zip(na, nb))


@pytest.mark.parametrize("name", FRESH)
def test_a_fresh_report_of_the_scenario_equals_the_checked_in_rows(name, tmp_path, checked_in, quad_synthesis_dir):
    out = tmp_path / "report.md"
    assert main(["thesis-report", "--scenario", name, "--markdown", str(out)]) == 0
    fresh = read_markdown(out.read_text(encoding="utf-8"), str(out))
    assert fresh
    stored = {row_key(r): r for r in checked_in}
    labels = {r["scenario"] for r in fresh}
    stored_keys = {k for k, r in stored.items() if r["section"] == fresh[0]["section"] and r["scenario"] in labels}
    assert {row_key(r) for r in fresh} == stored_keys, "rows added or removed: regenerate docs/thesis-results.md"
    stale = [(row_key(r), c, r[c], stored[row_key(r)][c]) for r in fresh for c in ("thesis", "ours", "verdict", "note")
             if not (_same_cell(r[c], stored[row_key(r)][c]) if c == "ours" else r[c] == stored[row_key(r)][c])]
    assert stale == [], "docs/thesis-results.md is stale: uvpilot thesis-report --markdown docs/thesis-results.md"


# ---------------------------------------------------------------- (c) the writer and the checker

ROWS = [
    {"section": "3.2", "scenario": "scenario-1", "metric": "max |z error|, m", "controller": "a",
     "thesis": 0.28, "ours": 0.12264},
    {"section": "3.2", "scenario": "scenario-1", "metric": "crash", "controller": "b",
     "thesis": None, "ours": "crashed at 30.98 s", "note": "the fault takes more than the thrust"},
    {"section": "4.4", "scenario": "mass", "metric": "settle, s", "controller": "lpv",
     "thesis": "faster (Fig. 4.4)", "ours": float("nan")},
]


def _written(rows=ROWS) -> str:
    buf = io.StringIO()
    write_markdown(rows, buf, command="uvpilot thesis-report --markdown x.md",
                   versions={"python": "CPython 3.11.9", "numpy": "2.4.6"})
    return buf.getvalue()


def test_the_writer_gives_one_table_per_section_that_reads_back():
    text = _written()
    assert "<!-- Generated by `uvpilot thesis-report --markdown x.md`: do not edit; run it again instead. -->" in text
    assert "| numpy | 2.4.6 |" in text and "| python | CPython 3.11.9 |" in text
    assert text.index("## Section 3.2") < text.index("## Section 4.4") and text.count("## Section") == 2
    # 4 significant digits; 0.1226 against 0.28 is not within 30 %, and nothing else to order it against
    assert ("| scenario-1 | max \\|z error\\|, m | a | 0.28 | 0.1226 | not reproduced | ours 0.1226 against 0.28 "
            "(0.438x the thesis's), nothing to order against |") in text
    assert read_markdown(text) == [
        {"section": "3.2", "scenario": "scenario-1", "metric": "max |z error|, m", "controller": "a",
         "thesis": "0.28", "ours": "0.1226", "verdict": "not reproduced",
         "note": "ours 0.1226 against 0.28 (0.438x the thesis's), nothing to order against"},
        {"section": "3.2", "scenario": "scenario-1", "metric": "crash", "controller": "b",
         "thesis": "-", "ours": "crashed at 30.98 s", "verdict": "not comparable",
         "note": "the fault takes more than the thrust"},
        {"section": "4.4", "scenario": "mass", "metric": "settle, s", "controller": "lpv",
         "thesis": "faster (Fig. 4.4)", "ours": "nan", "verdict": "not comparable",
         "note": "the thesis's claim is in words"},
    ]
    # the counts per section head the file
    assert "| 3.2 | 0 | 0 | 1 | 1 | 2 |" in text and "| 4.4 | 0 | 0 | 0 | 1 | 1 |" in text


def test_a_row_prose_could_not_name_is_refused_before_anything_is_written():
    buf = io.StringIO()
    bad = dict(ROWS[0], metric="a | b")
    with pytest.raises(ValueError, match="metric may not hold"):
        write_markdown([ROWS[0], bad], buf, command="c", versions={})
    assert buf.getvalue() == ""


def test_a_table_row_with_a_missing_cell_names_its_line():
    text = _written().replace("| lpv | faster (Fig. 4.4) | nan | not comparable |", "| lpv | nan |")
    with pytest.raises(ValueError, match=r"^f.md:\d+: expected 7 cells"):
        read_markdown(text, "f.md")


def test_quoted_figures_are_found_across_wrapped_lines_and_checked_by_rounding():
    rows = read_markdown(_written())
    prose = ("cut it to <!-- report: 3.2 | scenario-1 |\n  max |z error|, m | a -->0.123 m, "
             "then <!-- report: 3.2 | scenario-1 | crash | b -->31.0 s;\n"
             "<!-- report: 3.2 | scenario-1 | max |z error|, m | a -->0.12 and "
             "<!-- report: 3.2 | scenario-1 | max |z error|, m | a -->0.122, "
             "<!-- report: 3.2 | scenario-2 | crash | b -->30.98")
    figs = quoted_figures(prose, "P.md")
    assert [(f.key, f.value, f.line) for f in figs[:2]] == [
        ("3.2 | scenario-1 | max |z error|, m | a", "0.123", 1), ("3.2 | scenario-1 | crash | b", "31.0", 2)]
    problems = check_quoted(figs, rows)
    # 0.1226 shows as 0.123 and 0.12; 0.122 is wrong; scenario-2 has no row
    assert problems == [
        "P.md:3: 0.122 <- 3.2 | scenario-1 | max |z error|, m | a: the report has '0.1226'",
        "P.md:3: 30.98 <- 3.2 | scenario-2 | crash | b: no report row has this key",
    ]
    dup = rows + [dict(rows[0])]
    assert check_quoted([QuotedFigure("3.2 | scenario-1 | max |z error|, m | a", "0.123", "P.md", 1)], dup) == [
        "P.md:1: 0.123 <- 3.2 | scenario-1 | max |z error|, m | a: 2 report rows have this key"]


def test_a_markdown_file_in_a_missing_directory_is_refused_before_any_scenario_runs(tmp_path, capsys):
    target = tmp_path / "no-such-dir" / "r.md"
    assert main(["thesis-report", "--section", "3.2", "--markdown", str(target)]) == 2
    assert "no such directory to write the report into" in capsys.readouterr().err
    assert not target.parent.exists()
