"""Property tests over random trees: the contract holds for every shape and script."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from opcua_skills.bt import (
    Fallback,
    ForceSuccess,
    Inverter,
    Node,
    Parallel,
    ReactiveFallback,
    ReactiveSequence,
    Retry,
    Sequence,
    SequenceWithMemory,
    Status,
)
from opcua_skills.bt.testing import ScriptedAction, ScriptedCondition, ScriptedLeaf

_script = st.text(alphabet="SFR", min_size=1, max_size=6)


def _leaf(kind: int, script: str) -> Node:
    if kind == 0:
        return ScriptedAction(script)
    if kind == 1:
        return ScriptedLeaf(script)
    return ScriptedCondition(script.replace("R", "S"))


leaves = st.builds(_leaf, st.integers(0, 2), _script)


def _composite(kind: int, children: list[Node]) -> Node:
    if kind == 0:
        return Sequence(children)
    if kind == 1:
        return SequenceWithMemory(children)
    if kind == 2:
        return ReactiveSequence(children)
    if kind == 3:
        return Fallback(children)
    if kind == 4:
        return ReactiveFallback(children)
    if kind == 5:
        return Parallel(children, success_threshold=max(1, len(children) // 2), failure_threshold=1)
    if kind == 6:
        return Inverter(children[0])
    if kind == 7:
        return ForceSuccess(children[0])
    return Retry(children[0], 2)


trees = st.recursive(
    leaves,
    lambda inner: st.builds(_composite, st.integers(0, 8), st.lists(inner, min_size=1, max_size=4)),
    max_leaves=12,
)


def _halts(n: Node) -> int:
    return sum(getattr(x, "halts", 0) for x in n.iterate())


@settings(max_examples=300, deadline=None)
@given(trees, st.integers(1, 8))
def test_no_tick_returns_idle_and_a_halt_leaves_every_node_idle(tree: Node, ticks: int) -> None:
    for _ in range(ticks):
        assert tree.tick() in (Status.RUNNING, Status.SUCCESS, Status.FAILURE)
        for n in tree.iterate():
            if n.status is Status.RUNNING and n.parent is not None:
                # a running node's parent is running too (no orphaned motion)
                assert n.parent.status is Status.RUNNING or n.parent.is_halting
    running_leaves = [n for n in tree.iterate() if not n.children and n.status is Status.RUNNING]
    started = [n for n in running_leaves if not n._deferred]
    before = _halts(tree)
    tree.halt()
    assert all(n.status is not Status.RUNNING for n in tree.iterate())
    # on_halted exactly once for each running leaf that had started, never for the others
    assert _halts(tree) - before == len(started)
    tree.halt()
    assert _halts(tree) - before == len(started)  # idempotent
