"""SubTree: a tree used inside another, with its own (scoped) blackboard.

``SubTree(child, tree_id="MoveTo", remap={"target": "{goal}"})`` gives the subtree a blackboard
in which ``target`` is the parent's ``goal`` (or a literal, ``{"speed": "0.2"}``); with
``autoremap=True`` every other key falls through to the parent (BehaviorTree.CPP ``_autoremap``).
Keys that are neither remapped nor autoremapped stay private to the subtree.
"""

from __future__ import annotations

from typing import Any

from .blackboard import Blackboard
from .core import RUNNING, SKIPPED, Branch, Node, Status

__all__ = ["SubTree"]


class SubTree(Branch):
    """Delegates ticks to its child; scopes the blackboard."""

    __slots__ = ("tree_id", "autoremap", "scope")
    kind = "SubTree"
    any_ports = True

    def __init__(
        self,
        child: Node,
        tree_id: str | None = None,
        name: str | None = None,
        *,
        remap: dict[str, Any] | None = None,
        autoremap: bool = False,
        **kw: Any,
    ) -> None:
        tid = tree_id or child.name
        super().__init__(name if name is not None else tid, remap=remap, **kw)
        self.tree_id = tid
        self.autoremap = autoremap
        self.scope: Blackboard | None = None
        self.add_child(child)

    @property
    def child(self) -> Node:
        return self.children[0]

    def child_blackboard(self, bb: Blackboard) -> Blackboard:
        self.scope = bb.scope(self.remap, self.autoremap, name=self.tree_id)
        return self.scope

    def update(self) -> Status:
        c = self.children[0]
        s = c.tick()
        if s is RUNNING or s is SKIPPED:
            return s
        self.failure_reason = c.failure_reason
        return self.done(s)
