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


# ------------------------------------------------------------------ the import graph

#: algorithm code: pure, below everything that does I/O, clocks or scenarios
ALGORITHM_LAYERS = ("models", "guidance", "control", "fdd", "formation", "kernels")
#: what algorithm code must never import
ABOVE_ALGORITHMS = ("service", "mavlink", "sitl", "experiments", "loading", "supervisor", "shipped", "cli")


def _module_of(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(tree: ast.AST, module: str, is_package: bool, known: set[str]) -> set[str]:
    """The uvpilot modules ``tree`` imports, at any depth (in functions too), but not under TYPE_CHECKING."""
    found: set[str] = set()

    def resolve(name: str) -> str | None:
        while name and name not in known:
            name = name.rpartition(".")[0]
        return name or None

    def visit(node: ast.AST) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(child.test):
                for c in child.orelse:
                    visit(c)
                continue
            if isinstance(child, ast.Import):
                found.update(m for a in child.names if (m := resolve(a.name)) is not None)
            elif isinstance(child, ast.ImportFrom):
                base = child.module or ""
                if child.level:
                    pkg = module if is_package else module.rpartition(".")[0]
                    for _ in range(child.level - 1):
                        pkg = pkg.rpartition(".")[0]
                    base = f"{pkg}.{base}" if base else pkg
                for a in child.names:
                    m = resolve(f"{base}.{a.name}") if f"{base}.{a.name}" in known else resolve(base)
                    if m is not None:
                        found.add(m)
            visit(child)

    visit(tree)
    found.discard(module)
    return found


def import_graph() -> dict[str, set[str]]:
    files = {_module_of(p): p for p in PACKAGE.rglob("*.py")}
    known = set(files)
    return {m: _imports(ast.parse(p.read_text(encoding="utf-8")), m, p.name == "__init__.py", known)
            for m, p in files.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            for w in children:
                if w not in graph:
                    continue
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_cycle_finder_finds_a_cycle_through_a_function_level_import():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert cycles(graph) == [["a", "b", "c"]]
    src = "def f():\n    from uvpilot.x import y\nif TYPE_CHECKING:\n    import uvpilot.z\n"
    assert _imports(ast.parse(src), "uvpilot.w", False, {"uvpilot.x", "uvpilot.z", "uvpilot.w"}) == {"uvpilot.x"}


def test_the_package_has_no_import_cycle():
    found = cycles(import_graph())
    assert found == [], "import cycles (imports inside functions count):\n" + "\n".join(" <-> ".join(c) for c in found)


def test_algorithm_code_imports_nothing_that_does_io_or_runs_scenarios():
    bad = [f"{m} -> {d}" for m, deps in sorted(import_graph().items())
           if m.split(".")[1:2] and m.split(".")[1] in ALGORITHM_LAYERS
           for d in sorted(deps) if d.split(".")[1:2] and d.split(".")[1] in ABOVE_ALGORITHMS]
    assert bad == [], "algorithm layers must not import these:\n" + "\n".join(bad)


def wait_for_calls(source: str, filename: str = "<string>") -> list[int]:
    """Lines of ``source`` that call ``asyncio.wait_for`` (as ``asyncio.wait_for`` or an imported ``wait_for``)."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Attribute) and f.attr == "wait_for"
                    and isinstance(f.value, ast.Name) and f.value.id == "asyncio") or \
                    (isinstance(f, ast.Name) and f.id == "wait_for"):
                found.append(node.lineno)
    return found


@pytest.mark.parametrize("code, expected", [
    ("await asyncio.wait_for(ev.wait(), 1.0)", [1]),
    ("from asyncio import wait_for\nx = wait_for(f, 2)", [2]),
    ("async with asyncio.timeout(1.0):\n    await ev.wait()", []),
    ("cond.wait_for(pred)", []),  # threading.Condition's, another thing
])
def test_the_wait_for_check_finds_each_call(code, expected):
    body = "".join(f"    {line}\n" for line in code.splitlines())
    assert wait_for_calls(f"async def f():\n{body}") == [n + 1 for n in expected]


def test_the_service_never_uses_asyncio_wait_for():
    # CPython 3.11's wait_for returns the inner result when a cancel comes as the inner wait ends, so a
    # task told to stop runs on (a receive loop in a test that hung; a daemon task at shutdown). The
    # package waits with ``async with asyncio.timeout(...)`` instead, which keeps the cancel.
    bad = [f"{p.relative_to(PACKAGE.parent)}:{n}" for p in sorted(PACKAGE.rglob("*.py"))
           for n in wait_for_calls(p.read_text(), str(p))]
    assert bad == [], "asyncio.wait_for loses cancellations in Python 3.11; use asyncio.timeout:\n" + "\n".join(bad)
