"""Ready-made test doubles (as py_trees ships ``behaviours``) and a per-tick status table.

- :class:`ScriptedLeaf` returns a scripted status per tick (not latched; for guards use
  :class:`ScriptedCondition`); :class:`ScriptedAction` is the stateful (latched) variant.
- :class:`TickCounter` is RUNNING for ``duration`` ticks, then completes.
- :class:`SlowHaltAction` runs forever and takes time to halt (``confirm()`` completes it).
- :class:`EventLog` records "start X", "halt X" ... in order across nodes.
- :func:`status_table` ticks a tree and returns one row of status letters per tick.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from typing import Any

from .core import FAILURE, IDLE, RUNNING, SUCCESS, Action, Condition, Node, Status

__all__ = [
    "EventLog",
    "ScriptedAction",
    "ScriptedCondition",
    "ScriptedLeaf",
    "SlowHaltAction",
    "TickCounter",
    "letter",
    "parse_status",
    "status_table",
]

_BY_TEXT = {
    "S": SUCCESS,
    "SUCCESS": SUCCESS,
    "F": FAILURE,
    "FAILURE": FAILURE,
    "R": RUNNING,
    "RUNNING": RUNNING,
    "-": IDLE,
    "I": IDLE,
    "IDLE": IDLE,
}


def parse_status(s: Status | str | bool) -> Status:
    """'S'/'F'/'R' (or full names, or True/False) to a Status."""
    if isinstance(s, Status):
        return s
    if s is True:
        return SUCCESS
    if s is False:
        return FAILURE
    return _BY_TEXT[str(s).upper()]


def letter(node: Node) -> str:
    """One letter for a node's status: '-' idle, 'R' running, 'H' running-halting, 'S', 'F'."""
    if node.is_halting:
        return "H"
    return {IDLE: "-", RUNNING: "R", SUCCESS: "S", FAILURE: "F"}[node.status]


class EventLog(list[str]):
    """A list of events ("start A", "running A", "halt A") shared by several doubles."""


class ScriptedLeaf(Node):
    """Returns ``statuses[i]`` on its i-th tick, then ``final`` (default: the last one) forever.

    Counts ``ticks``, ``starts`` (ticks from a non-RUNNING status) and ``halts``, and appends
    to ``log`` if given. Not latched: it is re-ticked like a condition would be.
    """

    def __init__(
        self,
        statuses: Iterable[Status | str | bool] | str,
        name: str | None = None,
        final: Status | str | None = None,
        log: EventLog | None = None,
        halt_confirms: bool = True,
        **kw: Any,
    ) -> None:
        super().__init__(name, **kw)
        self.script = [parse_status(s) for s in statuses]
        if not self.script and final is None:
            raise ValueError("a ScriptedLeaf needs at least one status")
        self.final = parse_status(final) if final is not None else self.script[-1]
        self.log = log
        self.halt_confirms = halt_confirms
        self.ticks = 0
        self.starts = 0
        self.halts = 0

    def _next(self) -> Status:
        i = self.ticks
        self.ticks += 1
        s = self.script[i] if i < len(self.script) else self.final
        if s is FAILURE:
            self.failure_reason = f"{self.name} failed"
        return s

    def on_start(self) -> Status:
        self.starts += 1
        if self.log is not None:
            self.log.append(f"start {self.name}")
        return self._next()

    def on_running(self) -> Status:
        if self.log is not None:
            self.log.append(f"running {self.name}")
        return self._next()

    def on_halted(self) -> bool | None:
        self.halts += 1
        if self.log is not None:
            self.log.append(f"halt {self.name}")
        return None if self.halt_confirms else False


class ScriptedAction(ScriptedLeaf, Action):
    """A ScriptedLeaf that is a stateful action: its result is latched, and its start halts
    stale running siblings first (halt before start)."""


class ScriptedCondition(Condition):
    """A condition returning ``values[i]`` (truthy/falsy, or 'S'/'F') on its i-th tick, then
    the last one forever. ``set(value)`` fixes its value from now on."""

    def __init__(self, values: Iterable[Any] | str, name: str | None = None, **kw: Any) -> None:
        super().__init__(None, name, **kw)
        self.values = [v if isinstance(v, bool) else parse_status(v) is SUCCESS for v in values]
        if not self.values:
            raise ValueError("a ScriptedCondition needs at least one value")
        self.ticks = 0

    def set(self, value: bool) -> None:
        self.values = self.values[: self.ticks] + [bool(value)]

    def check(self) -> bool:
        i = self.ticks
        self.ticks += 1
        return self.values[i] if i < len(self.values) else self.values[-1]


class TickCounter(Action):
    """RUNNING for ``duration`` ticks, then ``completion``; counts ``ticks`` and ``halts``."""

    def __init__(
        self, duration: int = 1, completion: Status = SUCCESS, name: str | None = None, **kw: Any
    ) -> None:
        super().__init__(name, **kw)
        self.duration = duration
        self.completion = completion
        self.counter = 0
        self.ticks = 0
        self.halts = 0

    def on_start(self) -> Status:
        self.counter = 0
        return self.on_running()

    def on_running(self) -> Status:
        self.ticks += 1
        self.counter += 1
        if self.counter > self.duration:
            if self.completion is FAILURE:
                self.failure_reason = f"{self.name} failed"
            return self.completion
        return RUNNING

    def on_halted(self) -> None:
        self.halts += 1


class SlowHaltAction(Action):
    """RUNNING until halted; the halt is only done when ``confirm()`` is called."""

    def __init__(self, name: str | None = None, log: EventLog | None = None, **kw: Any) -> None:
        super().__init__(name, **kw)
        self.log = log
        self.starts = 0
        self.halts = 0

    def on_start(self) -> Status:
        self.starts += 1
        if self.log is not None:
            self.log.append(f"start {self.name}")
        return RUNNING

    def on_running(self) -> Status:
        return RUNNING

    def on_halted(self) -> bool:
        self.halts += 1
        if self.log is not None:
            self.log.append(f"halt {self.name}")
        return False

    def confirm(self) -> None:
        if self.log is not None:
            self.log.append(f"halted {self.name}")
        self.confirm_halted()


def status_table(
    root: Node,
    watch: Sequence[Node],
    ticks: int,
    before: Callable[[int], None] | None = None,
) -> list[str]:
    """Tick ``root`` ``ticks`` times; row i is the letters of [root, *watch] after tick i+1
    (``before(i)`` runs before tick i+1). Compare it with the expected table in a test."""
    rows = []
    for i in range(ticks):
        if before is not None:
            before(i)
        root.tick()
        rows.append(" ".join(letter(n) for n in (root, *watch)))
    return rows
