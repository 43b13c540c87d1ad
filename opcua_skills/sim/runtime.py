"""SimRuntime: the simulation behind one device — its clock, its world, its periodic tasks.

Clock choice (the rule every simulated driver follows): a ``SimClock`` handed in is used as is
(shared, e.g. one accelerated clock for a whole test or cell); anything else (None, a WallClock)
is replaced by the device's own ``SimClock.from_options(sim)``, so a device file alone gives a
working device. ``start()`` acquires the clock (starting it if nobody has) and ``stop()``
releases it (stopping it only if this acquisition started it), removes every step callback and
disconnects the world.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from .clock import CONTROL, SAMPLE, SimClock, StepCallback
from .world import SimWorld

__all__ = ["SimRuntime", "choose_clock"]


def choose_clock(clock: object | None, sim: Mapping[str, Any]) -> SimClock:
    """The given clock if it is a SimClock, else a new one from the ``sim:`` options."""
    return clock if isinstance(clock, SimClock) else SimClock.from_options(sim)


class SimRuntime:
    """Owns a device's world and step callbacks; shares or owns its clock (module docstring)."""

    def __init__(self, sim: Mapping[str, Any], clock: object | None = None) -> None:
        self.options = dict(sim)
        self.clock = choose_clock(clock, self.options)
        self.world: SimWorld | None = None
        self._removers: list[Callable[[], None]] = []
        self._acquired = False

    def open_world(self) -> SimWorld:
        """Connect this device's pybullet client (gravity from ``sim.gravity``) and step it."""
        if self.world is None:
            gravity = self.options.get("gravity", (0.0, 0.0, -9.81))
            self.world = SimWorld(self.clock.dt, gravity, gui=bool(self.options.get("gui", False)))
            self._removers.append(self.world.attach(self.clock))
        return self.world

    def every_step(self, fn: StepCallback, order: int = CONTROL) -> None:
        """Call ``fn`` every clock step (removed by ``stop``)."""
        self._removers.append(self.clock.add_step_callback(fn, order))

    def every(self, period_s: float, fn: StepCallback, order: int = SAMPLE) -> None:
        """Call ``fn`` every ``period_s`` simulated seconds (rounded to whole steps, at least one)."""
        n = max(1, math.ceil(period_s / self.clock.dt - 1e-9))
        count = 0

        def tick() -> None:
            nonlocal count
            count += 1
            if count >= n:
                count = 0
                fn()

        self.every_step(tick, order)

    def start(self) -> None:
        if not self._acquired:
            self._acquired = True
            self.clock.acquire()

    async def stop(self) -> None:
        while self._removers:
            self._removers.pop()()
        if self.world is not None:
            self.world.close()
            self.world = None
        if self._acquired:
            self._acquired = False
            await self.clock.release()
