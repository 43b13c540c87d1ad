"""The tick loop: event-driven wake-ups plus a maximum period.

``Runner(tree, period=0.1)`` ticks the tree whenever it is woken (``wake()``, a blackboard write,
a node's ``request_tick()`` such as an AsyncAction finishing) and at least every ``period``
seconds. ``await runner.run_until_done(timeout=...)`` ticks until the root returns SUCCESS or
FAILURE; on timeout (TimeoutError) or ``stop()`` it halts the tree and waits for the halt
(bounded by the nodes' halt timeouts). Visitors are called after every tick with the tree.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any

from .blackboard import Blackboard
from .clock import WALL_CLOCK, Clock
from .core import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS, Node, Status

__all__ = ["Runner", "Visitor"]

Visitor = Callable[[Node], Any]


class Runner:
    """Ticks one tree; installs itself as the tree's wake-up target."""

    def __init__(
        self,
        tree: Node,
        period: float = 0.1,
        clock: Clock | None = None,
        blackboard: Blackboard | None = None,
    ) -> None:
        if period <= 0:
            raise ValueError("period must be positive")
        self.tree = tree
        self.period = float(period)
        self.clock: Clock = clock if clock is not None else (tree.clock or WALL_CLOCK)
        self.ticks = 0
        self.visitors: list[Visitor] = []
        self._event: asyncio.Event | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stopping = False
        self._woken = False
        tree.setup(blackboard if blackboard is not None else tree.blackboard, clock)
        assert tree.blackboard is not None
        self.blackboard: Blackboard = tree.blackboard
        self._unsubscribe = self.blackboard.subscribe(self._on_change)
        tree.set_wake(self.wake)

    # -- wake-ups --------------------------------------------------------------------------
    def _on_change(self, key: str, value: Any) -> None:
        self.wake()

    def wake(self) -> None:
        """Request a tick as soon as possible (callable from callbacks on the loop)."""
        self._woken = True
        ev = self._event
        if ev is not None:
            ev.set()

    # -- ticking ---------------------------------------------------------------------------
    def add_visitor(self, fn: Visitor) -> None:
        """``fn(tree)`` is called after every tick."""
        self.visitors.append(fn)

    def tick_once(self) -> Status:
        """One tick of the tree, then the visitors."""
        self._woken = False
        s = self.tree.tick()
        self.ticks += 1
        for v in self.visitors:
            v(self.tree)
        return s

    async def _wait(self) -> None:
        ev = self._event
        assert ev is not None
        if self._woken:
            ev.clear()
            await asyncio.sleep(0)  # let finished tasks run their callbacks first
            return
        try:
            async with asyncio.timeout(self.period):  # unlike 3.11's wait_for, never swallows a cancel
                await ev.wait()
        except TimeoutError:
            pass
        ev.clear()

    async def run_until_done(self, timeout: float | None = None) -> Status:
        """Tick until the tree returns SUCCESS, FAILURE or SKIPPED and return that.

        ``timeout`` (seconds, wall clock): halt the tree and raise TimeoutError. After
        ``stop()``: halt the tree and return IDLE.
        """
        self._loop = asyncio.get_running_loop()
        self._event = asyncio.Event()
        self._stopping = False
        deadline = None if timeout is None else self._loop.time() + timeout
        try:
            while True:
                if self._stopping:
                    await self.halt()
                    return IDLE
                s = self.tick_once()
                if s is SUCCESS or s is FAILURE or s is SKIPPED:
                    return s
                if deadline is not None and self._loop.time() >= deadline:
                    await self.halt()
                    raise TimeoutError(f"{self.tree.name} still RUNNING after {timeout:g} s")
                await self._wait()
        finally:
            self._event = None

    async def halt(self) -> None:
        """Halt the tree and wait until every pending halt is confirmed or timed out."""
        self.tree.halt()
        while self.tree.is_halting:
            if self.tree.poll_halt():
                break
            if self._event is None:
                self._event = asyncio.Event()
                try:
                    await self._wait()
                finally:
                    self._event = None
            else:
                await self._wait()
        for v in self.visitors:
            v(self.tree)

    def stop(self) -> None:
        """Ask ``run_until_done`` to halt the tree and return IDLE."""
        self._stopping = True
        self.wake()

    def close(self) -> None:
        """Detach from the tree and the blackboard."""
        self._unsubscribe()
        if self.tree.wake == self.wake:
            self.tree.set_wake(None)

    @property
    def status(self) -> Status:
        return self.tree.status

    def __repr__(self) -> str:
        running = " running" if self.tree.status is RUNNING else ""
        return f"<Runner {self.tree.name!r} ticks={self.ticks}{running}>"
