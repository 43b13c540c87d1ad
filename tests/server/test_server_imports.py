"""The server package has no import circle, imports made only for type checking included."""

from __future__ import annotations

import ast
from pathlib import Path

SERVER = Path(__file__).resolve().parents[2] / "opcua_skills" / "server"


def _imports(path: Path) -> set[str]:
    """The sibling modules of opcua_skills/server that ``path`` imports (``from .x import ...``)."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module:
                names.add(node.module.split(".")[0])
            else:
                names.update(alias.name for alias in node.names)
    return names


def _circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``graph`` (module -> modules it imports), or None."""
    done: set[str] = set()

    def visit(module: str, path: list[str]) -> list[str] | None:
        if module in path:
            return path[path.index(module):] + [module]
        if module in done:
            return None
        for imported in sorted(graph.get(module, ())):
            found = visit(imported, [*path, module])
            if found:
                return found
        done.add(module)
        return None

    for module in sorted(graph):
        found = visit(module, [])
        if found:
            return found
    return None


def test_server_modules_import_no_circle() -> None:
    graph = {p.stem: _imports(p) - {p.stem} for p in SERVER.glob("*.py") if p.stem != "__init__"}
    assert "device" in graph and "alarms" in graph  # the walk found the package
    circle = _circle(graph)
    assert circle is None, " -> ".join(circle or [])


def test_the_circle_finder_finds_a_circle() -> None:
    assert _circle({"device": {"alarms"}, "alarms": {"device"}}) == ["alarms", "device", "alarms"]
    assert _circle({"device": {"alarms"}, "alarms": set()}) is None
