"""PA-BT backchaining (Colledanchise/Ögren) over skill descriptions, expanded at run time.

The goals (predicates, highest priority first) become a reactive sequence of conditions. A
condition that FAILS is expanded, in the tick in which it fails, into

    ReactiveFallback(C, Skill_BT(s1), Skill_BT(s2), ...)

over the skills whose postcondition contains C's predicate (larger priority first, then lower
cost, then key), each ``Skill_BT = skill_bt(pre, inv, post, factory.skill_leaf(s))``. The
skills' pre- and invariant conditions are expandable in the same way, so expansion continues
into whatever fails later, down to ``depth_cap``. Goals ``[safety.ok, axis.at_target]`` over
the paper's skills, with the axis target not set and the axis unpowered, after the first tick
(``render_text``; the HMI skill ran instantly, PowerOn is running)::

    [~] Plan (PlanRoot)
        [~] Goals (GoalSequence)
            [✓] safety.ok (Refinement)
                [✓] safety.ok
            [~] axis.at_target (Refinement)
                [✗] axis.at_target
                [~] Axis.MoveAbsolute (ReactiveFallback)
                    [✗] axis.at_target
                    [~] Axis.MoveAbsolute.Run (SequenceWithMemory)
                        [✓] axis.target_set (Refinement)
                            [✗] axis.target_set
                            [✓] HMI.GetAxisPosition (ReactiveFallback)
                                [✗] axis.target_set
                                [✓] HMI.GetAxisPosition.Run (SequenceWithMemory)
                                    [✓] HMI.GetAxisPosition
                        [~] Axis.MoveAbsolute.Guarded (ReactiveSequence)
                            [~] Axis.MoveAbsolute.Inv (GoalSequence)
                                [✓] axis.no_error (Refinement)
                                    [✓] axis.no_error
                                [~] axis.powered (Refinement)
                                    [✗] axis.powered
                                    [~] Axis.PowerOn (ReactiveFallback)
                                        [✗] axis.powered
                                        [~] Axis.PowerOn.Run (SequenceWithMemory)
                                            [✓] axis.no_error (Refinement)
                                                [✓] axis.no_error
                                            [~] Axis.PowerOn
                            [ ] Axis.MoveAbsolute

A Refinement that never failed keeps its single condition child (``safety.ok`` above).

Rules beyond the expansion:

- **depth cap**: goals have depth 0, a skill's conditions the depth of the condition it
  achieves plus one; a condition at ``depth_cap`` is not expanded and fails with the reason
  "depth cap N reached at <predicate>". A predicate already being achieved further up the same
  branch is not expanded again (a cycle).
- **conflicts** (in every GoalSequence: the goals and each skill's invariants): when a
  condition that held on its previous tick turns false while a later sibling's skill was
  active, that sibling is suspected of undoing it; after ``confirmations`` such observations
  (default 2: the livelock signature, so a single external disturbance such as an emergency
  stop never reorders the goals) the sibling's subtree is moved to the left of the condition
  it undoes, without starting the condition's achievers. Predicates in ``protected`` are
  never overtaken; two subtrees that undo each other make the sequence fail with a reason.
- **waiting for a person**: a condition that no skill achieves but that the factory's optional
  ``awaited(predicate)`` names a person's action for (an emergency stop released) is not a
  failure: its Refinement runs, ``waiting_for`` saying what it waits for, until it holds.
- **re-planning**: when the library's version changes, the root checks every expanded
  condition; if the achievers of one differ now (a skill removed, added or changed), the old
  tree is halted (waiting for slow halts, reporting RUNNING meanwhile) and replaced by a fresh
  one that starts IDLE and is ticked in the same tick.

:meth:`Planner.plan` expands eagerly instead, offline, for printing and export.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from opcua_skills.bt import Branch, BTError, Node, ReactiveFallback, ReactiveSequence, Status, skill_bt
from opcua_skills.bt.core import FAILURE, RUNNING, SKIPPED, SUCCESS

from .nodes import DescriptiveFactory
from .skills import BTFactory, LibrarySnapshot, SkillDescription, SkillLibrary

__all__ = [
    "DEFAULT_DEPTH_CAP",
    "ConflictEvent",
    "GoalSequence",
    "PlanContext",
    "PlanRoot",
    "Planner",
    "PlannerStats",
    "Refinement",
    "plan",
]

DEFAULT_DEPTH_CAP = 8


@dataclass(frozen=True)
class ConflictEvent:
    """``culprit`` (a predicate whose subtree was active) undid ``undone``; ``action`` is
    "suspected", "moved", "protected" or "mutual"."""

    culprit: str
    undone: str
    action: str
    sequence: str


@dataclass
class PlannerStats:
    """Counters of one planner (for tests and the dashboard)."""

    expansions: int = 0
    replans: int = 0
    conflicts: list[ConflictEvent] = field(default_factory=list)
    replan_reasons: list[str] = field(default_factory=list)


class PlanContext:
    """What every node of one plan shares: the library, the factory, the limits and the stats."""

    __slots__ = ("library", "factory", "depth_cap", "confirmations", "protected", "stats")

    def __init__(
        self,
        library: SkillLibrary,
        factory: BTFactory,
        depth_cap: int = DEFAULT_DEPTH_CAP,
        confirmations: int = 2,
        protected: Iterable[str] = (),
        stats: PlannerStats | None = None,
    ) -> None:
        if depth_cap < 0:
            raise ValueError("depth_cap must not be negative")
        if confirmations < 1:
            raise ValueError("confirmations must be at least 1")
        self.library = library
        self.factory = factory
        self.depth_cap = depth_cap
        self.confirmations = confirmations
        self.protected = frozenset(protected)
        self.stats = stats if stats is not None else PlannerStats()


class Refinement(ReactiveFallback):
    """A condition on ``predicate`` that backchains when it fails.

    Unexpanded it has one child, the factory's condition, and behaves exactly like it. On its
    first FAILURE it appends one Skill_BT per achiever (in planning order) and goes on as a
    ReactiveFallback: the condition is ticked first on every tick (its success halts a running
    skill), then the skills until one runs or succeeds. ``achievers`` records the descriptions
    it was expanded with (None: not expanded, or not expandable here).
    """

    __slots__ = ("predicate", "depth", "chain", "expanded", "achievers", "blocked", "awaited", "waiting_for",
                 "active_at", "_ctx", "_cond_ok")

    def __init__(self, predicate: str, ctx: PlanContext, depth: int = 0, path: tuple[str, ...] = ()) -> None:
        super().__init__(predicate, [ctx.factory.condition(predicate)])
        self.predicate = predicate
        self.depth = depth
        self.chain = path
        self.expanded = False
        self.achievers: tuple[SkillDescription, ...] | None = None
        self.blocked = ""  # why it cannot be expanded ("" when it can)
        self.awaited = ""  # what only a person can do to make it true (the factory's ``awaited``)
        self.waiting_for = ""  # ``awaited`` while this node runs waiting for it, else ""
        self.active_at = -1  # the parent's tick number when one of its skills was last active
        self._ctx = ctx
        self._cond_ok = False

    @property
    def condition(self) -> Node:
        return self.children[0]

    @property
    def skills(self) -> list[Node]:
        """The Skill_BTs it was expanded into."""
        return self.children[1:]

    def expand(self) -> None:
        """Expand now (idempotent): append the achievers' Skill_BTs, or record why not."""
        if self.expanded:
            return
        self.expanded = True
        ctx = self._ctx
        ctx.stats.expansions += 1
        if self.depth >= ctx.depth_cap:
            self.blocked = f"depth cap {ctx.depth_cap} reached at {self.predicate}"
            return
        if self.predicate in self.chain:
            self.blocked = f"cycle: {self.predicate} is already being achieved further up"
            return
        achievers = ctx.library.achievers(self.predicate)
        self.achievers = achievers
        if not achievers:
            awaited = getattr(ctx.factory, "awaited", None)
            person = awaited(self.predicate) if awaited is not None else None
            self.awaited = person or ""
            self.blocked = "" if person else f"no skill achieves {self.predicate}"
            return
        sub_path = self.chain + (self.predicate,)
        for desc in achievers:
            self.add_child(build_skill_bt(desc, ctx, self.depth + 1, sub_path))

    def _sequence(self) -> GoalSequence | None:
        p = self.parent
        return p if isinstance(p, GoalSequence) else None

    def update(self) -> Status:
        cond = self.children[0]
        s = cond.tick()
        self.waiting_for = ""
        was_ok = self._cond_ok
        self._cond_ok = s is SUCCESS
        if s is SUCCESS:
            self.failure_reason = ""
            return self.finish(SUCCESS)
        if s is RUNNING:  # a condition should never run; treat it as this node running
            self.halt_children(cond)
            return RUNNING
        seq = self._sequence()
        if was_ok and seq is not None:
            verdict = seq.undone(self)
            if verdict is not None:
                self.failure_reason = verdict
                return self.finish(FAILURE)
        if not self.expanded:
            self.expand()
        reason = cond.failure_reason
        for c in self.children[1:]:
            s = c.tick()
            if s is FAILURE or s is SKIPPED:
                reason = c.failure_reason if s is FAILURE else reason
                continue
            self.active_at = seq.tick_no if seq is not None else 0
            if s is RUNNING:
                self.halt_children(c)
                return RUNNING
            self._cond_ok = True  # achieved: a later flip to false counts as undone
            self.failure_reason = ""
            return self.finish(SUCCESS)
        if self.awaited:
            self.waiting_for = self.awaited
            self.failure_reason = ""
            return RUNNING
        self.failure_reason = self.blocked or reason or f"{self.predicate} is false"
        return self.done(FAILURE)


