"""Status, Node, Branch and the leaf kinds: the tick/halt contract (docs/bt.md).

Nobody overrides ``tick()`` (the engine's, final). Leaves implement hooks:

- ``on_start() -> Status``   first tick after IDLE (or after the node finished, see latching)
- ``on_running() -> Status`` later ticks while RUNNING
- ``on_halted() -> bool | None`` called exactly once when a RUNNING node is halted. Return
  None/True when the halt is done; return False when it takes time (a remote skill stopping):
  the node then stays RUNNING with ``is_halting`` True until ``confirm_halted()`` is called (or
  the ``halt_pending()`` hook, polled on every tick, returns False), at most ``halt_timeout``
  seconds on the node's clock; after that it is forced to IDLE with ``last_halt_timed_out``.

Nodes with children (composites, decorators, the planner's nodes) subclass :class:`Branch` and
implement ``update() -> Status`` (tick children with ``child.tick()`` and decide) and, if they keep
progress, ``clear()``; they end an activation with ``finish(result)`` (halts the running children
first) or ``done(result)``, and use ``halt_children(keep)`` and ``reset_children()`` (BehaviorTree.CPP
haltChildren/resetChildren). The engine keeps the latching and halt bookkeeping behind these.

SKIPPED (BehaviorTree.CPP 4) is returned by a node whose ``_skipIf``/``_while`` precondition says so,
or by nodes such as RunOnce(then_skip); the skipped node stays IDLE and parents treat it as neither
success nor failure. Pre/post-condition scripts are set with :meth:`Node.set_conditions`.

Rules the engine enforces: no tick returns IDLE (``BTError`` naming the node); a halt is
recursive, idempotent, reaches only RUNNING nodes, resets them to IDLE and propagates no status;
stateful actions (:class:`Action`, :class:`AsyncAction`) *latch* their SUCCESS/FAILURE until their
parent finishes, restarts or halts them (BehaviorTree.CPP semantics), so re-ticking a reactive
node does not restart finished actions; and *halt before start*: before an action starts, any
running sibling in an enclosing reactive composite (a stale branch) is halted first, and if that
halt takes time the start waits (the new action reports RUNNING without starting).
"""

from __future__ import annotations

import asyncio
import enum
from collections.abc import Awaitable, Callable, Iterable, Iterator, Mapping
from typing import Any, ClassVar, final

from .blackboard import MISSING, Blackboard, Port, convert, is_key_reference
from .clock import WALL_CLOCK, Clock
from .errors import BlackboardError, BTError, ScriptError
from .script import Script, compile_script, truthy

__all__ = [
    "Action",
    "AlwaysFailure",
    "AlwaysRunning",
    "AlwaysSuccess",
    "AsyncAction",
    "BTError",
    "Branch",
    "Condition",
    "ExpressionCondition",
    "Node",
    "Status",
    "SyncAction",
]


class Status(enum.Enum):
    """IDLE: not ticked since its last reset. A tick returns RUNNING, SUCCESS, FAILURE or SKIPPED
    (the node did not run; its status stays IDLE)."""

    IDLE = "IDLE"
    RUNNING = "RUNNING"
    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"
    SKIPPED = "SKIPPED"

    def __str__(self) -> str:
        return self.value


IDLE = Status.IDLE
RUNNING = Status.RUNNING
SUCCESS = Status.SUCCESS
FAILURE = Status.FAILURE
SKIPPED = Status.SKIPPED

DEFAULT_HALT_TIMEOUT = 5.0


