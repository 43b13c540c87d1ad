"""Rendering a tree with its statuses: text (the operator's view), Graphviz DOT, JSON snapshot.

``render_text`` marks: ``[✓]`` SUCCESS, ``[✗]`` FAILURE, ``[~]`` RUNNING, ``[h]`` halting,
``[ ]`` IDLE (``ascii=True``: ``[+]`` ``[x]`` ``[~]`` ``[h]`` ``[ ]``)::

    [~] MoveAbsolute (ReactiveFallback)
        [✗] AtTarget -- AtTarget is false
        [~] MoveAbsolute.Run (SequenceWithMemory)
            [✓] TargetSet
            [~] MoveAbsolute.Guarded (ReactiveSequence)
"""

from __future__ import annotations

from typing import Any

from .core import FAILURE, IDLE, RUNNING, SUCCESS, Node

__all__ = ["render_dot", "render_text", "snapshot"]

_UNICODE = {SUCCESS: "[✓]", FAILURE: "[✗]", RUNNING: "[~]", IDLE: "[ ]"}
_ASCII = {SUCCESS: "[+]", FAILURE: "[x]", RUNNING: "[~]", IDLE: "[ ]"}
_COLOURS = {SUCCESS: "palegreen", FAILURE: "lightcoral", RUNNING: "lightgoldenrod1", IDLE: "white"}
_LEAF_TYPES = {"Action", "Condition"}


def _label(n: Node) -> str:
    t = type(n).__name__
    return n.name if n.name == t or (not n.children and n.kind in _LEAF_TYPES) else f"{n.name} ({t})"


def render_text(tree: Node, ascii: bool = False, reasons: bool = True, indent: str = "    ") -> str:  # noqa: A002
    """The tree, one node per line, indented, with status marks (and failure reasons)."""
    marks = _ASCII if ascii else _UNICODE
    lines: list[str] = []

    def walk(n: Node, depth: int) -> None:
        mark = "[h]" if n.is_halting else marks[n.status]
        line = f"{indent * depth}{mark} {_label(n)}"
        if reasons and n.status is FAILURE and n.failure_reason:
            line += f" -- {n.failure_reason}"
        if n.last_halt_timed_out:
            line += f" !! {n.last_halt_reason}"
        lines.append(line)
        for c in n.children:
            walk(c, depth + 1)

    walk(tree, 0)
    return "\n".join(lines) + "\n"


def _dot_escape(s: str) -> str:
    return s.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


_SHAPES = {
    "Control": "box",
    "Decorator": "diamond",
    "Condition": "ellipse",
    "Action": "box",
    "SubTree": "folder",
}
_CONTROL_SYMBOL = {
    "Sequence": "→",
    "SequenceWithMemory": "→*",
    "ReactiveSequence": "R→",
    "Fallback": "?",
    "ReactiveFallback": "R?",
    "Parallel": "⇉",
}


def render_dot(tree: Node, name: str = "BT") -> str:
    """Graphviz DOT: controls as boxes with their symbol, conditions as ellipses, colour = status."""
    out = [
        f'digraph "{_dot_escape(name)}" {{',
        "  node [fontname=Helvetica, style=filled];",
        "  ordering=out;",
    ]
    ids: dict[int, str] = {}

    def walk(n: Node) -> None:
        nid = f"n{len(ids)}"
        ids[id(n)] = nid
        t = type(n).__name__
        sym = _CONTROL_SYMBOL.get(t)
        label = _dot_escape(n.name) if not sym else f"{sym}\\n{_dot_escape(n.name)}"
        shape = _SHAPES.get(n.kind, "box")
        style = "filled,rounded" if n.kind == "Action" else "filled"
        if n.is_halting:
            style += ",dashed"
        tip = _dot_escape(n.failure_reason) if n.failure_reason else t
        out.append(
            f'  {nid} [label="{label}", shape={shape}, style="{style}", '
            f'fillcolor={_COLOURS[n.status]}, tooltip="{tip}"];'
        )
        for c in n.children:
            walk(c)
            out.append(f"  {nid} -> {ids[id(c)]};")

    walk(tree)
    out.append("}")
    return "\n".join(out) + "\n"


def snapshot(tree: Node) -> dict[str, Any]:
    """A JSON-serialisable dict: name, type, kind, status, halting, failure_reason, children
    (and ``waiting_for`` of a node waiting for a person, ``ports``, ``halt_timed_out``)."""

    def snap(n: Node) -> dict[str, Any]:
        d: dict[str, Any] = {
            "name": n.name,
            "type": type(n).__name__,
            "kind": n.kind,
            "status": n.status.value,
            "halting": n.is_halting,
            "failure_reason": n.failure_reason,
        }
        waiting = getattr(n, "waiting_for", "")
        if waiting:
            d["waiting_for"] = waiting
        if n.last_halt_timed_out:
            d["halt_timed_out"] = n.last_halt_reason
        if n.remap:
            d["ports"] = {
                k: (v if isinstance(v, str | int | float | bool) or v is None else repr(v))
                for k, v in n.remap.items()
            }
        if n.children:
            d["children"] = [snap(c) for c in n.children]
        return d

    return snap(tree)