class GoalSequence(ReactiveSequence):
    """A ReactiveSequence of conditions (goals, or a skill's invariants) with PA-BT conflict
    resolution: see the module docstring. ``tick_no`` counts its ticks."""

    __slots__ = ("tick_no", "_ctx", "_move", "_suspects", "_moved")

    def __init__(self, name: str, children: Iterable[Node], ctx: PlanContext) -> None:
        super().__init__(name, children)
        self.tick_no = 0
        self._ctx = ctx
        self._move: Node | None = None
        self._suspects: dict[tuple[str, str], int] = {}
        self._moved: set[tuple[str, str]] = set()

    def undone(self, ref: Refinement) -> str | None:
        """Called by child ``ref`` whose condition just turned false. Returns None (go on and
        achieve it) or a failure reason (it must not start its skills now)."""
        children = self.children
        i = children.index(ref)
        prev = self.tick_no - 1
        culprits = [c for c in children[i + 1 :] if isinstance(c, Refinement) and c.active_at == prev]
        if not culprits:
            return None  # a disturbance from outside: just achieve it again
        running = [c for c in culprits if c.status is RUNNING]
        culprit = running[0] if running else culprits[0]
        stats = self._ctx.stats
        pair = (culprit.predicate, ref.predicate)
        if ref.predicate in self._ctx.protected:
            stats.conflicts.append(ConflictEvent(*pair, "protected", self.name))
            return None
        if (ref.predicate, culprit.predicate) in self._moved:
            stats.conflicts.append(ConflictEvent(*pair, "mutual", self.name))
            self._move = None
            return f"conflict: {culprit.predicate} and {ref.predicate} undo each other"
        n = self._suspects.get(pair, 0) + 1
        self._suspects[pair] = n
        if n < self._ctx.confirmations:
            stats.conflicts.append(ConflictEvent(*pair, "suspected", self.name))
            return None
        stats.conflicts.append(ConflictEvent(*pair, "moved", self.name))
        self._moved.add(pair)
        self._move = culprit
        return f"{ref.predicate} was undone by {culprit.predicate}; that subtree now runs first"

    def update(self) -> Status:
        self.tick_no += 1
        children = self.children
        i = 0
        while i < len(children):
            c = children[i]
            s = c.tick()
            move = self._move
            if move is not None:
                self._move = None
                children.remove(move)
                children.insert(i, move)
                continue  # tick the moved subtree now, in its new place
            if s is SUCCESS or s is SKIPPED:
                i += 1
                continue
            if s is RUNNING:
                self.halt_children(c)
                return RUNNING
            self.failure_reason = c.failure_reason or f"{c.name} failed"
            return self.finish(FAILURE)
        self.failure_reason = ""
        return self.done(SUCCESS)