class Node:
    """A behavior-tree node. Subclass :class:`Action` (or the leaf kinds) and implement the hooks.

    ``name`` defaults to the class name. ``remap`` maps declared ports to ``"{key}"`` blackboard
    entries or literals. ``failure_reason`` ("" when none) explains the last FAILURE; composites
    carry their failing child's reason upwards.
    """

    __slots__ = (
        "name",
        "status",
        "children",
        "parent",
        "failure_reason",
        "clock",
        "halt_timeout",
        "last_halt_timed_out",
        "last_halt_reason",
        "blackboard",
        "remap",
        "xml_id",
        "_bind",
        "_halting",
        "_own_halt_pending",
        "_halt_deadline",
        "_deferred",
        "_latched",
        "_latch_epoch",
        "_epoch",
        "_waiting",
        "_guards",
        "_wake",
        "_scripts",
        "_special",
        "_pending",
    )

    #: ports of this node type (inputs, outputs); see blackboard.InputPort / OutputPort
    ports: ClassVar[tuple[Port, ...]] = ()
    #: BehaviorTree.CPP model category: Action, Condition, Control, Decorator or SubTree
    kind: ClassVar[str] = "Action"
    #: stateful leaves keep SUCCESS/FAILURE until the parent resets them
    _LATCH: ClassVar[bool] = False
    #: reactive composites: a child that starts halts the stale running siblings first
    reactive: ClassVar[bool] = False
    #: the hook that is the tick dispatch of this kind ("update": Branch, "evaluate": Condition)
    _hook: ClassVar[str] = ""
    #: the node accepts any remapping key and binds no ports (SubTree)
    any_ports: ClassVar[bool] = False

    def __init__(
        self,
        name: str | None = None,
        *,
        remap: Mapping[str, Any] | None = None,
        halt_timeout: float | None = None,
        clock: Clock | None = None,
    ) -> None:
        self.name = name if name is not None else type(self).__name__
        self.status = IDLE
        self.children: list[Node] = []
        self.parent: Node | None = None
        self.failure_reason = ""
        self.clock: Clock = clock if clock is not None else WALL_CLOCK
        self.halt_timeout = DEFAULT_HALT_TIMEOUT if halt_timeout is None else float(halt_timeout)
        self.last_halt_timed_out = False
        self.last_halt_reason = ""
        self.blackboard: Blackboard | None = None
        self.remap: dict[str, Any] = dict(remap or {})
        #: the XML tag this node was loaded from (None: built in Python); dump_xml writes it back
        self.xml_id: str | None = None
        self._bind: dict[str, tuple[Blackboard | None, Any]] | None = None
        self._halting = False
        self._own_halt_pending = False
        self._halt_deadline = 0.0
        self._deferred = False
        self._latched = False
        self._latch_epoch = 0
        self._epoch = 0
        self._waiting = False
        self._guards: tuple[tuple[Node, Node], ...] | None = None
        self._wake: Callable[[], None] | None = None
        self._scripts: _Scripts | None = None
        self._pending: Status | None = None  # a result decided while a child's halt is pending
        self._special = False  # halting, waiting for a halt, or scripted: tick() takes the slow path
        if not self.any_ports and self.remap:
            declared = {p.name for p in type(self).ports}
            unknown = sorted(set(self.remap) - declared)
            if unknown:
                raise BTError(
                    f"{self.name} ({type(self).__name__}) has no port {', '.join(unknown)}; "
                    f"declared: {', '.join(sorted(declared)) or 'none'}"
                )

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        hook = cls.__dict__.get(cls._hook) if cls._hook else None
        if hook is not None:
            cls._tick = hook  # type: ignore[method-assign]  # the hook is the tick dispatch

    # -- the tick ------------------------------------------------------------------------------
    @final
    def tick(self) -> Status:
        """Tick once and return RUNNING, SUCCESS, FAILURE or SKIPPED. Never override; implement hooks."""
        if self._special:
            return self._tick_special()
        s = self._tick()
        if s is SUCCESS or s is RUNNING or s is FAILURE:
            self.status = s
            return s
        return self._settle(s)

    def _settle(self, s: Status) -> Status:
        if s is SUCCESS or s is RUNNING or s is FAILURE:
            self.status = s
            return s
        if s is SKIPPED:
            self.status = IDLE
            self._latched = False
            return s
        raise BTError(
            f"{self.name} ({type(self).__name__}) returned {s!r} from a tick; "
            "a tick must return RUNNING, SUCCESS, FAILURE or SKIPPED"
        )

    def _tick_special(self) -> Status:
        """tick() of a node that is halting, waits for a child's halt, or has scripts."""
        if self._halting and not self.poll_halt():
            return RUNNING
        sc = self._scripts
        if sc is None:
            return self._settle(self._tick_waiting())
        bb = self.require_blackboard()
        try:
            s = self._precondition(sc, bb)
            if s is None:
                s = self._tick_waiting()
            if s is SUCCESS or s is FAILURE:
                post = sc.on_success if s is SUCCESS else sc.on_failure
                if post is not None:
                    post(bb)
                if sc.post is not None:
                    sc.post(bb)
        except ScriptError as exc:
            self.failure_reason = f"{self.name}: {exc}"
            s = FAILURE
        return self._settle(s)

    def _tick_waiting(self) -> Status:
        if self._waiting:
            r = self._poll_waiting()
            if r is not None:
                return r
        return self._tick()

    def _poll_waiting(self) -> Status | None:
        """Poll the halting children. RUNNING: a result was decided and a halt is pending; a
        Status: that result, now that the halts are done; None: go on ticking."""
        still = False
        for c in self.children:
            if c._halting and not c.poll_halt():
                still = True
        if still:
            return RUNNING if self._pending is not None else None
        self._end_wait()
        p = self._pending
        if p is not None:
            self._reset_memory()
            return p
        return None

    def _wait(self) -> None:
        """A child this node halted is still halting: poll it before the next decisions."""
        self._waiting = True
        self._special = True

    def _end_wait(self) -> None:
        self._waiting = False
        self._special = self._halting or self._scripts is not None

    def _precondition(self, sc: _Scripts, bb: Blackboard) -> Status | None:
        """The status decided by ``_failureIf _successIf _skipIf _while``; None: tick the node."""
        if self.status is RUNNING:
            if sc.while_ is not None and not truthy(sc.while_(bb)):
                self.halt()
                return RUNNING if self._halting else SKIPPED
            return None
        if self._latched:
            p = self.parent
            if p is not None and p._epoch == self._latch_epoch:
                return None
        if sc.failure_if is not None and truthy(sc.failure_if(bb)):
            self.failure_reason = f"{self.name}: _failureIf is true"
            return FAILURE
        if sc.success_if is not None and truthy(sc.success_if(bb)):
            self.failure_reason = ""
            return SUCCESS
        if sc.skip_if is not None and truthy(sc.skip_if(bb)):
            return SKIPPED
        if sc.while_ is not None and not truthy(sc.while_(bb)):
            return SKIPPED
        return None

    def set_conditions(
        self,
        *,
        skip_if: str | None = None,
        failure_if: str | None = None,
        success_if: str | None = None,
        while_: str | None = None,
        on_success: str | None = None,
        on_failure: str | None = None,
        on_halted: str | None = None,
        post: str | None = None,
        enums: Mapping[str, int] | None = None,
    ) -> Node:
        """BehaviorTree.CPP's pre/post conditions (the XML attributes ``_skipIf _failureIf
        _successIf _while _onSuccess _onFailure _onHalted _post``), scripts in the script language
        (:mod:`opcua_skills.bt.script`, parsed now: ScriptError with the column).

        Before a node starts (not while RUNNING): ``failure_if`` true is FAILURE, ``success_if``
        true SUCCESS, ``skip_if`` true SKIPPED, ``while_`` false SKIPPED, without ticking it;
        while it runs, ``while_`` turning false halts it and it is SKIPPED. After it finishes,
        ``on_success``/``on_failure`` then ``post`` run; ``on_halted`` runs when it is halted.
        A script error at tick time makes the node FAILURE with the error as reason. Nodes
        without scripts pay nothing for this. Returns self."""
        texts = {
            "skip_if": skip_if, "failure_if": failure_if, "success_if": success_if, "while_": while_,
            "on_success": on_success, "on_failure": on_failure, "on_halted": on_halted, "post": post,
        }
        compiled = {k: (compile_script(v, enums) if v is not None else None) for k, v in texts.items()}
        self._scripts = _Scripts(**compiled) if any(v is not None for v in compiled.values()) else None
        self._special = self._halting or self._waiting or self._scripts is not None
        return self

    @property
    def conditions(self) -> dict[str, str]:
        """The pre/post-condition scripts set on this node, by keyword (empty when none)."""
        sc = self._scripts
        if sc is None:
            return {}
        return {k: f.source for k in _Scripts.__slots__ if (f := getattr(sc, k)) is not None}

    def _tick(self) -> Status:
        """Leaf dispatch (engine-internal; only the node kinds of this module define it)."""
        st = self.status
        if st is RUNNING:
            if not self._deferred:
                s = self.on_running()
                if s is not RUNNING and self._LATCH:
                    self._latch()
                return s
        elif self._latched:
            p = self.parent
            if p is not None and p._epoch == self._latch_epoch:
                return st
            self._latched = False
        if self._LATCH:
            guards = self._guards
            if guards is None:
                guards = self._compute_guards()
            if guards and not _clear_to_start(guards):
                self._deferred = True
                return RUNNING
            self._deferred = False
        self.failure_reason = ""
        s = self.on_start()
        if s is not RUNNING and self._LATCH:
            self._latch()
        return s

    def _latch(self) -> None:
        self._latched = True
        p = self.parent
        self._latch_epoch = p._epoch if p is not None else 0

    def _compute_guards(self) -> tuple[tuple[Node, Node], ...]:
        guards = []
        child: Node = self
        p = self.parent
        while p is not None:
            if p.reactive:
                guards.append((p, child))
            child, p = p, p.parent
        self._guards = tuple(guards)
        return self._guards

    # -- hooks -----------------------------------------------------------------------------
    def on_start(self) -> Status:
        """First tick of an activation. Default: ``on_running()``."""
        return self.on_running()

    def on_running(self) -> Status:
        """Ticks while RUNNING. Must return RUNNING, SUCCESS or FAILURE."""
        raise NotImplementedError(f"{type(self).__name__} must implement on_start or on_running")

    def on_halted(self) -> bool | None:
        """Called once when a RUNNING node is halted. Return False if the halt is not done yet."""
        return None

    def halt_pending(self) -> bool:
        """Polled on every tick while halting; return False once the halt is complete.

        Default True: the halt completes when the node calls ``confirm_halted()``.
        """
        return True

    # -- halting ---------------------------------------------------------------------------
    def halt(self) -> None:
        """Halt this node and its running descendants (children first).

        Idempotent and only for RUNNING nodes (otherwise a no-op); calls ``on_halted`` once and
        resets to IDLE, or, if a halt takes time, leaves the node RUNNING with ``is_halting``.
        """
        if self.status is not RUNNING or self._halting:
            return
        if self._deferred:  # never started: nothing to stop
            self._deferred = False
            self.status = IDLE
            return
        self.last_halt_timed_out = False
        self.last_halt_reason = ""
        pending = self._halt_running()
        self._reset_memory()
        confirmed = self.on_halted()
        sc = self._scripts
        if sc is not None and sc.on_halted is not None and self.blackboard is not None:
            try:
                sc.on_halted(self.blackboard)
            except ScriptError as exc:
                self.last_halt_reason = f"{self.name}: _onHalted: {exc}"
        if confirmed is False or pending:
            self._halting = True
            self._special = True
            self._own_halt_pending = confirmed is False
            self._halt_deadline = self.clock.now() + self.halt_timeout
        else:
            self._halt_done()

    def _halt_running(self, keep: Node | None = None) -> bool:
        """Halt the running children except ``keep``; True if a halt is still pending."""
        pending = False
        for c in self.children:
            if c is not keep and c.status is RUNNING:
                c.halt()
                if c._halting:
                    pending = True
        return pending

    @property
    def is_halting(self) -> bool:
        """True while a halt has been requested and not yet confirmed (status stays RUNNING)."""
        return self._halting

    def confirm_halted(self) -> None:
        """Tell the engine that a halt which took time has completed (wakes the runner)."""
        if not self._halting:
            return
        self._own_halt_pending = False
        for c in self.children:
            if c._halting:
                return
        self._halt_done()
        self.request_tick()

    def poll_halt(self) -> bool:
        """Advance a pending halt (children, own confirmation, timeout); True once halted."""
        if not self._halting:
            return True
        pending = False
        for c in self.children:
            if c._halting and not c.poll_halt():
                pending = True
        if self._own_halt_pending and not self.halt_pending():
            self._own_halt_pending = False
        if pending or self._own_halt_pending:
            if self.clock.now() >= self._halt_deadline:
                self._force_halted(f"halt of {self.name} not confirmed within {self.halt_timeout:g} s")
                return True
            return False
        self._halt_done()
        return True

    def _force_halted(self, reason: str) -> None:
        for c in self.children:
            if c._halting:
                c._force_halted(reason)
        self.last_halt_timed_out = True
        self.last_halt_reason = reason
        self.on_halt_timeout()
        self._halt_done()

    def on_halt_timeout(self) -> None:
        """Hook: the halt was not confirmed within ``halt_timeout`` and the node is forced IDLE."""

    def _halt_done(self) -> None:
        self._halting = False
        self._special = self._waiting or self._scripts is not None
        self._own_halt_pending = False
        self._latched = False
        self.status = IDLE

    def _reset_memory(self) -> None:
        """Forget the progress of this activation (halt, reset; Branch also on completion)."""
        self._epoch += 1
        if self._waiting:
            self._end_wait()

    def reset(self) -> None:
        """Halt if running (forcing a pending halt to finish) and return to IDLE."""
        self.halt()
        if self._halting:
            self._force_halted(f"{self.name} reset while halting")
        self._latched = False
        self._deferred = False
        self._reset_memory()
        for c in self.children:
            c.reset()
        self.status = IDLE

    # -- wake-ups --------------------------------------------------------------------------
    def request_tick(self) -> None:
        """Ask the runner that ticks the tree for a tick soon (no-op without one)."""
        n = self
        while n.parent is not None:
            n = n.parent
        w = n._wake
        if w is not None:
            w()

    def set_wake(self, wake: Callable[[], None] | None) -> None:
        """Make ``wake()`` the target of ``request_tick()`` anywhere in this tree (the tick loop
        that ticks this root installs itself here; None detaches it)."""
        self._wake = wake

    @property
    def wake(self) -> Callable[[], None] | None:
        """The tick loop's wake-up installed with :meth:`set_wake` (None: none)."""
        return self._wake

    # -- setup, ports ----------------------------------------------------------------------
    def setup(self, blackboard: Blackboard | None = None, clock: Clock | None = None) -> Node:
        """Build the tree for ticking: give every node the blackboard (scoped below SubTrees)
        and the clock, bind ports and check their types (BlackboardError on a mismatch), and
        check structural rules (BTError). Returns self."""
        bb = blackboard if blackboard is not None else (self.blackboard if self.blackboard is not None else Blackboard())
        self._setup(bb, clock)
        return self

    def _setup(self, bb: Blackboard, clock: Clock | None) -> None:
        if clock is not None:
            self.clock = clock
        self.blackboard = bb
        self._guards = None
        try:
            self.validate()
            self._bind_ports(bb)
        except BTError as exc:
            if not hasattr(exc, "node"):
                exc.node = self  # type: ignore[attr-defined]
            raise
        cbb = self.child_blackboard(bb)
        for c in self.children:
            c._setup(cbb, clock)

    def require_blackboard(self) -> Blackboard:
        """This node's blackboard; a tree ticked without ``setup()`` is set up now."""
        bb = self.blackboard
        if bb is None:
            self.root.setup()
            bb = self.blackboard
            assert bb is not None
        return bb

    def child_blackboard(self, bb: Blackboard) -> Blackboard:
        """Hook: the blackboard this node's children use, given its own (SubTree: a scope)."""
        return bb

    def validate(self) -> None:
        """Hook: structural checks at build time (raise BTError)."""

    def _bind_ports(self, bb: Blackboard | None) -> dict[str, tuple[Blackboard | None, Any]]:
        bind: dict[str, tuple[Blackboard | None, Any]] = {}
        self._bind = bind
        if self.any_ports:
            return bind
        for p in type(self).ports:
            v = self.remap.get(p.name, MISSING)
            if v is MISSING:
                if p.direction == "output":
                    bind[p.name] = (None, MISSING)
                    continue
                if p.default is MISSING:
                    raise BTError(
                        f"{self.name} ({type(self).__name__}): required input port {p.name!r} is not set"
                    )
                v = p.default
            if is_key_reference(v):
                key = v[1:-1]
                if key == "=":
                    key = p.name
                if bb is None:
                    raise BTError(f"{self.name}: port {p.name} reads {{{key}}}; call setup(blackboard) first")
                target = bb
                if key.startswith("@"):  # {@key}: the root blackboard's entry (BehaviorTree.CPP 4)
                    key = key[1:]
                    while target.parent is not None:
                        target = target.parent
                target.declare(key, p.type, origin=f"port {p.name} of {self.name}")
                bind[p.name] = (target, key)
            elif p.direction == "output":
                raise BlackboardError(f"{self.name}: output port {p.name!r} must map to a {{key}}, not {v!r}")
            else:
                try:
                    bind[p.name] = (None, convert(p.type, v))
                except (ValueError, TypeError) as exc:
                    raise BlackboardError(f"{self.name}: port {p.name!r}: {exc}") from None
        self._bind = bind
        return bind

    def get_input(self, name: str) -> Any:
        """The value of input port ``name`` (its blackboard entry, literal or default)."""
        b = self._bind
        if b is None:
            self.root.setup()
            b = self._bind
            assert b is not None
        try:
            bb, v = b[name]
        except KeyError:
            raise BTError(f"{self.name} ({type(self).__name__}) has no input port {name!r}") from None
        if bb is None:
            if v is MISSING:
                raise BTError(f"{self.name}: port {name!r} is an output")
            return v
        try:
            return bb[v]
        except KeyError:
            raise BlackboardError(
                f"{self.name}: input port {name!r} reads {{{v}}}, which holds no value"
            ) from None

    def set_output(self, name: str, value: Any) -> bool:
        """Write output port ``name``; False if the port is not connected to a blackboard key."""
        b = self._bind
        if b is None:
            self.root.setup()
            b = self._bind
            assert b is not None
        try:
            bb, key = b[name]
        except KeyError:
            raise BTError(f"{self.name} ({type(self).__name__}) has no output port {name!r}") from None
        if bb is None:
            return False
        bb.set(key, value)
        return True

    # -- structure -------------------------------------------------------------------------
    def _adopt(self, child: Node) -> Node:
        if not isinstance(child, Node):
            raise BTError(f"{self.name}: a child must be a Node, not {type(child).__name__}")
        if child.parent is not None and child.parent is not self:
            raise BTError(f"{child.name} already has a parent ({child.parent.name})")
        child.parent = self
        for n in child.iterate():
            n._guards = None
        return child

    @property
    def root(self) -> Node:
        n = self
        while n.parent is not None:
            n = n.parent
        return n

    def iterate(self) -> Iterator[Node]:
        """This node and its descendants, depth first, parents before children."""
        stack: list[Node] = [self]
        while stack:
            n = stack.pop()
            yield n
            stack.extend(reversed(n.children))

    @property
    def path(self) -> str:
        parts = []
        n: Node | None = self
        while n is not None:
            parts.append(n.name)
            n = n.parent
        return "/".join(reversed(parts))

    def __repr__(self) -> str:
        h = ", halting" if self._halting else ""
        return f"<{type(self).__name__} {self.name!r} {self.status.value}{h}>"


