"""Decorators: one child, one rule each. ``Inverter(child)`` or ``Inverter(child, name=...)``.

- :class:`Inverter` SUCCESS <-> FAILURE; :class:`ForceSuccess` / :class:`ForceFailure`.
- :class:`Retry` (n attempts in all, -1 forever) restarts a failing child;
  :class:`Repeat` (n successes in all, -1 forever) restarts a succeeding child, within the same
  tick (BehaviorTree.CPP), except with n = -1 for a child that finished in the tick it started:
  then the decorator returns RUNNING and restarts it on the next tick (no endless tick).
- :class:`Timeout` halts its child and fails when ``duration`` seconds on the node's clock
  have passed since the child started (inject a ManualClock or the simulation clock);
  :class:`Delay` waits ``delay_msec`` before ticking its child.
- :class:`RunOnce` ticks its child until it finishes once, then is SKIPPED (``then_skip``) or
  returns that result forever.
- :class:`KeepRunningUntilFailure` restarts a succeeding child and stays RUNNING.
- :class:`Precondition` ticks its child only if a script is true; :class:`LoopInt` (and
  LoopDouble, LoopString, LoopBool) runs its child once per element of a queue;
  :class:`SkipUnlessUpdated` / :class:`WaitValueUpdate` tick the child only after a blackboard
  entry was written.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar

from .blackboard import MISSING, InOutPort, InputPort, OutputPort, Port, convert, is_key_reference
from .clock import wake_later
from .core import FAILURE, IDLE, RUNNING, SKIPPED, SUCCESS, Branch, BTError, Node, Status
from .errors import ScriptError
from .script import ScriptPort, truthy

__all__ = [
    "Decorator",
    "Delay",
    "ForceFailure",
    "ForceSuccess",
    "Inverter",
    "KeepRunningUntilFailure",
    "LoopBool",
    "LoopDouble",
    "LoopInt",
    "LoopString",
    "Precondition",
    "Repeat",
    "Retry",
    "RunOnce",
    "SkipUnlessUpdated",
    "Timeout",
    "WaitValueUpdate",
]


class Decorator(Branch):
    """Base of decorators: exactly one child."""

    __slots__ = ()
    kind = "Decorator"

    def __init__(self, child: Node, name: str | None = None, **kw: Any) -> None:
        super().__init__(name, **kw)
        self.add_child(child)

    @property
    def child(self) -> Node:
        return self.children[0]


class Inverter(Decorator):
    """SUCCESS becomes FAILURE and FAILURE becomes SUCCESS; RUNNING and SKIPPED stay."""

    __slots__ = ()

    def update(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is RUNNING or s is SKIPPED:
            return s
        if s is SUCCESS:
            self.failure_reason = f"{c.name} succeeded (inverted)"
            return self.done(FAILURE)
        self.failure_reason = ""
        return self.done(SUCCESS)


class ForceSuccess(Decorator):
    """RUNNING and SKIPPED stay; any completion is SUCCESS."""

    __slots__ = ()

    def update(self) -> Status:
        s = self.children[0].tick()
        if s is RUNNING or s is SKIPPED:
            return s
        self.failure_reason = ""
        return self.done(SUCCESS)


class ForceFailure(Decorator):
    """RUNNING and SKIPPED stay; any completion is FAILURE (with the child's reason, if any)."""

    __slots__ = ()

    def update(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is RUNNING or s is SKIPPED:
            return s
        self.failure_reason = (
            c.failure_reason if s is FAILURE and c.failure_reason else f"{self.name}: forced failure"
        )
        return self.done(FAILURE)


class _Loop(Decorator):
    """Shared logic of Retry and Repeat: restart the child on ``_again`` up to ``n`` times."""

    __slots__ = ("n", "count", "n_key")
    _again: Status = FAILURE

    def __init__(self, child: Node, n: int | str = -1, name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        #: ``"{key}"``: the count is read from the blackboard when an activation starts
        self.n_key = n if isinstance(n, str) and is_key_reference(n) else None
        self.n = -1 if self.n_key is not None else self._checked(int(n))
        self.count = 0

    def _checked(self, n: int) -> int:
        if n != -1 and n < 1:
            raise ValueError(f"{self.name}: n must be -1 (forever) or at least 1, not {n}")
        return n

    def clear(self) -> None:
        self.count = 0

    def update(self) -> Status:
        c = self.children[0]
        if self.n_key is not None and self.count == 0 and c.status is not RUNNING:
            key = self.n_key[1:-1]
            try:
                self.n = self._checked(int(self.require_blackboard()[key]))
            except (KeyError, ValueError, TypeError) as exc:
                self.failure_reason = f"{self.name}: the count in {{{key}}}: {exc}"
                return self.done(FAILURE)
        while True:
            fresh = c.status is not RUNNING
            s = c.tick()
            if s is RUNNING:
                return RUNNING
            if s is SKIPPED:
                self.reset_children()
                return SKIPPED
            if s is not self._again:
                self.failure_reason = c.failure_reason if s is FAILURE else ""
                return self.done(s)
            self.count += 1
            if self.n != -1 and self.count >= self.n:
                self.failure_reason = c.failure_reason if s is FAILURE else ""
                return self.done(s)
            self.reset_children()
            if self.n == -1 and fresh:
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

    def clear(self) -> None:
        self._started = None

    def update(self) -> Status:
        now = self.clock.now()
        if self._started is None:
            self._started = now
            wake_later(self.clock, self.request_tick, self.duration)
        elif now - self._started >= self.duration:
            self.failure_reason = f"{self.children[0].name} timed out after {self.duration:g} s"
            return self.finish(FAILURE)
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return s
        self.failure_reason = c.failure_reason if s is FAILURE else ""
        return self.done(s)


class Delay(Decorator):
    """Delay(child, delay_msec): RUNNING for ``delay_msec`` milliseconds on the node's clock,
    then tick the child (and return what it returns). BehaviorTree.CPP: ``Delay``."""

    __slots__ = ("delay_msec", "_until")

    def __init__(self, child: Node, delay_msec: float, name: str | None = None, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        if delay_msec < 0:
            raise ValueError(f"{self.name}: delay_msec must not be negative")
        self.delay_msec = float(delay_msec)
        self._until: float | None = None

    def clear(self) -> None:
        self._until = None

    def update(self) -> Status:
        now = self.clock.now()
        if self._until is None:
            self._until = now + self.delay_msec / 1000.0
            wake_later(self.clock, self.request_tick, self.delay_msec / 1000.0)
        if now < self._until:
            return RUNNING
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return s
        self.failure_reason = c.failure_reason if s is FAILURE else ""
        return self.done(s)


class RunOnce(Decorator):
    """Tick the child until it finishes once; afterwards SKIPPED (``then_skip``, the default as
    in BehaviorTree.CPP) or that result, without ticking it again (until ``reset()``). A halt
    before it finished lets it run again."""

    __slots__ = ("result", "then_skip")

    def __init__(self, child: Node, name: str | None = None, then_skip: bool = True, **kw: Any) -> None:
        super().__init__(child, name, **kw)
        self.result: Status = IDLE
        self.then_skip = then_skip

    def reset(self) -> None:
        super().reset()
        self.result = IDLE

    def update(self) -> Status:
        if self.result is not IDLE:
            return SKIPPED if self.then_skip else self.result
        c = self.children[0]
        s = c.tick()
        if s is SUCCESS or s is FAILURE:
            self.result = s
            self.failure_reason = c.failure_reason if s is FAILURE else ""
            return self.done(s)
        return s


class KeepRunningUntilFailure(Decorator):
    """RUNNING while the child runs or succeeds (a success restarts it next tick); FAILURE
    when it fails."""

    __slots__ = ()

    def update(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is FAILURE:
            self.failure_reason = c.failure_reason
            return self.done(FAILURE)
        if s is SUCCESS:
            self.reset_children()
        elif s is SKIPPED:
            return SKIPPED
        return RUNNING


class Precondition(Decorator):
    """Precondition(child, if_="x > 3", else_=FAILURE): tick the child only when the script is
    true (checked once per activation: not again while the child runs); otherwise return
    ``else_``. BehaviorTree.CPP: ``Precondition`` (ports ``if``, ``else``)."""

    __slots__ = ("_if", "_running")
    ports = (
        InputPort("if", str, description="script: tick the child when it is true"),
        InputPort("else", Status, FAILURE, "the status returned when the script is false"),
    )

    def __init__(
        self,
        child: Node,
        if_: str | None = None,
        else_: Status | str | None = None,
        name: str | None = None,
        enums: Mapping[str, int] | None = None,
        **kw: Any,
    ) -> None:
        remap = dict(kw.pop("remap", None) or {})
        if if_ is not None:
            remap["if"] = if_
        if else_ is not None:
            remap["else"] = else_.value if isinstance(else_, Status) else else_
        super().__init__(child, name, remap=remap, **kw)
        self._if = ScriptPort(self, "if", enums)
        self._running = False

    def clear(self) -> None:
        self._running = False

    def update(self) -> Status:
        if not self._running:
            bb = self.require_blackboard()
            try:
                ok = truthy(self._if.get(self)(bb))
            except ScriptError as exc:
                self.failure_reason = f"{self.name}: {exc}"
                return FAILURE
            if not ok:
                otherwise: Status = self.get_input("else")
                if otherwise is FAILURE:
                    self.failure_reason = f"{self.name}: {self._if.get(self).source} is false"
                return otherwise
            self._running = True
        c = self.children[0]
        s = c.tick()
        if s is RUNNING:
            return RUNNING
        self._running = False
        self.failure_reason = c.failure_reason if s is FAILURE else ""
        return self.done(s) if s is not SKIPPED else s


class _LoopQueue(Decorator):
    """Base of LoopInt, LoopDouble, LoopString and LoopBool (BehaviorTree.CPP ``LoopNode``)."""

    __slots__ = ("_static", "_queue", "_child_running")
    item: ClassVar[type] = object

    def __init__(self, child: Node, queue: Any = None, name: str | None = None, **kw: Any) -> None:
        remap = dict(kw.pop("remap", None) or {})
        if queue is not None:
            remap["queue"] = queue if isinstance(queue, str) else ";".join(_item_text(v) for v in queue)
        super().__init__(child, name, remap=remap, **kw)
        raw = self.remap.get("queue", MISSING)
        self._static: list[Any] | None = None
        if isinstance(raw, str) and not is_key_reference(raw):
            self._static = self._parse(raw)
        self._queue: deque[Any] | None = None
        self._child_running = False

    def _parse(self, text: str) -> list[Any]:
        try:
            return [convert(self.item, part) for part in text.split(";") if part != ""]
        except ValueError as exc:
            raise BTError(f"{self.name}: queue {text!r}: {exc}") from None

    def clear(self) -> None:
        self._child_running = False

    def _shared_queue(self) -> deque[Any] | None:
        """The queue to pop from: a deque on the blackboard is shared (popped in place)."""
        if self._static is not None:
            return self._queue
        value = self.get_input("queue")
        if isinstance(value, deque):
            return value
        if self._queue is None:
            if isinstance(value, str):
                self._queue = deque(self._parse(value))
            elif isinstance(value, list | tuple):
                self._queue = deque(value)
            else:
                raise BTError(f"{self.name}: port queue holds {value!r}, not a queue, a list or a string")
        return self._queue

    def update(self) -> Status:
        if self.status is not RUNNING:
            self._child_running = False
            self._queue = deque(self._static) if self._static is not None else None
        popped = False
        if not self._child_running:
            q = self._shared_queue()
            if q:
                self.set_output("value", q.popleft())
                popped = True
        if not popped and not self._child_running:
            empty: Status = self.get_input("if_empty")
            self._queue = None
            return self.done(empty) if empty is not SKIPPED else SKIPPED
        c = self.children[0]
        s = c.tick()
        self._child_running = s is RUNNING
        if s is SUCCESS or s is FAILURE:
            self.reset_children()
        if s is FAILURE:
            self.failure_reason = c.failure_reason
            self._queue = None
            return self.done(FAILURE)
        return RUNNING


def _item_text(v: Any) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


def _loop(name: str, item: type) -> type[_LoopQueue]:
    ports: tuple[Port, ...] = (
        InOutPort("queue", object, description="a shared queue (deque), a list, or 'a;b;c'"),
        InputPort("if_empty", Status, SUCCESS, "status when the queue is empty: SUCCESS, FAILURE or SKIPPED"),
        OutputPort("value", item, "the element popped for this run of the child"),
    )
    doc = (f"BehaviorTree.CPP ``{name}``: pop one element of ``queue`` into ``value`` and run the child; "
           "RUNNING until the queue is empty (then ``if_empty``); FAILURE when the child fails.")
    return type(name, (_LoopQueue,), {"__slots__": (), "item": item, "ports": ports, "__doc__": doc})


LoopInt = _loop("LoopInt", int)
LoopDouble = _loop("LoopDouble", float)
LoopString = _loop("LoopString", str)
LoopBool = _loop("LoopBool", bool)


def entry_key(node: Node, port: str = "entry") -> str:
    """The blackboard key named by port ``entry`` (``"{key}"`` or ``"key"``)."""
    raw = node.remap.get(port)
    if not isinstance(raw, str) or not raw:
        raise BTError(f"{node.name}: port {port!r} must name a blackboard entry")
    return raw[1:-1] if is_key_reference(raw) else raw


class _EntryUpdated(Decorator):
    """Base of SkipUnlessUpdated and WaitValueUpdate (BehaviorTree.CPP ``EntryUpdatedDecorator``)."""

    __slots__ = ("_key", "_seen", "_running")
    ports = (InputPort("entry", object, description="the blackboard entry to watch, {key} or key"),)
    if_not_updated: ClassVar[Status] = SKIPPED

    def __init__(self, child: Node, entry: str | None = None, name: str | None = None, **kw: Any) -> None:
        remap = dict(kw.pop("remap", None) or {})
        if entry is not None:
            remap["entry"] = entry
        super().__init__(child, name, remap=remap, **kw)
        self._key = entry_key(self)
        self._seen = 0
        self._running = False

    def clear(self) -> None:
        self._running = False

    def update(self) -> Status:
        c = self.children[0]
        if not self._running:
            bb = self.require_blackboard()
            seq = bb.sequence_id(self._key)
            if seq is None or seq == self._seen:
                return self.if_not_updated
            self._seen = seq
        s = c.tick()
        self._running = s is RUNNING
        if s is SUCCESS or s is FAILURE:
            self.failure_reason = c.failure_reason if s is FAILURE else ""
            return self.done(s)
        return s


class SkipUnlessUpdated(_EntryUpdated):
    """Tick the child only if ``entry`` was written since the last time it was; else SKIPPED."""

    __slots__ = ()
    if_not_updated = SKIPPED


class WaitValueUpdate(_EntryUpdated):
    """RUNNING until ``entry`` is written (since the last time the child ran), then tick the child."""

    __slots__ = ()
    if_not_updated = RUNNING