def _conditions(preds: Sequence[str], ctx: PlanContext, depth: int, path: tuple[str, ...]) -> list[Node]:
    return [Refinement(p, ctx, depth, path) for p in preds]


def build_skill_bt(desc: SkillDescription, ctx: PlanContext, depth: int, path: tuple[str, ...]) -> Node:
    """Skill_BT of ``desc`` with expandable pre- and invariant conditions at ``depth``."""
    pre = _conditions(desc.pre, ctx, depth, path)
    inv_nodes = _conditions(desc.inv, ctx, depth, path)
    inv: Node | None
    if len(inv_nodes) > 1:
        inv = GoalSequence(f"{desc.key}.Inv", inv_nodes, ctx)
    else:
        inv = inv_nodes[0] if inv_nodes else None
    post = [ctx.factory.condition(p) for p in desc.post]
    return skill_bt(pre, inv, post, ctx.factory.skill_leaf(desc), name=desc.key)


class PlanRoot(Branch):
    """The root of a run-time plan: ticks the goal sequence and re-plans when it is stale."""

    kind = "Decorator"

    def __init__(self, planner: Planner, name: str = "Plan") -> None:
        super().__init__(name)
        self.planner = planner
        self._version = planner.library.version
        self._old: Node | None = None  # the stale tree, still halting
        self.add_child(planner.goal_sequence())

    @property
    def goals(self) -> Node:
        """The current goal sequence."""
        return self.children[0]

    def stale_reason(self) -> str:
        """Why the current tree no longer matches the library ("" if it still does)."""
        lib = self.planner.library
        for n in self.children[0].iterate():
            if isinstance(n, Refinement) and n.achievers is not None:
                now = lib.achievers(n.predicate)
                if now != n.achievers:
                    was = ", ".join(d.key for d in n.achievers) or "none"
                    new = ", ".join(d.key for d in now) or "none"
                    return f"achievers of {n.predicate} changed: {was} -> {new}"
        return ""

    def replan(self, reason: str = "requested") -> None:
        """Halt the current tree and build a fresh one (swapped in once the halt is done)."""
        stats = self.planner.stats
        stats.replans += 1
        stats.replan_reasons.append(reason)
        old = self.children[0]
        old.halt()
        self._old = old
        self._swap_if_halted()

    def _swap_if_halted(self) -> bool:
        old = self._old
        if old is None:
            return True
        if old.is_halting and not old.poll_halt():
            return False
        self._old = None
        self.replace_child(old, self.planner.goal_sequence())
        return True

    def update(self) -> Status:
        if self._old is not None and not self._swap_if_halted():
            return RUNNING
        lib = self.planner.library
        if lib.version != self._version:
            self._version = lib.version
            reason = self.stale_reason()
            if reason:
                self.replan(reason)
                if self._old is not None:
                    return RUNNING
        c = self.children[0]
        s = c.tick()
        if s is RUNNING or s is SKIPPED:
            return s
        self.failure_reason = c.failure_reason if s is FAILURE else ""
        return self.done(s)