class _Scripts:
    """The compiled pre/post-condition scripts of one node (see Node.set_conditions)."""

    __slots__ = ("failure_if", "success_if", "skip_if", "while_", "on_success", "on_failure", "on_halted", "post")

    def __init__(self, **scripts: Script | None) -> None:
        self.failure_if = scripts.get("failure_if")
        self.success_if = scripts.get("success_if")
        self.skip_if = scripts.get("skip_if")
        self.while_ = scripts.get("while_")
        self.on_success = scripts.get("on_success")
        self.on_failure = scripts.get("on_failure")
        self.on_halted = scripts.get("on_halted")
        self.post = scripts.get("post")


class Branch(Node):
    """A node with children: the base of composites, decorators and the planner's nodes.

    Implement ``update()`` (tick the children, decide), and ``clear()`` if the node keeps
    progress between ticks (an index, counters). End an activation with ``finish(result)`` or
    ``done(result)``. While a child it halted is still halting, the engine polls it before
    calling ``update()`` and, for a result decided by ``finish``, reports RUNNING until the halt
    is confirmed, then that result.
    """

    __slots__ = ()
    _hook = "update"

    def update(self) -> Status:
        """Hook: one tick of this node's logic. Return RUNNING, SUCCESS, FAILURE or SKIPPED."""
        raise NotImplementedError(f"{type(self).__name__} must implement update()")

    def clear(self) -> None:
        """Hook: forget this activation's progress. Called when the node finishes (``finish``,
        ``done``), is halted or reset."""

    def _reset_memory(self) -> None:
        self._pending = None
        self._epoch += 1
        if self._waiting:
            self._end_wait()
        self.clear()

    # -- what update() calls -----------------------------------------------------------------
    def finish(self, result: Status) -> Status:
        """Halt the running children, then end with ``result`` (RUNNING while a halt is pending;
        the engine returns ``result`` on the tick the halts are confirmed)."""
        if self._halt_running():
            self._pending = result
            self._wait()
            return RUNNING
        self._reset_memory()
        return result

    def done(self, result: Status) -> Status:
        """End with ``result`` when no child is running: forget the progress (``clear()``) and
        let every child start afresh next time. Returns ``result``."""
        self._pending = None
        self._epoch += 1
        if self._waiting:
            self._end_wait()
        self.clear()
        return result

    def halt_children(self, keep: Node | None = None) -> None:
        """Halt the running children except ``keep`` (BehaviorTree.CPP haltChildren); a halt
        that takes time is polled by the engine on the following ticks."""
        if self._halt_running(keep):
            self._wait()

    def reset_children(self) -> None:
        """Let every child start afresh on its next tick (BehaviorTree.CPP resetChildren): a
        child's latched SUCCESS/FAILURE is released. Does not halt."""
        self._epoch += 1

    # -- structure ---------------------------------------------------------------------------
    def add_child(self, child: Node) -> Node:
        """Append ``child``; in a tree already set up, the child is set up with this node's
        blackboard and clock (a subtree added at run time)."""
        self.children.append(self._adopt(child))
        self._setup_child(child)
        return child

    def add_children(self, children: Iterable[Node]) -> None:
        for c in children:
            self.add_child(c)

    def remove_child(self, child: Node) -> None:
        """Detach ``child`` (halt it first if it may be running)."""
        self.children.remove(child)
        child.parent = None

    def replace_child(self, old: Node, new: Node) -> Node:
        """Put ``new`` in the place of ``old`` (detached), set up like :meth:`add_child`."""
        i = self.children.index(old)
        old.parent = None
        self.children[i] = self._adopt(new)
        self._setup_child(new)
        return new

    def _setup_child(self, child: Node) -> None:
        bb = self.blackboard
        if bb is not None:
            child._setup(bb, self.clock)


