"""Decorators: one child, one rule each. ``Inverter(child)`` or ``Inverter(child, name=...)``.

- :class:`Inverter` SUCCESS <-> FAILURE; :class:`ForceSuccess` / :class:`ForceFailure`.
- :class:`Retry` (n attempts in all, -1 forever) restarts a failing child;
  :class:`Repeat` (n successes in all, -1 forever) restarts a succeeding child. A child that
  fails/succeeds on its first tick is restarted within the same tick (BehaviorTree.CPP);
  one that had been RUNNING is restarted on the next tick, as is every restart when n is -1.
- :class:`Timeout` halts its child and fails when ``duration`` seconds on the node's clock
  have passed since the child started (inject a ManualClock or the simulation clock).
- :class:`RunOnce` ticks its child until it finishes once, then returns that result forever.
- :class:`KeepRunningUntilFailure` restarts a succeeding child and stays RUNNING.
"""

from __future__ import annotations

from typing import Any

from .core import FAILURE, IDLE, RUNNING, SUCCESS, Node, Status

__all__ = [
    "Decorator",
    "ForceFailure",
    "ForceSuccess",
    "Inverter",
    "KeepRunningUntilFailure",
    "Repeat",
    "Retry",
    "RunOnce",
    "Timeout",
]


class Decorator(Node):
    """Base of decorators: exactly one child."""

    __slots__ = ("_pending",)
    kind = "Decorator"

    def __init__(self, child: Node, name: str | None = None, **kw: Any) -> None:
        super().__init__(name, **kw)
        self._pending: Status | None = None
        self.children.append(self._adopt(child))

    @property
    def child(self) -> Node:
        return self.children[0]

    def _reset_memory(self) -> None:
        self._pending = None
        self._epoch += 1
        self._waiting = False

    def _restart_child(self) -> None:
        """Make the next tick of the child a fresh start (BehaviorTree.CPP resetChild)."""
        self._epoch += 1

    def _finish(self, result: Status) -> Status:
        c = self.children[0]
        if c.status is RUNNING:
            c.halt()
            if c._halting:
                self._pending = result
                self._waiting = True
                return RUNNING
        self._reset_memory()
        return result

    def _poll(self) -> Status | None:
        c = self.children[0]
        if c._halting and not c.poll_halt():
            return RUNNING if self._pending is not None else None
        self._waiting = False
        p = self._pending
        if p is not None:
            self._reset_memory()
            return p
        return None


class Inverter(Decorator):
    """SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING stays RUNNING."""

    __slots__ = ()

    def _tick(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return RUNNING
        self._epoch += 1
        if s is SUCCESS:
            self.failure_reason = f"{c.name} succeeded (inverted)"
            return FAILURE
        self.failure_reason = ""
        return SUCCESS


class ForceSuccess(Decorator):
    """RUNNING stays RUNNING; any completion is SUCCESS."""

    __slots__ = ()

    def _tick(self) -> Status:
        s = self.children[0].tick()
        if s is RUNNING:
            return RUNNING
        self._epoch += 1
        self.failure_reason = ""
        return SUCCESS


class ForceFailure(Decorator):
    """RUNNING stays RUNNING; any completion is FAILURE (with the child's reason, if any)."""

    __slots__ = ()

    def _tick(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return RUNNING
        self._epoch += 1
        self.failure_reason = (
            c.failure_reason if s is FAILURE and c.failure_reason else f"{self.name}: forced failure"
        )
        return FAILURE


class _Loop(Decorator):
    """Shared logic of Retry and Repeat: restart the child on ``_again`` up to ``n`` times."""

    __slots__ = ("n", "count")
    _again: Status = FAILURE
    _stop: Status = SUCCESS

    def __init__(self, child: Node, n: int = -1, name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        if n != -1 and n < 1:
            raise ValueError(f"{self.name}: n must be -1 (forever) or at least 1, not {n}")
        self.n = int(n)
        self.count = 0

    def _reset_memory(self) -> None:
        super()._reset_memory()
        self.count = 0

    def _tick(self) -> Status:
        c = self.children[0]
        while True:
            fresh = c.status is not RUNNING
            s = c.tick()
            if s is RUNNING:
                return RUNNING
            if s is not self._again:
                self.failure_reason = c.failure_reason if s is FAILURE else ""
                self._reset_memory()
                return s
            self.count += 1
            if self.n != -1 and self.count >= self.n:
                self.failure_reason = c.failure_reason if s is FAILURE else ""
                self._reset_memory()
                return s
            self._restart_child()
            if self.n == -1 or not fresh:
                return RUNNING


class Retry(_Loop):
    """Retry(child, n): restart a failing child; FAILURE after ``n`` failed attempts in all
    (-1: forever); SUCCESS as soon as the child succeeds. BehaviorTree.CPP: RetryUntilSuccessful."""

    __slots__ = ()
    _again = FAILURE


class Repeat(_Loop):
    """Repeat(child, n): restart a succeeding child; SUCCESS after ``n`` successes in all
    (-1: forever); FAILURE as soon as the child fails."""

    __slots__ = ()
    _again = SUCCESS


class Timeout(Decorator):
    """Timeout(child, duration): FAILURE ("timed out after X s") and the child halted once
    ``duration`` seconds on this node's clock have passed since the child started."""

    __slots__ = ("duration", "_started")

    def __init__(self, child: Node, duration: float, name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        if duration < 0:
            raise ValueError(f"{self.name}: duration must not be negative")
        self.duration = float(duration)
        self._started: float | None = None

    def _reset_memory(self) -> None:
        super()._reset_memory()
        self._started = None

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll()
            if r is not None:
                return r
        now = self.clock.now()
        if self._started is None:
            self._started = now
        elif now - self._started >= self.duration:
            self.failure_reason = f"{self.children[0].name} timed out after {self.duration:g} s"
            return self._finish(FAILURE)
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return RUNNING
        self.failure_reason = c.failure_reason if s is FAILURE else ""
        self._reset_memory()
        return s


class RunOnce(Decorator):
    """Tick the child until it finishes once; afterwards return that result without ticking
    it again (until ``reset()``). A halt before it finished lets it run again."""

    __slots__ = ("result",)

    def __init__(self, child: Node, name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        self.result: Status = IDLE

    def reset(self) -> None:
        super().reset()
        self.result = IDLE

    def _tick(self) -> Status:
        if self.result is not IDLE:
            return self.result
        c = self.children[0]
        s = c.tick()
        if s is not RUNNING:
            self.result = s
            self.failure_reason = c.failure_reason if s is FAILURE else ""
            self._epoch += 1
        return s


class KeepRunningUntilFailure(Decorator):
    """RUNNING while the child runs or succeeds (a success restarts it next tick); FAILURE
    when it fails."""

    __slots__ = ()

    def _tick(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is FAILURE:
            self.failure_reason = c.failure_reason
            self._epoch += 1
            return FAILURE
        if s is SUCCESS:
            self._restart_child()
        return RUNNING