class Planner:
    """Backchains ``goals`` (predicates, highest priority first) over ``library`` at run time.

    ``build()`` returns the root to tick (with the bt Runner, or ``tick()`` in tests); the
    library may change while it runs (re-planning, see the module docstring). ``stats`` counts
    expansions, re-plans and conflicts.
    """

    def __init__(
        self,
        library: SkillLibrary,
        factory: BTFactory,
        goals: Iterable[str],
        depth_cap: int = DEFAULT_DEPTH_CAP,
        confirmations: int = 2,
        protected: Iterable[str] = (),
        name: str = "Plan",
    ) -> None:
        _check_factory(factory)
        self.library = library
        self.factory = factory
        self.goals = tuple(goals)
        if not self.goals:
            raise ValueError("a plan needs at least one goal")
        self.name = name
        self.stats = PlannerStats()
        self._ctx = PlanContext(library, factory, depth_cap, confirmations, protected, self.stats)
        self.root: PlanRoot | None = None
        self._unsubscribe = library.subscribe(self._library_changed)

    @property
    def depth_cap(self) -> int:
        return self._ctx.depth_cap

    def goal_sequence(self) -> GoalSequence:
        """A fresh goal sequence of unexpanded Refinements (what PlanRoot ticks)."""
        return GoalSequence("Goals", _conditions(self.goals, self._ctx, 0, ()), self._ctx)

    def build(self) -> PlanRoot:
        """A fresh root (IDLE); the planner keeps the last one in ``root``."""
        self.root = PlanRoot(self, self.name)
        return self.root

    def _library_changed(self, library: SkillLibrary) -> None:
        if self.root is not None:
            self.root.request_tick()

    def close(self) -> None:
        """Stop listening to the library."""
        self._unsubscribe()

    @staticmethod
    def plan(
        goals: Iterable[str],
        library: SkillLibrary | LibrarySnapshot | Iterable[SkillDescription],
        world_state: Mapping[str, Any] | None = None,
        factory: BTFactory | None = None,
        depth_cap: int = DEFAULT_DEPTH_CAP,
    ) -> Node:
        """Expand eagerly, offline: every goal not known true (``world_state[p] is True``;
        unknown counts as false) becomes ``ReactiveFallback(C, Skill_BT...)``, recursively into
        the skills' pre- and invariant conditions, down to ``depth_cap`` and without cycles.

        The result uses plain bt composites (ReactiveSequence "Goals", ReactiveFallback per
        expansion, skill_bt) and ``factory``'s leaves (default: :class:`DescriptiveFactory`
        placeholders over ``world_state``), so it renders, exports to XML and loads back with
        :func:`planning_registry`. It does not re-plan; tick a :class:`Planner` for that.
        """
        state: Mapping[str, Any] = world_state if world_state is not None else {}
        fac: BTFactory = factory if factory is not None else DescriptiveFactory(state)
        if isinstance(library, SkillLibrary | LibrarySnapshot):
            lib: SkillLibrary | LibrarySnapshot = library
        else:
            lib = SkillLibrary(library)
        goals = tuple(goals)
        if not goals:
            raise ValueError("a plan needs at least one goal")
        if depth_cap < 0:
            raise ValueError("depth_cap must not be negative")
        achievers = lib.achievers
        condition = fac.condition

        def cond(pred: str, depth: int, path: tuple[str, ...]) -> Node:
            c = condition(pred)
            if state.get(pred) is True or depth >= depth_cap or pred in path:
                return c
            found = achievers(pred)
            if not found:
                return c
            sub = path + (pred,)
            return ReactiveFallback(pred, [c, *(skill(d, depth + 1, sub) for d in found)])

        def skill(desc: SkillDescription, depth: int, path: tuple[str, ...]) -> Node:
            pre = [cond(p, depth, path) for p in desc.pre]
            inv_nodes = [cond(p, depth, path) for p in desc.inv]
            inv: Node | None
            if len(inv_nodes) > 1:
                inv = ReactiveSequence(f"{desc.key}.Inv", inv_nodes)
            else:
                inv = inv_nodes[0] if inv_nodes else None
            post = [condition(p) for p in desc.post]
            return skill_bt(pre, inv, post, fac.skill_leaf(desc), name=desc.key)

        return ReactiveSequence("Goals", [cond(g, 0, ()) for g in goals])


plan = Planner.plan


def _check_factory(factory: Any) -> None:
    if not isinstance(factory, BTFactory):
        raise BTError(f"{factory!r} is not a BTFactory (needs skill_leaf(desc) and condition(predicate))")