def _clear_to_start(guards: tuple[tuple[Node, Node], ...]) -> bool:
    """Halt stale running siblings in enclosing reactive composites; True when none is left."""
    clear = True
    for anc, on_path in guards:
        for c in anc.children:
            if c is not on_path and c.status is RUNNING:
                if c._halting:
                    c.poll_halt()
                else:
                    c.halt()
                if c.status is RUNNING:
                    clear = False
                    anc._wait()
    return clear


# -- leaves --------------------------------------------------------------------------------
class Action(Node):
    """A stateful action: implement ``on_start``/``on_running``/``on_halted``.

    Its SUCCESS/FAILURE is latched until the parent restarts, finishes or halts it.
    """

    __slots__ = ()
    _LATCH = True


def _as_status(node: Node, r: Any) -> Status:
    if r is True or r is None:
        return SUCCESS
    if r is False:
        if not node.failure_reason:
            node.failure_reason = f"{node.name} failed"
        return FAILURE
    if r is SUCCESS or r is RUNNING or r is FAILURE:
        if r is FAILURE and not node.failure_reason:
            node.failure_reason = f"{node.name} failed"
        return r  # type: ignore[no-any-return]
    raise BTError(f"{node.name} ({type(node).__name__}) returned {r!r}; expected a Status or a bool")


