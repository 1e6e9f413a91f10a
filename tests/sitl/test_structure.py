"""The simulator's layout: no import cycles between its modules, no module over ~450 lines,
one endpoint parser and one angle wrap."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import pytest

from sitl import json_physics, net, rigid_body, server
from sitl.angles import wrap_pi
from sitl.ardusub import control

SITL = Path(__file__).resolve().parents[2] / "sitl"


def _module_name(path: Path) -> str:
    parts = path.relative_to(SITL.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports() -> dict[str, set[str]]:
    """sitl module -> the sitl modules it imports (every import statement, lazy ones too)."""
    mods = {_module_name(p): p for p in SITL.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in mods.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            deps |= {t for t in targets if t in mods and t != name}
        graph[name] = deps
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for d in sorted(graph[n]):
            if state.get(d) == 1:
                return stack[stack.index(d):] + [d]
            if d not in state and (found := visit(d)):
                return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def test_no_import_cycle_in_sitl():
    graph = _imports()
    assert "sitl.server" not in graph["sitl.json_physics"]  # the JSON server stands alone
    assert _cycle(graph) is None, " -> ".join(_cycle(graph) or [])


def test_the_cycle_finder_finds_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_no_sitl_module_over_450_lines():
    long = {p.name: n for p in SITL.rglob("*.py") if (n := len(p.read_text().splitlines())) > 450}
    assert not long


def test_one_endpoint_parser_and_one_wrap_pi():
    assert server.parse_endpoint is net.parse_endpoint
    assert rigid_body.wrap_pi is wrap_pi and control.wrap_pi is wrap_pi
    assert json_physics.parse_json_endpoint("udp:9003") == ("127.0.0.1", 9003)
    assert wrap_pi(3 * math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize("text", ["::1:9002", "tcp:127.0.0.1:9002", "a:b:9002"])
def test_json_endpoint_refuses_what_the_tcp_parser_refuses(text):
    """One grammar: no IPv6 literal (so no "::" past the loopback check), no foreign scheme."""
    with pytest.raises(ValueError):
        json_physics.parse_json_endpoint(text)
