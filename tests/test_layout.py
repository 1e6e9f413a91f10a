"""The layout of gcs/ and sitl/: no import cycles (read from the source with ``ast``), no
module over 450 lines, few lint suppressions.

Every import is an edge: module-level ones and those inside functions (a lazy import is
still a dependency, it only hides the cycle until the function runs). Imports under
``if TYPE_CHECKING:`` are not: they never run. ``from pkg import name`` is an edge to
``pkg.name`` when that is a module, else to ``pkg``; ``import a.b.c`` is an edge to
``a.b.c`` (the packages it passes through are not counted: every module of a package
would otherwise be in a cycle with its ``__init__``).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("gcs", "sitl")


def module_files() -> dict[str, Path]:
    """Module name -> source file, for every .py under the packages."""
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement in ``tree`` except those under ``if TYPE_CHECKING:``."""
    found: list[ast.Import | ast.ImportFrom] = []

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph(modules: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the modules of ``modules`` it imports."""
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        edges: set[str] = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                base = node.module or ""
                if node.level:
                    here = name.split(".") if is_pkg else name.split(".")[:-1]
                    up = here[: len(here) - (node.level - 1)]
                    base = ".".join(up + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in modules else base for a in node.names]
            for t in targets:
                while t and t not in modules:  # `import gcs.x.y` of a non-module name: nearest module
                    t = t.rpartition(".")[0]
                if t and t != name:
                    edges.add(t)
        graph[name] = edges
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One concrete cycle (a -> b -> ... -> a) per strongly connected component that has one."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    sccs: list[set[str]] = []

    def strongconnect(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                sccs.append(comp)

    for v in sorted(graph):
        if v not in index:
            strongconnect(v)
    out = []
    for comp in sccs:
        start = min(comp)
        # shortest path back to start inside the component (breadth first)
        prev: dict[str, str] = {}
        frontier = [start]
        while frontier and start not in prev:
            nxt = []
            for v in frontier:
                for w in sorted(graph[v] & comp):
                    if w not in prev:
                        prev[w] = v
                        nxt.append(w)
            frontier = nxt
        path = [start]
        v = prev[start]
        while v != start:
            path.append(v)
            v = prev[v]
        out.append([start, *reversed(path[1:]), start])
    return out


def _cycles_touching(pkg: str) -> list[str]:
    found = cycles(import_graph(module_files()))
    return [" -> ".join(c) for c in found if any(m == pkg or m.startswith(pkg + ".") for m in c)]


@pytest.mark.parametrize("pkg", PACKAGES)
def test_no_import_cycle(pkg):
    assert _cycles_touching(pkg) == []


def test_the_json_physics_server_stands_alone():
    # It serves real firmware on its own; the MAVLink server's CLI dispatches to it, not back.
    assert "sitl.server" not in import_graph(module_files())["sitl.json_physics"]


def test_the_graph_sees_lazy_imports_and_reports_a_cycle(tmp_path):
    """The checker itself: a cycle closed only by a function-level import is found and
    named; one closed only under TYPE_CHECKING is not."""
    src = {"p.a": "import p.b\n", "p.b": "def f():\n    from p import a\n",
           "p.c": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from p.d import X\n",
           "p.d": "from . import c\n"}
    modules = {}
    for name, text in src.items():
        path = tmp_path / (name.replace(".", "_") + ".py")
        path.write_text(text)
        modules[name] = path
    modules["p"] = tmp_path / "__init__.py"
    modules["p"].write_text("")
    graph = import_graph(modules)
    assert graph["p.b"] == {"p.a"} and graph["p.c"] == set()
    assert cycles(graph) == [["p.a", "p.b", "p.a"]]


MAX_MODULE_LINES = 450  # a module longer than this does more than one job (issue 11)
MAX_SUPPRESSIONS = 15  # lint and type suppressions in gcs/ and sitl/, each with its reason


def test_no_module_over_the_line_budget():
    long = {name: n for name, path in module_files().items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES}
    assert long == {}


SUPPRESSION = re.compile(r"#\s*(noqa|type:\s*ignore)\b")
#: a reason after the code, either " - why" or a second "# why" comment
WITH_REASON = re.compile(r"#\s*(noqa|type:\s*ignore)[^#]*?(\s-\s|#)\s*\w")


def test_few_lint_suppressions_each_with_a_reason():
    found = [f"{name}:{i}: {line.strip()}" for name, path in module_files().items()
             for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if SUPPRESSION.search(line)]
    assert len(found) <= MAX_SUPPRESSIONS, found
    assert [f for f in found if not WITH_REASON.search(f)] == []


def test_the_suppression_patterns():
    noqa, ignore = "# no" + "qa", "# type: " + "ignore"  # split so ruff does not read them as directives
    assert WITH_REASON.search(f"x = 1  {noqa}: E402 - re-exported")
    assert WITH_REASON.search(f"f(a)  {ignore}[arg-type]  # pymavlink has no types")
    assert SUPPRESSION.search(f"f()  {noqa}: ANN001") and not WITH_REASON.search(f"f()  {noqa}: ANN001")