class SyncAction(Node):
    """An action that completes within its tick: ``fn() -> Status | bool | None``.

    True/None is SUCCESS, False FAILURE; an exception is FAILURE with ``failure_reason`` = str(exc).
    Re-run on every tick (not latched), like BehaviorTree.CPP's SyncActionNode.
    """

    __slots__ = ("fn",)

    def __init__(
        self, fn: Callable[[], Status | bool | None] | None = None, name: str | None = None, **kw: Any
    ) -> None:
        if name is None and fn is not None:
            name = getattr(fn, "__name__", None)
            if name == "<lambda>":
                name = None
        if isinstance(fn, str) and callable(name):
            fn, name = name, fn  # SyncAction("name", fn) reads naturally too
        super().__init__(name, **kw)
        self.fn = fn

    def run(self) -> Status | bool | None:
        """Override instead of passing ``fn``."""
        if self.fn is None:
            raise NotImplementedError(f"{type(self).__name__} needs fn or an override of run()")
        return self.fn()

    def _tick(self) -> Status:
        self.failure_reason = ""
        try:
            r = self.run()
        except BTError:
            raise
        except Exception as exc:  # noqa: BLE001 - a failing action is FAILURE with a reason
            self.failure_reason = str(exc) or type(exc).__name__
            return FAILURE
        if r is SUCCESS:
            return SUCCESS
        s = _as_status(self, r)
        if s is RUNNING:
            raise BTError(f"{self.name}: a SyncAction cannot return RUNNING (use Action or AsyncAction)")
        return s


