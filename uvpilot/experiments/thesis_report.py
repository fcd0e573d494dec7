"""``uvpilot thesis-report``: run the thesis scenarios and set our numbers beside the thesis's.

The scenarios are files (``uvpilot/shipped/scenarios/<section>-<name>.yaml``, read by
:mod:`uvpilot.loading.scenarios`); each names its runner, whose ``report_rows(scenarios)``
gives one row per table entry or claim, ``{section, scenario, metric, controller, thesis,
ours}`` (and ``note``, the reason ours differ, where a row has one; ``claim``, the thesis's words
in a checkable form, where the file gives one: :mod:`uvpilot.experiments.report_claims`). A user's
own scenario file (a shipped one with another fault time, say) runs the same way
(``uvpilot thesis-report --scenario FILE``). The thesis column is a number where the thesis
prints one, otherwise its claim in words. Nothing is tuned to
match: where ours differ, the row says so in ``ours`` and the README explains why.
``uvpilot thesis-report --markdown docs/thesis-results.md`` writes the rows as Markdown
(:mod:`uvpilot.experiments.report_markdown`), the file the README and docs quote from.
"""

from __future__ import annotations

import importlib
import json
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence, TextIO

from uvpilot.experiments.report_cells import cell_text
from uvpilot.experiments.report_verdict import VERDICTS, section_counts, with_verdicts

if TYPE_CHECKING:
    from uvpilot.loading.scenarios import ScenarioFile

__all__ = ["SECTIONS", "SECTION_SCENARIOS", "collect_rows", "scenario_rows", "print_rows"]

#: section -> its shipped scenario files, in report order (each file names its runner, a module of
#: uvpilot/experiments with report_rows())
SECTION_SCENARIOS: Mapping[str, tuple[str, ...]] = MappingProxyType({
    "3.1.4": ("3.1.4-scenario1", "3.1.4-scenario2", "3.1.4-scenario1-long-legs"),
    "3.2": ("3.2-scenario1", "3.2-scenario2", "3.2-scenario3", "3.2-scenario1-design", "3.2-scenario2-design",
            "3.2-scenario3-design"),
    "4.1": ("4.1-scenario1", "4.1-scenario2", "4.1-scenario3"),
    "4.2": ("4.2-scenario1a", "4.2-scenario1b", "4.2-scenario2", "4.2-scenario3", "4.2-scenario1b-feasible",
            "4.2-scenario2-c-1m", "4.2-scenario1a-trim", "4.2-scenario1b-trim"),
    "4.3": ("4.3-scenario1", "4.3-scenario2"),
    "4.4": ("4.4-scenario1", "4.4-scenario2", "4.4-scenario1-cruise", "4.4-scenario2-turn",
            "4.4-scenario2-turn-bounded"),
    "4.4.5": ("4.4.5-takeoff",),
    "5.3": ("5.3-formation-s1", "5.3-formation-s2", "5.3-formation-s3", "5.3-single-uav"),
})
#: the sections, in report order
SECTIONS: tuple[str, ...] = tuple(SECTION_SCENARIOS)
COLUMNS = ("section", "scenario", "metric", "controller", "thesis", "ours")
#: what the text report prints of each row: its columns, the verdict and its reason
PRINTED = (*COLUMNS, "verdict", "reason")


def collect_rows(sections: Iterable[str]) -> list[dict[str, Any]]:
    """The rows of the shipped scenarios of ``sections``, section by section."""
    from uvpilot.loading.scenarios import load_scenario  # the runners load only when a section runs

    names: list[str] = []
    for sec in sections:
        if sec not in SECTIONS:
            raise ValueError(f"unknown section {sec!r}; known: {', '.join(SECTIONS)}")
        names.extend(SECTION_SCENARIOS[sec])
    return scenario_rows([load_scenario(n) for n in names])


def scenario_rows(scenarios: Sequence[ScenarioFile]) -> list[dict[str, Any]]:
    """The rows of ``scenarios``: consecutive files of one runner go to it together (it designs once)."""
    rows: list[dict[str, Any]] = []
    i = 0
    while i < len(scenarios):
        j = i
        while j < len(scenarios) and scenarios[j].runner == scenarios[i].runner:
            j += 1
        module = importlib.import_module(f"uvpilot.experiments.{scenarios[i].runner}")
        for row in module.report_rows(scenarios[i:j]):
            missing = [c for c in COLUMNS if c not in row]
            if missing:
                raise ValueError(f"section {scenarios[i].section} produced a row without {missing}: {row}")
            rows.append({c: row[c] for c in COLUMNS} | ({"note": row["note"]} if row.get("note") else {})
                        | ({"claim": row["claim"]} if row.get("claim") is not None else {}))
        i = j
    return rows


def print_rows(rows: list[dict[str, Any]], out: TextIO, *, as_json: bool) -> None:
    """The rows with their verdicts (:mod:`uvpilot.experiments.report_verdict`), then the counts per section."""
    rows = with_verdicts(rows)
    if as_json:
        for r in rows:
            out.write(json.dumps(r, default=str) + "\n")
        return
    cells = [[cell_text(r[c]) for c in PRINTED] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) if cells else len(c) for i, c in enumerate(PRINTED)]
    out.write("  ".join(c.ljust(w) for c, w in zip(PRINTED, widths)).rstrip() + "\n")
    out.write("  ".join("-" * w for w in widths) + "\n")
    for row in cells:
        out.write("  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() + "\n")
    out.write("\nverdicts per section:\n")
    for sec, c in section_counts(rows).items():
        out.write(f"  {sec}: " + ", ".join(f"{c[v]} {v}" for v in VERDICTS) + f" ({sum(c.values())} rows)\n")
