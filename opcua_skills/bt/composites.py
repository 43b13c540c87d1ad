"""Control nodes. Three kinds of sequence, named explicitly because users confuse them:

- :class:`ReactiveSequence` ticks every child from the first, on every tick (conditions guard
  the running action); a child FAILURE halts the running ones.
- :class:`Sequence` keeps its index while a child is RUNNING and resets when it finishes.
- :class:`SequenceWithMemory` (the paper's ``Sequence*``) resumes at the running child without
  re-ticking earlier ones, and forgets its index on SUCCESS, on FAILURE *and* on halt, so after
  an invariant failure the next activation checks the precondition again. (BehaviorTree.CPP's
  SequenceWithMemory keeps the index on failure; we do not, DESIGN 6.4. With that rule its
  behaviour equals :class:`Sequence`; the name states the intent.)

Fallbacks mirror them. :class:`Parallel` ticks all unfinished children. A composite never
returns SUCCESS/FAILURE while a child it halted is still halting: it reports RUNNING until the
halt is confirmed (or timed out), so the next branch never starts while the old one still moves.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .core import FAILURE, RUNNING, SUCCESS, BTError, Node, Status

__all__ = [
    "Composite",
    "Fallback",
    "Parallel",
    "ReactiveFallback",
    "ReactiveSequence",
    "Selector",
    "Sequence",
    "SequenceWithMemory",
]


class Composite(Node):
    """Base of control nodes: ``Composite(name, children)`` or ``Composite(children, name=...)``."""

    __slots__ = ("_index", "_pending")
    kind = "Control"

    def __init__(
        self,
        name: str | Iterable[Node] | None = None,
        children: Iterable[Node] = (),
        **kw: Any,
    ) -> None:
        if name is not None and not isinstance(name, str):
            children, name = name, kw.pop("name", None)
        super().__init__(name if isinstance(name, str) else None, **kw)
        self._index = 0
        self._pending: Status | None = None
        for c in children:
            self.children.append(self._adopt(c))

    def add_child(self, child: Node) -> Node:
        self.children.append(self._adopt(child))
        return child

    def add_children(self, children: Iterable[Node]) -> None:
        for c in children:
            self.add_child(c)

    def _reset_memory(self) -> None:
        self._index = 0
        self._pending = None
        self._epoch += 1
        self._waiting = False

    def _poll_waiting(self) -> Status | None:
        """Poll halting children. RUNNING: still waiting for a halt before a decided result;
        a Status: the result decided earlier, now that the halts are done; None: go on ticking."""
        still = False
        for c in self.children:
            if c._halting and not c.poll_halt():
                still = True
        if still:
            return RUNNING if self._pending is not None else None
        self._waiting = False
        p = self._pending
        if p is not None:
            self._reset_memory()
            return p
        return None

    def _finish(self, result: Status) -> Status:
        """Halt the running children, then return ``result`` (RUNNING while a halt is pending)."""
        pending = False
        for c in self.children:
            if c.status is RUNNING:
                c.halt()
                if c._halting:
                    pending = True
        if pending:
            self._pending = result
            self._waiting = True
            return RUNNING
        self._reset_memory()
        return result

    def _halt_others(self, keep: Node) -> None:
        for c in self.children:
            if c is not keep and c.status is RUNNING:
                c.halt()
                if c._halting:
                    self._waiting = True


def _reason(child: Node) -> str:
    return child.failure_reason or f"{child.name} failed"


class Sequence(Composite):
    """Tick children in order; FAILURE at the first failure, SUCCESS when all succeed.

    Keeps its index while a child is RUNNING (earlier children are not re-ticked) and resets
    it when it finishes or is halted. BehaviorTree.CPP: ``Sequence``.
    """

    __slots__ = ()

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        children = self.children
        n = len(children)
        i = self._index
        while i < n:
            c = children[i]
            s = c.tick()
            if s is SUCCESS:
                i += 1
            elif s is RUNNING:
                self._index = i
                return RUNNING
            else:
                self.failure_reason = _reason(c)
                return self._finish(FAILURE)
        self.failure_reason = ""
        self._index = 0
        self._epoch += 1
        return SUCCESS


class SequenceWithMemory(Sequence):
    """The paper's ``Sequence*``: resume at the running child without re-ticking earlier ones;
    forget the index on SUCCESS, FAILURE and halt (unlike BehaviorTree.CPP, which keeps it on
    failure), so the next activation starts again from the first child."""

    __slots__ = ()


class ReactiveSequence(Composite):
    """Tick every child from the first on every tick.

    A child RUNNING: halt the other running children, return RUNNING. A child FAILURE: halt all
    running children, return FAILURE. All SUCCESS: SUCCESS.
    """

    __slots__ = ()
    _REACTIVE = True

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        for c in self.children:
            s = c.tick()
            if s is SUCCESS:
                continue
            if s is RUNNING:
                self._halt_others(c)
                return RUNNING
            self.failure_reason = _reason(c)
            return self._finish(FAILURE)
        self.failure_reason = ""
        self._epoch += 1
        return SUCCESS


class Fallback(Composite):
    """Tick children in order; SUCCESS at the first success, FAILURE when all fail (with the
    last child's reason). Keeps its index while a child is RUNNING, resets when it finishes.
    BehaviorTree.CPP: ``Fallback`` (py_trees: Selector with memory)."""

    __slots__ = ()

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        children = self.children
        n = len(children)
        i = self._index
        reason = ""
        while i < n:
            c = children[i]
            s = c.tick()
            if s is FAILURE:
                reason = c.failure_reason
                i += 1
            elif s is RUNNING:
                self._index = i
                return RUNNING
            else:
                self.failure_reason = ""
                return self._finish(SUCCESS)
        self.failure_reason = reason or (
            f"{self.name}: all children failed" if n else f"{self.name} has no children"
        )
        self._index = 0
        self._epoch += 1
        return FAILURE


Selector = Fallback


class ReactiveFallback(Composite):
    """Tick every child from the first on every tick. A higher-priority child that succeeds
    halts the running lower one (in Skill_BT: C_post turning true stops F_skill). A child
    RUNNING halts the other running ones. All FAILURE: FAILURE with the last child's reason."""

    __slots__ = ()
    _REACTIVE = True

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        reason = ""
        for c in self.children:
            s = c.tick()
            if s is FAILURE:
                reason = c.failure_reason
                continue
            if s is RUNNING:
                self._halt_others(c)
                return RUNNING
            self.failure_reason = ""
            return self._finish(SUCCESS)
        self.failure_reason = reason or f"{self.name}: all children failed"
        self._epoch += 1
        return FAILURE


class Parallel(Composite):
    """Tick all unfinished children on every tick (a finished child is not re-ticked until the
    Parallel finishes or is halted).

    SUCCESS when successes >= ``success_threshold``; FAILURE when failures >=
    ``failure_threshold`` or success has become impossible; the still-running children are
    halted either way. -1 means all children. Thresholds above the child count (or below 1)
    are rejected when the tree is built. Defaults as BehaviorTree.CPP: all must succeed, one
    failure fails.
    """

    __slots__ = ("success_threshold", "failure_threshold", "_done", "_successes", "_failures")

    def __init__(
        self,
        name: str | Iterable[Node] | None = None,
        children: Iterable[Node] = (),
        success_threshold: int = -1,
        failure_threshold: int = 1,
        **kw: Any,
    ) -> None:
        self.success_threshold = int(success_threshold)
        self.failure_threshold = int(failure_threshold)
        self._done: list[bool] = []
        self._successes = 0
        self._failures = 0
        super().__init__(name, children, **kw)
        if self.children:
            self.validate()

    def _thresholds(self) -> tuple[int, int]:
        n = len(self.children)
        s = n if self.success_threshold == -1 else self.success_threshold
        f = n if self.failure_threshold == -1 else self.failure_threshold
        return s, f

    def validate(self) -> None:
        n = len(self.children)
        for label, t in (
            ("success_threshold", self.success_threshold),
            ("failure_threshold", self.failure_threshold),
        ):
            if t == -1:
                continue
            if t < 1:
                raise BTError(f"Parallel {self.name}: {label} must be -1 (all) or at least 1, not {t}")
            if t > n:
                raise BTError(
                    f"Parallel {self.name}: {label}={t} is larger than its {n} children; it can never be reached"
                )
        if len(self._done) != n:
            self._done = [False] * n

    def _reset_memory(self) -> None:
        super()._reset_memory()
        done = self._done
        for i in range(len(done)):
            done[i] = False
        self._successes = 0
        self._failures = 0

    def _tick(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        children = self.children
        n = len(children)
        if len(self._done) != n:
            self._done = [False] * n
        s_needed, f_needed = self._thresholds()
        done = self._done
        for i in range(n):
            if done[i]:
                continue
            c = children[i]
            s = c.tick()
            if s is RUNNING:
                continue
            done[i] = True
            if s is SUCCESS:
                self._successes += 1
                if self._successes >= s_needed:
                    self.failure_reason = ""
                    return self._finish(SUCCESS)
            else:
                self._failures += 1
                if self._failures >= f_needed:
                    self.failure_reason = _reason(c)
                    return self._finish(FAILURE)
                if n - self._failures < s_needed:
                    self.failure_reason = (
                        f"{self.name}: success impossible ({self._failures} of {n} failed, "
                        f"{s_needed} must succeed): {_reason(c)}"
                    )
                    return self._finish(FAILURE)
        if n == 0:
            return SUCCESS
        return RUNNING
