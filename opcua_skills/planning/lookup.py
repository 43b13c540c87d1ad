"""SkillLookup: the paper's ``skill_lookup`` decorator (the diamond of its Fig. "bt-lookup-decorator").

It guards one precondition, in the pattern ``Fallback(precondition, SkillLookup(predicate))``::

    [~] EnsureTarget (Fallback)
        [✗] axis.target_set -- axis.target_set is false
        [~] lookup axis.target_set (SkillLookup)
            [~] HMI.GetAxisPosition (ReactiveFallback)      # built at tick time
                [✗] axis.target_set
                [~] HMI.GetAxisPosition.Run (SequenceWithMemory)

On the first tick of an activation it asks the library *now* (so skills of devices that appeared
after the tree was built are found) for the achievers of its predicate, in planning order
(larger priority, lower cost, key), builds the first one's Skill_BT through the factory and
ticks it as its only child. If that skill fails, the next achiever is tried in the same tick;
FAILURE when none is left, with a reason; no achiever at all is FAILURE "no skill achieves
<predicate>", never an exception. If the library changes while the child runs and the running
skill is no longer an achiever (its device disappeared), the child is halted (waiting for a slow
halt, RUNNING meanwhile) and the next achiever is looked up. Halting the lookup halts the child.

Data flow: the looked-up skill's leaf writes its results to the keys of its ``provides``; a
consumer reads them through its ``consumes`` (see :mod:`opcua_skills.planning.skills`).
"""

from __future__ import annotations

from opcua_skills.bt import Branch, InputPort, Node, Status
from opcua_skills.bt.core import FAILURE, RUNNING, SKIPPED, SUCCESS

from .backchain import PlanContext, build_skill_bt
from .skills import BTFactory, SkillDescription, SkillLibrary

__all__ = ["SkillLookup"]


class SkillLookup(Branch):
    """Find, build and run a skill that achieves ``predicate`` (see the module docstring).

    ``depth_cap`` (default 1) bounds backchaining inside the looked-up skill: 1 keeps its pre-
    and invariant conditions plain, larger values let them expand like a Planner's. ``chosen``
    is the description being (or last) run, ``tried`` the keys that failed in this activation.
    """

    kind = "Decorator"
    ports = (InputPort("predicate", str, description="the precondition's predicate to achieve"),)

    def __init__(
        self,
        predicate: str,
        library: SkillLibrary,
        factory: BTFactory,
        depth_cap: int = 1,
        name: str | None = None,
    ) -> None:
        super().__init__(name if name is not None else f"lookup {predicate}", remap={"predicate": predicate})
        self.predicate = predicate
        self.library = library
        self.factory = factory
        self._ctx = PlanContext(library, factory, depth_cap)
        self.chosen: SkillDescription | None = None
        self.tried: list[str] = []
        self.lookups = 0
        self._version = -1
        self._stale: Node | None = None

    @property
    def child(self) -> Node | None:
        return self.children[0] if self.children else None

    def clear(self) -> None:
        self.tried = []

    def _select(self) -> str:
        """Build the next untried achiever as the child; return "" or why there is none."""
        self.lookups += 1
        self._version = self.library.version
        found = self.library.achievers(self.predicate)
        for desc in found:
            if desc.key not in self.tried:
                for old in list(self.children):
                    self.remove_child(old)
                self.chosen = desc
                self.add_child(build_skill_bt(desc, self._ctx, 1, (self.predicate,)))
                return ""
        if not found:
            return f"no skill achieves {self.predicate}"
        return f"every skill achieving {self.predicate} failed ({', '.join(self.tried)})"

    def update(self) -> Status:
        stale = self._stale
        if stale is not None:
            if stale.is_halting and not stale.poll_halt():
                return RUNNING
            self._stale = None
            why = self._select()
            if why:
                return self._fail(why)
        elif self.status is not RUNNING:
            self.tried = []
            why = self._select()
            if why:
                return self._fail(why)
        elif self.library.version != self._version:
            self._version = self.library.version
            assert self.chosen is not None
            if self.chosen not in self.library.achievers(self.predicate):
                self.tried.append(self.chosen.key)
                c = self.children[0]
                c.halt()
                if c.is_halting:
                    self._stale = c
                    return RUNNING
                why = self._select()
                if why:
                    return self._fail(why)
        last = ""
        while True:
            c = self.children[0]
            s = c.tick()
            if s is RUNNING:
                return RUNNING
            if s is SUCCESS or s is SKIPPED:
                self.failure_reason = ""
                return self.done(s)
            assert self.chosen is not None
            self.tried.append(self.chosen.key)
            last = c.failure_reason or f"{self.chosen.key} failed"
            why = self._select()
            if why:
                return self._fail(f"{why}; last: {last}")

    def _fail(self, reason: str) -> Status:
        self.failure_reason = reason
        return self.done(FAILURE)
