"""SimClock: simulated time stepped at a fixed dt, in real time or accelerated.

The clock implements the driver ``SkillClock`` protocol (``now()``, ``async sleep()``) in simulated
seconds. A stepping task, started by ``start()`` (or ``async with clock``, or ``acquire()``),
advances time one step of ``dt`` at a time; every step calls the registered step callbacks in
ascending ``order`` (``CONTROL`` laws, then ``PHYSICS`` = pybullet's stepSimulation, then
``SAMPLE``) at ``now() == k * dt``, then time advances to ``(k + 1) * dt`` and every sleeper whose
deadline has come is woken. The stepping task then yields to the loop, so a woken sleeper runs
at exactly its simulated deadline, before any further step.

``speed``: 1.0 is real time, ``k`` is k times real time, ``math.inf`` is as fast as possible.
Paced modes (finite speed) schedule step ``k`` at the absolute monotonic instant
``t0 + k * dt / speed``, so they do not drift: a late wake-up is caught up by the next burst.
Everything shares one asyncio loop with OPC UA servers and clients, so the stepping task never
runs for longer than ``budget_s`` (1 ms), nor more than ``burst_steps`` (8) steps, without yielding
to the loop: accelerated, simulated time advances by at most ``burst_steps * dt`` (33 ms) per loop
iteration, so other tasks (a network round trip takes a few iterations) see time move smoothly.

Timeouts in simulated time: ``await clock.wait_for(aw, seconds)``.
"""

from __future__ import annotations

import asyncio
import contextlib
import heapq
import itertools
import logging
import math
import time
from collections.abc import Awaitable, Callable, Mapping
from typing import Any, TypeVar

__all__ = ["CONTROL", "PHYSICS", "SAMPLE", "SimClock", "StepCallback"]

log = logging.getLogger(__name__)

CONTROL = 0
"""Order of control laws: they read the last sample and set motor commands."""
PHYSICS = 50
"""Order of pybullet's stepSimulation."""
SAMPLE = 100
"""Order of samplers: they read the simulation after the physics step."""

StepCallback = Callable[[], None]
T = TypeVar("T")

_WAKE_YIELDS = 3
"""Loop iterations given to woken sleepers (a wake-up may pass through a Task or two)."""