class AlwaysSuccess(Node):
    """Leaf that succeeds on every tick."""

    __slots__ = ()

    def _tick(self) -> Status:
        return SUCCESS


class AlwaysFailure(Node):
    """Leaf that fails on every tick."""

    __slots__ = ()

    def _tick(self) -> Status:
        self.failure_reason = f"{self.name} failed"
        return FAILURE


class AlwaysRunning(Node):
    """Leaf that is RUNNING on every tick (halting it is immediate)."""

    __slots__ = ()

    def _tick(self) -> Status:
        return RUNNING


AsyncFn = Callable[[], Awaitable[Status | bool | None]]


class AsyncAction(Node):
    """An action backed by a coroutine: ``async def fn() -> Status | bool | None``.

    on_start creates a task on the running loop; ticks return RUNNING until it is done; then
    None/True is SUCCESS, False FAILURE, an exception FAILURE with ``failure_reason`` = str(exc).
    Halting cancels the task; the node stays halting until the task has really finished (the
    cancellation confirmed), bounded by ``halt_timeout``. When the task finishes it calls
    ``request_tick()`` so the runner wakes. Subclasses may override ``async def run(self)``.
    """

    __slots__ = ("fn", "_task")
    _LATCH = True

    def __init__(self, fn: AsyncFn | None = None, name: str | None = None, **kw: Any) -> None:
        if name is None and fn is not None:
            name = getattr(fn, "__name__", None)
            if name == "<lambda>":
                name = None
        if isinstance(fn, str) and callable(name):
            fn, name = name, fn
        super().__init__(name, **kw)
        self.fn = fn
        self._task: asyncio.Task[Any] | None = None

    async def run(self) -> Status | bool | None:
        """The work; default awaits ``fn()``."""
        if self.fn is None:
            raise NotImplementedError(f"{type(self).__name__} needs fn or an override of run()")
        return await self.fn()

    def on_start(self) -> Status:
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            raise BTError(
                f"{self.name}: an AsyncAction must be ticked inside a running asyncio loop"
            ) from None
        task = loop.create_task(self._run_then_wake(), name=f"bt:{self.name}")
        self._task = task
        task.add_done_callback(self._task_done)
        return RUNNING

    async def _run_then_wake(self) -> Status | bool | None:
        """``run()``, then the wake-up from its last step: the tick loop resumes in the next loop
        turn and finds the task done, one turn before a done callback could wake it."""
        try:
            return await self.run()
        finally:
            if not self._halting:
                self.request_tick()

    def on_running(self) -> Status:
        task = self._task
        if task is None:
            return self.on_start()
        if not task.done():
            return RUNNING
        self._task = None
        if task.cancelled():
            self.failure_reason = f"{self.name} was cancelled"
            return FAILURE
        exc = task.exception()
        if exc is not None:
            self.failure_reason = str(exc) or type(exc).__name__
            return FAILURE
        try:
            return _as_status(self, task.result())
        except BTError as err:
            self.failure_reason = str(err)
            return FAILURE

    def on_halted(self) -> bool | None:
        task = self._task
        if task is None or task.done():
            self._task = None
            return True
        task.cancel()
        return False

    def on_halt_timeout(self) -> None:
        self._task = None

    def _task_done(self, task: asyncio.Task[Any]) -> None:
        if not task.cancelled():
            task.exception()  # mark retrieved; the outcome is read by the next tick
        if task is self._task and self._halting:
            self._task = None
            self.confirm_halted()
        elif task.cancelled():  # cancelled before it ran: its last step never woke the loop
            self.request_tick()


