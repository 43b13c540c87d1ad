"""Trace recorder: status changes per tick as JSON lines, and a text replay.

The first line describes the tree (``{"trace": "bt", "tree": [paths...]}``); then one line per
tick in which something changed: ``{"tick": 3, "t": 0.25, "changes": {"Skill/Skill.Run": "SUCCESS"}}``
(``"HALTING"`` for a node that is RUNNING-halting). Use it as a Runner visitor::

    with TraceRecorder("run.jsonl", tree) as rec:
        runner.add_visitor(rec)
        await runner.run_until_done()
    print(replay("run.jsonl"))
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

from .clock import WALL_CLOCK, Clock
from .core import Node

__all__ = ["TraceRecorder", "node_paths", "replay"]


def node_paths(tree: Node) -> list[tuple[str, Node]]:
    """(path, node) for every node, depth first; duplicate sibling names get ``#i``."""
    out: list[tuple[str, Node]] = []

    def walk(n: Node, prefix: str) -> None:
        out.append((prefix, n))
        seen: dict[str, int] = {}
        for c in n.children:
            seen[c.name] = seen.get(c.name, 0) + 1
        counts: dict[str, int] = {}
        for c in n.children:
            label = c.name
            if seen[c.name] > 1:
                counts[c.name] = counts.get(c.name, 0) + 1
                label = f"{c.name}#{counts[c.name]}"
            walk(c, f"{prefix}/{label}")

    walk(tree, tree.name)
    return out


def _state(n: Node) -> str:
    return "HALTING" if n.is_halting else n.status.value


class TraceRecorder:
    """A visitor writing the changed node statuses of each tick as one JSON line."""

    def __init__(self, target: str | Path | IO[str], tree: Node, clock: Clock | None = None) -> None:
        self.tree = tree
        self.clock: Clock = clock if clock is not None else tree.clock or WALL_CLOCK
        self._own = isinstance(target, str | Path)
        self._file: IO[str]
        if isinstance(target, str | Path):
            self._file = open(target, "w", encoding="utf-8")  # noqa: SIM115
        else:
            self._file = target
        self._paths = node_paths(tree)
        self._last = {p: "IDLE" for p, _ in self._paths}
        self._t0 = self.clock.now()
        self.ticks = 0
        self._write({"trace": "bt", "root": tree.name, "nodes": [p for p, _ in self._paths]})
        self.record(tick=0)

    def _write(self, obj: dict[str, Any]) -> None:
        self._file.write(json.dumps(obj, separators=(",", ":")) + "\n")

    def record(self, tick: int | None = None) -> dict[str, str]:
        """Write the changes since the last record; returns them."""
        changes: dict[str, str] = {}
        last = self._last
        for p, n in self._paths:
            s = _state(n)
            if last[p] != s:
                last[p] = s
                changes[p] = s
        if tick is None:
            self.ticks += 1
            tick = self.ticks
        if changes:
            line: dict[str, Any] = {
                "tick": tick,
                "t": round(self.clock.now() - self._t0, 6),
                "changes": changes,
            }
            reasons = {
                p: n.failure_reason
                for p, n in self._paths
                if p in changes and changes[p] == "FAILURE" and n.failure_reason
            }
            if reasons:
                line["reasons"] = reasons
            self._write(line)
            self._file.flush()
        return changes

    def __call__(self, tree: Node) -> None:
        self.record()

    def close(self) -> None:
        if self._own:
            self._file.close()

    def __enter__(self) -> TraceRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


_MARK = {"IDLE": "[ ]", "RUNNING": "[~]", "SUCCESS": "[+]", "FAILURE": "[x]", "HALTING": "[h]"}


def replay(path: str | Path) -> str:
    """Render a trace file as text: one block per tick with the nodes that changed."""
    lines: list[str] = []
    state: dict[str, str] = {}
    with open(path, encoding="utf-8") as f:
        for raw in f:
            raw = raw.strip()
            if not raw:
                continue
            rec = json.loads(raw)
            if "trace" in rec:
                lines.append(f"trace of {rec.get('root', '?')} ({len(rec.get('nodes', []))} nodes)")
                state = {p: "IDLE" for p in rec.get("nodes", [])}
                continue
            lines.append(f"tick {rec['tick']} at {rec['t']:.3f} s")
            reasons = rec.get("reasons", {})
            for p, s in rec["changes"].items():
                before = state.get(p, "IDLE")
                state[p] = s
                why = f"  ({reasons[p]})" if p in reasons else ""
                lines.append(f"  {_MARK.get(s, '[?]')} {p}: {before} -> {s}{why}")
    return "\n".join(lines) + "\n"