class SimClock:
    """Simulated time at a fixed step ``dt``; see the module docstring for the contract."""

    def __init__(self, dt: float = 1.0 / 240.0, speed: float = 1.0, *, budget_s: float = 0.001,
                 burst_steps: int = 8) -> None:
        if not dt > 0 or math.isinf(dt):
            raise ValueError(f"dt must be a positive number of seconds, not {dt!r}")
        if not speed > 0:
            raise ValueError(f"speed must be > 0 (1.0 = real time, math.inf = as fast as possible), not {speed!r}")
        self.dt = float(dt)
        self.speed = float(speed)
        self.budget_s = float(budget_s)
        self.burst_steps = max(1, int(burst_steps))
        self._steps = 0
        self._callbacks: list[tuple[int, int, StepCallback]] = []
        self._calls: tuple[StepCallback, ...] = ()  # the callbacks in order, rebuilt on change
        self._seq = itertools.count()
        self._sleepers: list[tuple[int, int, asyncio.Future[None]]] = []
        self._task: asyncio.Task[None] | None = None
        self._users = 0
        self._auto_started = False
        self.wall_started = 0.0
        """perf_counter() when stepping started (for real-time factor and drift figures)."""
        self.sim_started = 0.0

    # -- construction from a device file ---------------------------------------------------

    @classmethod
    def from_options(cls, sim: Mapping[str, Any]) -> SimClock:
        """A clock from a device file's ``sim:`` block: ``dt`` (s) and ``speed``.

        ``speed`` is a number (1.0 = real time), ``"realtime"``, or ``"max"`` (as fast as possible).
        """
        return cls(dt=float(sim.get("dt", 1.0 / 240.0)), speed=parse_speed(sim.get("speed", 1.0)))

    # -- the SkillClock protocol ------------------------------------------------------------------

    @property
    def steps(self) -> int:
        """Steps taken so far; ``now() == steps * dt``."""
        return self._steps

    def now(self) -> float:
        """Simulated seconds since the clock was made."""
        return self._steps * self.dt

    async def sleep(self, seconds: float) -> None:
        """Wait ``seconds`` of simulated time (at least one step for any positive value).

        Wakes after the first step that reaches ``now() + seconds``; a non-positive value just
        yields to the loop. Sleepers wait while the clock is stopped.
        """
        if not seconds > 0:
            await asyncio.sleep(0)
            return
        if math.isinf(seconds):
            await asyncio.get_running_loop().create_future()
            return
        deadline = self._steps + max(1, math.ceil(seconds / self.dt - 1e-9))
        await self._wait_step(deadline)

    async def sleep_until(self, t: float) -> None:
        """Wait until ``now() >= t`` (simulated seconds)."""
        deadline = math.ceil(t / self.dt - 1e-9)
        if deadline <= self._steps:
            await asyncio.sleep(0)
            return
        await self._wait_step(deadline)

    async def _wait_step(self, deadline: int) -> None:
        fut: asyncio.Future[None] = asyncio.get_running_loop().create_future()
        heapq.heappush(self._sleepers, (deadline, next(self._seq), fut))
        try:
            await fut
        finally:
            if not fut.done():
                fut.cancel()  # removed lazily when its deadline comes

    async def wait_for(self, aw: Awaitable[T], seconds: float) -> T:
        """``asyncio.wait_for`` with a timeout in simulated seconds; raises TimeoutError."""
        task = asyncio.ensure_future(aw)
        timer = asyncio.ensure_future(self.sleep(seconds))
        try:
            done, _ = await asyncio.wait({task, timer}, return_when=asyncio.FIRST_COMPLETED)
            if task in done:
                return task.result()
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task
            raise TimeoutError(f"timed out after {seconds} s of simulated time")
        finally:
            timer.cancel()
            if not task.done():
                task.cancel()

    # -- step callbacks --------------------------------------------------------------------

    def add_step_callback(self, fn: StepCallback, order: int = CONTROL) -> Callable[[], None]:
        """Call ``fn()`` every step, in ascending ``order``; returns a function that removes it."""
        entry = (order, next(self._seq), fn)
        self._callbacks.append(entry)
        self._callbacks.sort(key=lambda e: (e[0], e[1]))
        self._calls = tuple(e[2] for e in self._callbacks)

        def remove() -> None:
            if entry in self._callbacks:
                self._callbacks.remove(entry)
                self._calls = tuple(e[2] for e in self._callbacks)

        return remove

    def _remove_failed(self, fn: StepCallback) -> None:
        self._callbacks = [e for e in self._callbacks if e[2] is not fn]
        self._calls = tuple(e[2] for e in self._callbacks)

    def step(self, n: int = 1) -> int:
        """Take ``n`` steps now, synchronously (for the stepping task and manual use).

        Returns how many sleepers were woken; stops early after the step that woke one.
        """
        woken = 0
        for _ in range(n):
            for fn in self._calls:
                try:
                    fn()
                except Exception:
                    log.exception("step callback %r failed; removed", fn)
                    self._remove_failed(fn)
            self._steps += 1
            woken = self._wake()
            if woken:
                break
        return woken

    def _wake(self) -> int:
        woken = 0
        sleepers = self._sleepers
        while sleepers and sleepers[0][0] <= self._steps:
            _, _, fut = heapq.heappop(sleepers)
            if not fut.done():
                fut.set_result(None)
                woken += 1
        return woken

    # -- the stepping task -----------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._task is not None and not self._task.done()

    def start(self) -> None:
        """Start stepping on the running loop (idempotent)."""
        if self.running:
            return
        self._task = asyncio.get_running_loop().create_task(self._run(), name=f"SimClock(speed={self.speed})")

    async def stop(self) -> None:
        """Stop stepping; sleepers stay asleep until the clock runs again."""
        task, self._task = self._task, None
        self._auto_started = False
        if task is not None and not task.done():
            task.cancel()
            with contextlib.suppress(asyncio.CancelledError):
                await task

    def acquire(self) -> None:
        """A user (a driver) needs the clock running: start it if it is not (then it is ours)."""
        self._users += 1
        if not self.running:
            self.start()
            self._auto_started = True

    async def release(self) -> None:
        """A user is done; the last one stops the clock if ``acquire`` started it."""
        self._users = max(0, self._users - 1)
        if self._users == 0 and self._auto_started:
            await self.stop()

    async def __aenter__(self) -> SimClock:
        self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.stop()

    def lag(self) -> float:
        """Simulated seconds behind the paced schedule since stepping started (0 when accelerated).

        Positive: late (the loop was busy); it returns to within a step once caught up.
        """
        if math.isinf(self.speed) or not self.running:
            return 0.0
        return (time.perf_counter() - self.wall_started) * self.speed - (self.now() - self.sim_started)

    def realtime_factor(self) -> float:
        """Simulated seconds per wall second since stepping started."""
        wall = time.perf_counter() - self.wall_started
        return (self.now() - self.sim_started) / wall if wall > 0 else 0.0

    async def _run(self) -> None:
        self.wall_started = time.perf_counter()
        self.sim_started = self.now()
        if math.isinf(self.speed):
            await self._run_fast()
        else:
            await self._run_paced()

    async def _run_fast(self) -> None:
        clock = time.perf_counter
        burst = self.burst_steps
        while True:
            end = clock() + self.budget_s
            woken, n = 0, 0
            while not woken and n < burst and clock() < end:
                woken = self.step()
                n += 1
            for _ in range(_WAKE_YIELDS if woken else 1):
                await asyncio.sleep(0)
            await _breathe()

    async def _run_paced(self) -> None:
        clock = time.perf_counter
        period = self.dt / self.speed
        base_time, base_step = clock(), self._steps
        while True:
            now = clock()
            due = base_step + math.floor((now - base_time) / period)
            end = now + self.budget_s
            woken = 0
            n = 0
            while self._steps < due and not woken and n < self.burst_steps:
                woken = self.step()
                n += 1
                if clock() >= end:
                    break
            if woken or self._steps < due:
                for _ in range(_WAKE_YIELDS if woken else 1):
                    await asyncio.sleep(0)
                continue
            next_time = base_time + (self._steps + 1 - base_step) * period
            await asyncio.sleep(max(0.0, next_time - clock()))


