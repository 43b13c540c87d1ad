"""TickLoop: ticks a tree when something changes, and at least every ``period``.

The loop is the bt :class:`~opcua_skills.bt.runner.Runner`; wake-ups come from ``request_tick()`` (leaves whose calls finished, halts confirmed) and from
whoever calls :meth:`TickLoop.wake` (the module, on every subscribed data change and every
connection change), so a condition flip is acted upon within one notification plus one tick.
Several wake-ups before the loop runs give one tick. Cancelling ``run()`` halts the tree and
waits for the halt to complete (bounded by the nodes' halt timeouts) before re-raising.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..bt.blackboard import Blackboard
from ..bt.core import FAILURE, Node, Status
from ..bt.runner import Runner

__all__ = ["RunResult", "TickLoop", "TraceEntry"]


@dataclass(frozen=True)
class TraceEntry:
    """A node changed status: seconds since the run began, the node's path, status, reason."""

    t: float
    path: str
    status: str
    reason: str = ""

    def __str__(self) -> str:
        r = f"  ({self.reason})" if self.reason else ""
        return f"{self.t * 1000:9.1f} ms  {self.path}: {self.status}{r}"


@dataclass
class RunResult:
    """The outcome of one run: final status and reason, the trace and the timing."""

    status: Status
    failure_reason: str = ""
    trace: list[TraceEntry] = field(default_factory=list)
    ticks: int = 0
    duration: float = 0.0
    tick_durations: list[float] = field(default_factory=list)
    halt_timeouts: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return self.status is Status.SUCCESS

    def __str__(self) -> str:
        why = f": {self.failure_reason}" if self.failure_reason else ""
        return f"{self.status}{why} after {self.duration:.3f} s, {self.ticks} ticks"


class _TimedRunner(Runner):
    """The bt Runner, timing every tick."""

    def __init__(self, *args: Any, **kw: Any) -> None:
        super().__init__(*args, **kw)
        self.durations: list[float] = []

    def tick_once(self) -> Status:
        ts = time.perf_counter()
        status = super().tick_once()
        self.durations.append(time.perf_counter() - ts)
        return status


class TickLoop:
    """One run of a tree on the bt :class:`Runner`, with a trace and timing (see module doc)."""

    def __init__(self, tree: Node, *, blackboard: Blackboard | None = None, period: float = 0.1,
                 timeout: float | None = None, trace: bool = True,
                 on_tick: Callable[[Node, Status], Any] | None = None) -> None:
        self.tree = tree
        self.blackboard = blackboard
        self.period = period
        self.timeout = timeout
        self.trace_enabled = trace
        self.on_tick = on_tick
        self.runner: _TimedRunner | None = None
        self._previous: dict[int, tuple[Status, str]] = {}
        self._t0 = 0.0
        self.result = RunResult(Status.IDLE)

    def wake(self) -> None:
        """Ask for a tick soon (safe to call from any callback on the loop)."""
        if self.runner is not None:
            self.runner.wake()

    def _visit(self, tree: Node) -> None:
        if self.trace_enabled:
            self._trace()
        if self.on_tick is not None:
            self.on_tick(tree, tree.status)

    def _trace(self) -> None:
        now = time.perf_counter() - self._t0
        prev = self._previous
        for n in self.tree.iterate():
            key = id(n)
            cur = (n.status, n.failure_reason)
            if prev.get(key) != cur:
                old = prev.get(key)
                prev[key] = cur
                if old is None and n.status is Status.IDLE:
                    continue
                reason = n.failure_reason if n.status is FAILURE else ""
                if n.last_halt_timed_out and n.status is Status.IDLE:
                    reason = n.last_halt_reason
                self.result.trace.append(TraceEntry(now, n.path, str(n.status), reason))

    async def run(self) -> RunResult:
        """Tick until the root returns SUCCESS or FAILURE (or the timeout); returns the result."""
        tree = self.tree
        blackboard = self.blackboard if self.blackboard is not None else tree.blackboard
        runner = self.runner = _TimedRunner(tree, self.period, blackboard=blackboard)
        runner.add_visitor(self._visit)
        res = self.result = RunResult(Status.IDLE)
        self._t0 = time.perf_counter()
        try:
            res.status = await runner.run_until_done(self.timeout)
            res.failure_reason = tree.failure_reason if res.status is FAILURE else ""
        except TimeoutError:
            res.status = FAILURE
            res.failure_reason = f"{tree.name}: timed out after {self.timeout:g} s"
        except asyncio.CancelledError:
            await asyncio.shield(runner.halt())
            raise
        finally:
            res.duration = time.perf_counter() - self._t0
            res.ticks = runner.ticks
            res.tick_durations = runner.durations
            res.halt_timeouts = [f"{n.path}: {n.last_halt_reason}" for n in tree.iterate() if n.last_halt_timed_out]
            if self.trace_enabled:
                self._trace()
            runner.close()
            self.runner = None
        return res

    async def halt(self) -> None:
        """Halt the tree and wait until every pending halt is confirmed or timed out."""
        if self.runner is not None:
            await self.runner.halt()