class Condition(Node):
    """A condition: ``fn() -> bool``; SUCCESS when true, FAILURE with "<name> is false".

    Never RUNNING, never latched: evaluated on every tick. An exception is FAILURE with the
    exception as reason.
    """

    __slots__ = ("fn",)
    kind = "Condition"
    _hook = "evaluate"

    def __init__(self, fn: Callable[[], Any] | None = None, name: str | None = None, **kw: Any) -> None:
        if name is None and fn is not None:
            name = getattr(fn, "__name__", None)
            if name == "<lambda>":
                name = None
        if isinstance(fn, str) and callable(name):
            fn, name = name, fn
        super().__init__(name, **kw)
        self.fn = fn

    def check(self) -> Any:
        """Override instead of passing ``fn``."""
        if self.fn is None:
            raise NotImplementedError(f"{type(self).__name__} needs fn or an override of check()")
        return self.fn()

    def evaluate(self) -> Status:
        """SUCCESS or FAILURE with ``failure_reason``; override for your own reasons (default:
        ``fn()``/``check()`` as described above)."""
        fn = self.fn
        try:
            if fn() if fn is not None else self.check():
                self.failure_reason = ""
                return SUCCESS
        except BTError:
            raise
        except Exception as exc:  # noqa: BLE001
            self.failure_reason = f"{self.name}: {exc or type(exc).__name__}"
            return FAILURE
        self.failure_reason = f"{self.name} is false"
        return FAILURE


