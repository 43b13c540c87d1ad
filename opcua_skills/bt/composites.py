"""Control nodes. Three kinds of sequence, named explicitly because users confuse them:

- :class:`ReactiveSequence` ticks every child from the first, on every tick (conditions guard
  the running action); a child FAILURE halts the running ones.
- :class:`Sequence` keeps its index while a child is RUNNING and resets when it finishes.
- :class:`SequenceWithMemory` (the paper's ``Sequence*``) resumes at the running child without
  re-ticking earlier ones, and forgets its index on SUCCESS, on FAILURE *and* on halt, so after
  an invariant failure the next activation checks the precondition again. (BehaviorTree.CPP's
  SequenceWithMemory keeps the index on failure; we do not, docs/bt.md. With that rule its
  behaviour equals :class:`Sequence`; the name states the intent.)

Fallbacks mirror them; :class:`AsyncSequence`/:class:`AsyncFallback` yield RUNNING (and ask for
the next tick at once) after each child that finished in the tick it started. :class:`Parallel`
ticks all unfinished children (:class:`ParallelAll`: until all finished, then counts failures).
:class:`IfThenElse`, :class:`WhileDoElse` (reactive), :class:`Switch2` ... :class:`Switch6` and
:class:`TryCatch` are BehaviorTree.CPP 4's. A SKIPPED child counts as neither success nor failure;
a composite whose children were all skipped is SKIPPED. A composite never
returns SUCCESS/FAILURE while a child it halted is still halting: it reports RUNNING until the
halt is confirmed (or timed out), so the next branch never starts while the old one still moves.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from collections.abc import Sequence as Seq
from typing import Any, ClassVar

from .blackboard import InputPort, Port
from .core import FAILURE, RUNNING, SKIPPED, SUCCESS, Branch, BTError, Node, Status
from .errors import BlackboardError

__all__ = [
    "AsyncFallback",
    "AsyncSequence",
    "Composite",
    "Fallback",
    "IfThenElse",
    "Parallel",
    "ParallelAll",
    "ReactiveFallback",
    "ReactiveSequence",
    "Selector",
    "Sequence",
    "SequenceWithMemory",
    "Switch2",
    "Switch3",
    "Switch4",
    "Switch5",
    "Switch6",
    "TryCatch",
    "WhileDoElse",
]


class Composite(Branch):
    """Base of control nodes: ``Composite(name, children)`` or ``Composite(children, name=...)``."""

    __slots__ = ("_index", "_skipped")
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
        self._skipped = 0
        for c in children:
            self.add_child(c)

    def clear(self) -> None:
        self._index = 0
        self._skipped = 0


def _reason(child: Node) -> str:
    return child.failure_reason or f"{child.name} failed"


def _resolve(threshold: int, n: int) -> int:
    """BehaviorTree.CPP thresholds: -1 is all n, -2 is n - 1 and so on."""
    return n + threshold + 1 if threshold < 0 else threshold


class Sequence(Composite):
    """Tick children in order; FAILURE at the first failure, SUCCESS when all succeed.

    Keeps its index while a child is RUNNING (earlier children are not re-ticked) and resets
    it when it finishes or is halted. BehaviorTree.CPP: ``Sequence``.
    """

    __slots__ = ()

    def update(self) -> Status:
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
            elif s is SKIPPED:
                i += 1
                self._skipped += 1
            else:
                self.failure_reason = _reason(c)
                return self.finish(FAILURE)
        self.failure_reason = ""
        return self.done(SKIPPED if n and self._skipped == n else SUCCESS)


class SequenceWithMemory(Sequence):
    """The paper's ``Sequence*``: resume at the running child without re-ticking earlier ones;
    forget the index on SUCCESS, FAILURE and halt (unlike BehaviorTree.CPP, which keeps it on
    failure), so the next activation starts again from the first child."""

    __slots__ = ()


class AsyncSequence(Sequence):
    """A Sequence that returns RUNNING after each child that succeeded in the tick it started
    (asking the runner for the next tick at once), so a long sequence of instant children does
    not hold the loop. BehaviorTree.CPP: ``AsyncSequence``."""

    __slots__ = ()

    def update(self) -> Status:
        children = self.children
        n = len(children)
        i = self._index
        while i < n:
            c = children[i]
            fresh = c.status is not RUNNING
            s = c.tick()
            if s is SUCCESS or s is SKIPPED:
                i += 1
                if s is SKIPPED:
                    self._skipped += 1
                elif fresh and i < n:
                    self._index = i
                    self.request_tick()
                    return RUNNING
            elif s is RUNNING:
                self._index = i
                return RUNNING
            else:
                self.failure_reason = _reason(c)
                return self.finish(FAILURE)
        self.failure_reason = ""
        return self.done(SKIPPED if n and self._skipped == n else SUCCESS)


class ReactiveSequence(Composite):
    """Tick every child from the first on every tick.

    A child RUNNING: halt the other running children, return RUNNING. A child FAILURE: halt all
    running children, return FAILURE. All SUCCESS: SUCCESS (all SKIPPED: SKIPPED).
    """

    __slots__ = ()
    reactive = True

    def update(self) -> Status:
        skipped = 0
        for c in self.children:
            s = c.tick()
            if s is SUCCESS:
                continue
            if s is RUNNING:
                self.halt_children(c)
                return RUNNING
            if s is SKIPPED:
                skipped += 1
                continue
            self.failure_reason = _reason(c)
            return self.finish(FAILURE)
        self.failure_reason = ""
        return self.done(SKIPPED if skipped and skipped == len(self.children) else SUCCESS)


class Fallback(Composite):
    """Tick children in order; SUCCESS at the first success, FAILURE when all fail (with the
    last child's reason). Keeps its index while a child is RUNNING, resets when it finishes.
    BehaviorTree.CPP: ``Fallback`` (py_trees: Selector with memory)."""

    __slots__ = ()
    #: AsyncFallback: return RUNNING after a child that failed in the tick it started
    _yields: ClassVar[bool] = False

    def update(self) -> Status:
        children = self.children
        n = len(children)
        i = self._index
        reason = ""
        while i < n:
            c = children[i]
            fresh = c.status is not RUNNING
            s = c.tick()
            if s is FAILURE:
                reason = c.failure_reason
                i += 1
                if fresh and i < n and self._yields:
                    self._index = i
                    self.request_tick()
                    return RUNNING
            elif s is RUNNING:
                self._index = i
                return RUNNING
            elif s is SKIPPED:
                i += 1
                self._skipped += 1
            else:
                self.failure_reason = ""
                return self.finish(SUCCESS)
        if n and self._skipped == n:
            return self.done(SKIPPED)
        self.failure_reason = reason or (
            f"{self.name}: all children failed" if n else f"{self.name} has no children"
        )
        return self.done(FAILURE)


Selector = Fallback


class AsyncFallback(Fallback):
    """A Fallback that returns RUNNING after each child that failed in the tick it started
    (asking for the next tick at once). BehaviorTree.CPP: ``AsyncFallback``."""

    __slots__ = ()
    _yields = True


class ReactiveFallback(Composite):
    """Tick every child from the first on every tick. A higher-priority child that succeeds
    halts the running lower one (in Skill_BT: C_post turning true stops F_skill). A child
    RUNNING halts the other running ones. All FAILURE: FAILURE with the last child's reason."""

    __slots__ = ()
    reactive = True

    def update(self) -> Status:
        reason = ""
        skipped = 0
        for c in self.children:
            s = c.tick()
            if s is FAILURE:
                reason = c.failure_reason
                continue
            if s is RUNNING:
                self.halt_children(c)
                return RUNNING
            if s is SKIPPED:
                skipped += 1
                continue
            self.failure_reason = ""
            return self.finish(SUCCESS)
        if skipped and skipped == len(self.children):
            return self.done(SKIPPED)
        self.failure_reason = reason or f"{self.name}: all children failed"
        return self.done(FAILURE)


class Parallel(Composite):
    """Tick all unfinished children on every tick (a finished child is not re-ticked until the
    Parallel finishes or is halted).

    SUCCESS when successes >= ``success_threshold``; FAILURE when failures >=
    ``failure_threshold`` or success has become impossible; the still-running children are
    halted either way. A negative threshold counts from the number of children (BehaviorTree.CPP:
    -1 all, -2 all but one). Thresholds that resolve above the child count (or below 1) are
    rejected when the tree is built. Defaults as BehaviorTree.CPP: all must succeed, one failure
    fails. Skipped children count as neither; with a negative success threshold they count
    towards it; all skipped is SKIPPED.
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
        return _resolve(self.success_threshold, n), _resolve(self.failure_threshold, n)

    def validate(self) -> None:
        n = len(self.children)
        for label, t in (
            ("success_threshold", self.success_threshold),
            ("failure_threshold", self.failure_threshold),
        ):
            r = _resolve(t, n)
            if t == 0 or (r < 1 and n > 0):
                raise BTError(
                    f"Parallel {self.name}: {label}={t} must be at least 1 or a negative count from "
                    f"the {n} children (-1: all)"
                )
            if r > n:
                raise BTError(
                    f"Parallel {self.name}: {label}={t} is larger than its {n} children; it can never be reached"
                )
        if len(self._done) != n:
            self._done = [False] * n

    def clear(self) -> None:
        super().clear()
        done = self._done
        for i in range(len(done)):
            done[i] = False
        self._successes = 0
        self._failures = 0

    def update(self) -> Status:
        children = self.children
        n = len(children)
        if len(self._done) != n:
            self._done = [False] * n
        s_needed, f_needed = self._thresholds()
        done = self._done
        skipped = 0
        for i in range(n):
            if done[i]:
                continue
            c = children[i]
            s = c.tick()
            if s is RUNNING:
                continue
            if s is SKIPPED:
                skipped += 1
                if self.success_threshold < 0 and self._successes + skipped >= s_needed:
                    self.failure_reason = ""
                    return self.finish(SUCCESS)
                continue
            done[i] = True
            if s is SUCCESS:
                self._successes += 1
                if self._successes >= s_needed:
                    self.failure_reason = ""
                    return self.finish(SUCCESS)
            else:
                self._failures += 1
                if self._failures >= f_needed:
                    self.failure_reason = _reason(c)
                    return self.finish(FAILURE)
                if n - self._failures < s_needed:
                    self.failure_reason = (
                        f"{self.name}: success impossible ({self._failures} of {n} failed, "
                        f"{s_needed} must succeed): {_reason(c)}"
                    )
                    return self.finish(FAILURE)
        if n == 0:
            return SUCCESS
        if skipped == n:
            return self.done(SKIPPED)
        return RUNNING


class ParallelAll(Composite):
    """Tick all unfinished children until every one has finished; then FAILURE if at least
    ``max_failures`` failed (negative: counted from the number of children), else SUCCESS.
    Skipped children count as finished; all skipped is SKIPPED. BehaviorTree.CPP: ``ParallelAll``."""

    __slots__ = ("max_failures", "_done", "_failures", "_reasons")

    def __init__(
        self,
        name: str | Iterable[Node] | None = None,
        children: Iterable[Node] = (),
        max_failures: int = 1,
        **kw: Any,
    ) -> None:
        self.max_failures = int(max_failures)
        self._done: list[bool] = []
        self._failures = 0
        self._reasons: list[str] = []
        super().__init__(name, children, **kw)

    def validate(self) -> None:
        n = len(self.children)
        if _resolve(self.max_failures, n) > n:
            raise BTError(f"ParallelAll {self.name}: max_failures={self.max_failures} is larger than its {n} children")

    def clear(self) -> None:
        super().clear()
        self._done = [False] * len(self.children)
        self._failures = 0
        self._reasons = []

    def update(self) -> Status:
        children = self.children
        n = len(children)
        if len(self._done) != n:
            self._done = [False] * n
        done = self._done
        skipped = 0
        for i in range(n):
            if done[i]:
                continue
            s = children[i].tick()
            if s is RUNNING:
                continue
            if s is SKIPPED:
                skipped += 1
                continue
            done[i] = True
            if s is FAILURE:
                self._failures += 1
                self._reasons.append(_reason(children[i]))
        if n and skipped == n:
            return self.done(SKIPPED)
        if skipped + sum(done) < n:
            return RUNNING
        if self._failures and self._failures >= _resolve(self.max_failures, n):
            self.failure_reason = f"{self.name}: {self._failures} of {n} failed: " + "; ".join(self._reasons)
            return self.finish(FAILURE)
        self.failure_reason = ""
        return self.finish(SUCCESS)


class _Conditional(Composite):
    """Base of IfThenElse and WhileDoElse: 2 or 3 children (condition, then, [else])."""

    __slots__ = ()

    def validate(self) -> None:
        if len(self.children) not in (2, 3):
            raise BTError(f"{type(self).__name__} {self.name} must have 2 or 3 children, not {len(self.children)}")


class IfThenElse(_Conditional):
    """``IfThenElse(cond, then, [else])``: tick the condition (not again while a branch runs),
    then the branch it selects, and return that branch's result; a failed condition without an
    else branch is FAILURE. BehaviorTree.CPP: ``IfThenElse``."""

    __slots__ = ()

    def update(self) -> Status:
        children = self.children
        if self._index == 0:
            c = children[0]
            s = c.tick()
            if s is RUNNING:
                return RUNNING
            if s is SKIPPED:
                return self.done(SKIPPED)
            if s is SUCCESS:
                self._index = 1
            elif len(children) == 3:
                self._index = 2
            else:
                self.failure_reason = _reason(c)
                return self.done(FAILURE)
        branch = children[self._index]
        s = branch.tick()
        if s is RUNNING:
            return RUNNING
        self.failure_reason = _reason(branch) if s is FAILURE else ""
        return self.done(s)


class WhileDoElse(_Conditional):
    """``WhileDoElse(cond, do, [else])``: reactive: the condition is ticked on every tick; its
    SUCCESS halts the else branch and ticks ``do``, its FAILURE halts ``do`` and ticks ``else``
    (FAILURE without one). BehaviorTree.CPP: ``WhileDoElse``."""

    __slots__ = ()
    reactive = True

    def update(self) -> Status:
        children = self.children
        cond = children[0]
        s = cond.tick()
        if s is RUNNING:
            return RUNNING
        if s is SKIPPED:
            return self.finish(SKIPPED)
        if s is FAILURE and len(children) == 2:
            self.failure_reason = _reason(cond)
            return self.finish(FAILURE)
        branch = children[1] if s is SUCCESS else children[2]
        self.halt_children(branch)
        r = branch.tick()
        if r is RUNNING:
            return RUNNING
        self.failure_reason = _reason(branch) if r is FAILURE else ""
        return self.done(r)


def _number(text: str, enums: dict[str, int] | None = None) -> float | None:
    if enums and text in enums:
        return float(enums[text])
    try:
        return float(int(text, 10))
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return None


def switch_matches(value: Any, case: str, enums: dict[str, int] | None = None) -> bool:
    """BehaviorTree.CPP's Switch equality: the same text, or the same number (ints exactly,
    reals within float epsilon; an enum name stands for its number)."""
    text = value if isinstance(value, str) else ("true" if value is True else "false" if value is False else
                                                 repr(value) if isinstance(value, float) else str(value))
    if text == case:
        return True
    a = float(value) if isinstance(value, int | float) and not isinstance(value, bool) else _number(text, enums)
    b = _number(case, enums)
    return a is not None and b is not None and abs(a - b) <= 1.1920928955078125e-07


class _Switch(Composite):
    """Base of Switch2 ... Switch6: ``variable`` against ``case_1`` ... ``case_N``; N+1 children
    (the last is the default). Switching case halts the running child first."""

    __slots__ = ("_running", "enums")
    cases: ClassVar[int] = 0
    reactive = True

    def __init__(
        self,
        name: str | Iterable[Node] | None = None,
        children: Iterable[Node] = (),
        variable: Any = None,
        case_values: Seq[Any] = (),
        enums: Mapping[str, int] | None = None,
        **kw: Any,
    ) -> None:
        self.enums = dict(enums or {})
        remap = dict(kw.pop("remap", None) or {})
        if variable is not None:
            remap["variable"] = variable
        for i, v in enumerate(case_values, 1):
            remap[f"case_{i}"] = str(v)
        super().__init__(name, children, remap=remap, **kw)
        self._running: Node | None = None

    def validate(self) -> None:
        if len(self.children) != self.cases + 1:
            raise BTError(
                f"{type(self).__name__} {self.name} needs {self.cases + 1} children "
                f"({self.cases} cases and the default), not {len(self.children)}"
            )

    def clear(self) -> None:
        super().clear()
        self._running = None

    def update(self) -> Status:
        children = self.children
        chosen = children[-1]
        try:
            value = self.get_input("variable")
        except BlackboardError:
            value = None
        if value is not None:
            for i in range(self.cases):
                case = self.get_input(f"case_{i + 1}")
                if case is not None and switch_matches(value, case, self.enums):
                    chosen = children[i]
                    break
        if self._running is not None and self._running is not chosen:
            self.halt_children(chosen)
        s = chosen.tick()
        if s is RUNNING:
            self._running = chosen
            return RUNNING
        if s is SKIPPED:
            self._running = None
            return SKIPPED
        self.failure_reason = _reason(chosen) if s is FAILURE else ""
        return self.done(s)


def _switch(n: int) -> type[_Switch]:
    ports: tuple[Port, ...] = (InputPort("variable", object, description="the value to switch on"),) + tuple(
        InputPort(f"case_{i}", str, None) for i in range(1, n + 1)
    )
    doc = f"BehaviorTree.CPP ``Switch{n}``: {n} cases and a default child (see :class:`_Switch`)."
    return type(f"Switch{n}", (_Switch,), {"__slots__": (), "cases": n, "ports": ports, "__doc__": doc})


Switch2 = _switch(2)
Switch3 = _switch(3)
Switch4 = _switch(4)
Switch5 = _switch(5)
Switch6 = _switch(6)


class TryCatch(Composite):
    """``TryCatch(try_1, ..., try_n, catch)``: tick the try children as a Sequence; when one
    fails, the catch child (the last) runs to completion and the node is FAILURE whatever it
    returns; all try children succeeding is SUCCESS. ``catch_on_halt``: a halt while trying runs
    the catch child once (halting it if it would run). BehaviorTree.CPP 4.10: ``TryCatch``."""

    __slots__ = ("_in_catch", "_reason")
    ports = (InputPort("catch_on_halt", bool, False, "run the catch child when halted while trying"),)

    def __init__(self, name: str | Iterable[Node] | None = None, children: Iterable[Node] = (), **kw: Any) -> None:
        super().__init__(name, children, **kw)
        self._in_catch = False
        self._reason = ""

    def validate(self) -> None:
        if len(self.children) < 2:
            raise BTError(f"TryCatch {self.name} needs at least 2 children (try ... and catch)")

    def clear(self) -> None:
        super().clear()
        self._in_catch = False

    def halt(self) -> None:
        catch = (
            self.status is RUNNING and not self.is_halting and not self._in_catch
            and len(self.children) >= 2 and self.get_input("catch_on_halt")
        )
        super().halt()
        if catch:
            c = self.children[-1]
            if c.tick() is RUNNING:
                c.halt()

    def update(self) -> Status:
        children = self.children
        if self._in_catch:
            c = children[-1]
            if c.tick() is RUNNING:
                return RUNNING
            self.failure_reason = self._reason
            return self.done(FAILURE)
        tries = len(children) - 1
        i = self._index
        while i < tries:
            c = children[i]
            s = c.tick()
            if s is RUNNING:
                self._index = i
                return RUNNING
            if s is FAILURE:
                self._reason = _reason(c)
                self.reset_children()
                self._index = 0
                self._in_catch = True
                return self.update()
            if s is SKIPPED:
                self._skipped += 1
            i += 1
        self.failure_reason = ""
        return self.done(SKIPPED if self._skipped == tries else SUCCESS)
