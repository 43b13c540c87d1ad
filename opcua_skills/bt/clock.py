"""Clocks: where the engine reads the time (timeouts, halt deadlines, traces).

Every node has a ``clock``; the default is the monotonic wall clock. Tests and simulations inject
a :class:`ManualClock` (or any object with ``now() -> float``, e.g. the simulation's clock) so
that timeouts measure simulated time.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from typing import Protocol, runtime_checkable

__all__ = ["Clock", "ManualClock", "WallClock", "WALL_CLOCK"]


@runtime_checkable
class Clock(Protocol):
    """Anything that tells the time in seconds; only differences are meaningful."""

    def now(self) -> float: ...


class WallClock:
    """The monotonic wall clock (``time.monotonic``); ``sleep`` waits in it (asyncio)."""

    __slots__ = ()

    def now(self) -> float:
        return time.monotonic()

    async def sleep(self, seconds: float) -> None:
        await asyncio.sleep(seconds)

    def __repr__(self) -> str:
        return "WallClock()"


class ManualClock:
    """A clock that only moves when told to: ``advance(dt)`` or ``set(t)``."""

    __slots__ = ("_t",)

    def __init__(self, start: float = 0.0) -> None:
        self._t = float(start)

    def now(self) -> float:
        return self._t

    def advance(self, dt: float) -> float:
        """Move forward by ``dt`` seconds (never backwards); returns the new time."""
        if dt < 0:
            raise ValueError("a ManualClock never goes backwards")
        self._t += dt
        return self._t

    def set(self, t: float) -> None:
        if t < self._t:
            raise ValueError("a ManualClock never goes backwards")
        self._t = float(t)

    def __repr__(self) -> str:
        return f"ManualClock({self._t!r})"


WALL_CLOCK = WallClock()


def wake_later(clock: Clock, wake: Callable[[], None], seconds: float) -> None:
    """Call ``wake()`` after ``seconds`` when ``clock`` is the wall clock and an asyncio loop
    runs (a node waiting for time asks for its tick); otherwise do nothing (a manual or
    simulated clock is advanced by whoever ticks)."""
    if clock is not WALL_CLOCK:
        return
    try:
        loop = asyncio.get_running_loop()
    except RuntimeError:
        return
    loop.call_later(max(seconds, 0.0), wake)
