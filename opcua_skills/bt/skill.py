"""skill_bt(): the paper's operational model of a skill.

    Skill_BT = ReactiveFallback(C_post, SequenceWithMemory(C_pre, ReactiveSequence(C_inv, F_skill)))

- postcondition already true: SUCCESS without ticking C_pre or the action;
- precondition false: FAILURE, the action never starts;
- precondition turning false while the action runs: ignored (the memory skips C_pre);
- invariant turning false: the action is halted and the skill fails; the next activation
  checks the precondition again (SequenceWithMemory forgets on failure);
- postcondition becoming true mid-run: the action is halted and the skill succeeds (the outer
  fallback is reactive: C_post is re-checked on every tick).

``pre``/``inv``/``post`` are lists of condition nodes: several become a Sequence, one is used
as is, none is left out (empty post: the skill is never "already done"; empty pre/inv: true).
"""

from __future__ import annotations

from collections.abc import Iterable

from .composites import ReactiveFallback, ReactiveSequence, Sequence, SequenceWithMemory
from .core import Node

__all__ = ["skill_bt"]


def _conjunction(conditions: Node | Iterable[Node] | None, name: str) -> Node | None:
    if conditions is None:
        return None
    if isinstance(conditions, Node):
        return conditions
    items = list(conditions)
    if not items:
        return None
    if len(items) == 1:
        return items[0]
    return Sequence(name, items)


def skill_bt(
    pre: Node | Iterable[Node] | None,
    inv: Node | Iterable[Node] | None,
    post: Node | Iterable[Node] | None,
    action: Node,
    name: str | None = None,
) -> Node:
    """Build ``Fallback(C_post, SequenceWithMemory(C_pre, ReactiveSequence(C_inv, F_skill)))``.

    The returned root is named ``name`` (default: the action's name); its children are named
    ``<name>.Post``/``.Pre``/``.Inv`` (condition groups), ``<name>.Run`` and ``<name>.Guarded``.
    """
    base = name if name is not None else action.name
    c_pre = _conjunction(pre, f"{base}.Pre")
    c_inv = _conjunction(inv, f"{base}.Inv")
    c_post = _conjunction(post, f"{base}.Post")
    guarded: Node = action if c_inv is None else ReactiveSequence(f"{base}.Guarded", [c_inv, action])
    run_name = base if c_post is None else f"{base}.Run"
    run = SequenceWithMemory(run_name, [guarded] if c_pre is None else [c_pre, guarded])
    if c_post is None:
        return run
    return ReactiveFallback(base, [c_post, run])