class ExpressionCondition(Condition):
    """A condition written in the condition language (``opcua_skills.conditions``), evaluated
    against the node's blackboard: ``ExpressionCondition("abs(Position - Target) <= 0.001",
    name="AtTarget")``. A name that holds no value makes it FAILURE ("<name>: X is not set").
    ``names`` restricts/aliases the names as ``compile_expression`` does; syntax errors raise
    ConditionError at construction."""

    __slots__ = ("expression", "compiled")

    def __init__(
        self,
        expression: str,
        name: str | None = None,
        names: Any = None,
        **kw: Any,
    ) -> None:
        from opcua_skills.conditions import compile_expression

        super().__init__(None, name if name is not None else expression, **kw)
        self.expression = expression
        self.compiled = compile_expression(expression, names)

    def evaluate(self) -> Status:
        return judge(self, self.compiled, self.require_blackboard(), lambda key: f"{self.name}: {key} is not set")


def judge(node: Node, expression: Callable[[Any], Any], env: Any, missing: Callable[[str], str]) -> Status:
    """Evaluate a condition expression for ``node``: SUCCESS when true; FAILURE otherwise, with
    ``node.failure_reason`` saying why (false, a value missing from ``env``, or a type error)."""
    try:
        if expression(env):
            node.failure_reason = ""
            return SUCCESS
    except KeyError as exc:
        node.failure_reason = missing(str(exc.args[0]) if exc.args else "")
        return FAILURE
    except (TypeError, ValueError, ArithmeticError) as exc:
        node.failure_reason = f"{node.name}: {exc}"
        return FAILURE
    node.failure_reason = f"{node.name} is false"
    return FAILURE
