"""The shape of the package, checked on its source: where the vehicle kind may be asked.

Outside ``uvpilot/vehicles/`` (the kinds' folders and their registry) no code compares a
vehicle kind's name: it asks the kind's object (docs/architecture.md). The check walks
every module's syntax tree, so a comparison in any form is caught: ``x == "usv"``,
``"quadrotor" != x``, ``x in ("usv", "quadrotor")``, a ``match`` on a kind's name, or a
kind-named flag such as ``is_quadrotor``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import uvpilot
from uvpilot.vehicles.registry import KIND_NAMES

PACKAGE = Path(uvpilot.__file__).resolve().parent
VEHICLES = PACKAGE / "vehicles"


def _modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if VEHICLES not in p.parents)


def _names_a_kind(node: ast.AST) -> bool:
    """A string constant that is a kind's name, or a tuple/list/set literal holding one."""
    if isinstance(node, ast.Constant):
        return node.value in KIND_NAMES
    if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
        return any(_names_a_kind(e) for e in node.elts)
    return False


def kind_comparisons(source: str, filename: str = "<string>") -> list[tuple[int, str]]:
    """(line, what) of each place in ``source`` that compares a vehicle kind's name."""
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Compare) and any(_names_a_kind(n) for n in (node.left, *node.comparators)):
            found.append((node.lineno, ast.unparse(node)))
        elif isinstance(node, ast.match_case) and any(
                isinstance(p, ast.MatchValue) and _names_a_kind(p.value) for p in ast.walk(node.pattern)):
            found.append((node.pattern.lineno, f"case {ast.unparse(node.pattern)}"))
        elif isinstance(node, (ast.Attribute, ast.FunctionDef)):
            name = node.attr if isinstance(node, ast.Attribute) else node.name
            if any(name == f"is_{k}" for k in KIND_NAMES):
                found.append((node.lineno, name))
    return found


@pytest.mark.parametrize("code, expected", [
    ('if m.vehicle == "usv": pass', 1),
    ('ok = "quadrotor" != cfg.vehicle', 1),
    ('x = v in ("usv", "quadrotor")', 1),
    ('x = v not in ["quadrotor"]', 1),
    ('match v:\n    case "usv":\n        pass', 1),
    ('if mission.is_quadrotor: pass', 1),
    ('kind = vehicle_kind("usv")', 0),  # a lookup by name is how the kind's object is found
    ('if kind.can_land: pass', 0),
    ('if x == "usvx": pass', 0),
])
def test_the_check_finds_comparisons_in_every_form(code, expected):
    assert len(kind_comparisons(code)) == expected


def test_no_vehicle_kind_is_compared_outside_the_vehicles_package():
    assert len(KIND_NAMES) >= 2  # the names the walk looks for come from the registry
    found = [f"{p.relative_to(PACKAGE.parent)}:{line}: {what}"
             for p in _modules() for line, what in kind_comparisons(p.read_text(encoding="utf-8"), str(p))]
    assert found == [], "ask the kind's object instead:\n" + "\n".join(found)
