"""Errors raised by the behavior-tree engine."""

from __future__ import annotations

__all__ = ["BTError", "BlackboardError", "ScriptError", "XMLTreeError"]


class BTError(Exception):
    """A tree that breaks the engine's contract: a tick returning IDLE, impossible thresholds,
    a missing port, and so on. The message names the node."""


class BlackboardError(BTError):
    """A blackboard entry of the wrong type, a missing entry, or incompatible port types."""


class XMLTreeError(BTError):
    """A BehaviorTree.CPP XML document that cannot be loaded; ``file`` and ``line`` say where."""

    def __init__(self, message: str, file: str | None = None, line: int | None = None) -> None:
        self.reason = message
        self.file = file
        self.line = line
        where = ""
        if file is not None and line is not None:
            where = f"{file}:{line}: "
        elif file is not None:
            where = f"{file}: "
        elif line is not None:
            where = f"line {line}: "
        super().__init__(f"{where}{message}")


class ScriptError(BTError):
    """A script (BehaviorTree.CPP's script language) that does not parse, with the ``column``
    (1-based) where it went wrong, or that fails when run (a missing entry, a type error)."""

    def __init__(self, message: str, column: int | None = None, source: str = "") -> None:
        self.reason = message
        self.column = column
        self.source = source
        super().__init__(f"column {column}: {message}" if column is not None else message)