#: Accelerated clocks never leave the loop idle, and a loop that never waits keeps the GIL from
#: other threads: asyncua builds a server's standard address space in a worker thread, which
#: took 45 s instead of 1 s beside a running accelerated axis. Every ``_BREATH_EVERY`` seconds
#: all accelerated clocks of the process sleep together for ``_BREATH`` seconds, so the loop waits
#: in epoll and threads get the GIL (a worker keeps it for up to the 5 ms switch interval).
_BREATH_EVERY = 0.01
_BREATH = 0.0005
_breath_window = [0.0, 0.0]  # start of the next window, end of the current one


async def _breathe() -> None:
    now = time.perf_counter()
    if now >= _breath_window[0]:
        _breath_window[0] = now + _BREATH_EVERY
        _breath_window[1] = now + _BREATH
    if now < _breath_window[1]:
        await asyncio.sleep(_breath_window[1] - now)


def parse_speed(value: Any) -> float:
    """``1.0``/``"realtime"`` -> 1.0, ``"max"``/``"fast"``/``inf`` -> math.inf, numbers as given."""
    if isinstance(value, str):
        word = value.strip().lower()
        if word in ("realtime", "real-time", "real_time"):
            return 1.0
        if word in ("max", "fast", "inf", "unlimited"):
            return math.inf
        try:
            value = float(word.rstrip("x"))
        except ValueError:
            raise ValueError(f"sim speed must be a number, 'realtime' or 'max', not {value!r}") from None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"sim speed must be a positive number, 'realtime' or 'max', not {value!r}")
    return float(value)
