"""skill_bt(): the paper's Skill_BT scenarios, as per-tick tables."""

from __future__ import annotations

from opcua_skills.bt import (
    ReactiveFallback,
    ReactiveSequence,
    Sequence,
    SequenceWithMemory,
    Status,
    skill_bt,
)
from opcua_skills.bt.testing import ScriptedAction, ScriptedCondition, SlowHaltAction, status_table


def make(pre: str, inv: str, post: str, action: str = "R"):  # type: ignore[no-untyped-def]
    c_pre = ScriptedCondition(pre, name="Pre")
    c_inv = ScriptedCondition(inv, name="Inv")
    c_post = ScriptedCondition(post, name="Post")
    act = ScriptedAction(action, name="Act")
    return skill_bt([c_pre], [c_inv], [c_post], act, name="Skill"), c_pre, c_inv, c_post, act


def test_skill_bt_has_the_papers_shape() -> None:
    tree, c_pre, c_inv, c_post, act = make("S", "S", "F")
    assert isinstance(tree, ReactiveFallback) and tree.name == "Skill"
    run = tree.children[1]
    assert isinstance(run, SequenceWithMemory) and run.children[0] is c_pre
    guarded = run.children[1]
    assert isinstance(guarded, ReactiveSequence) and guarded.children == [c_inv, act]
    assert tree.children[0] is c_post


def test_postcondition_already_true_succeeds_without_ticking_pre_or_action() -> None:
    tree, c_pre, _, c_post, act = make("S", "S", "S")
    assert status_table(tree, [c_post, c_pre, act], 1) == ["S S - -"]
    assert c_pre.ticks == 0 and act.ticks == 0


def test_precondition_false_fails_and_the_action_never_starts() -> None:
    tree, c_pre, _, _, act = make("F", "S", "F")
    assert status_table(tree, [c_pre, act], 1) == ["F F -"]
    assert act.starts == 0
    assert tree.failure_reason == "Pre is false"


def test_precondition_turning_false_while_the_action_runs_is_ignored() -> None:
    tree, c_pre, _, _, act = make("SFFF", "S", "F", "RRRS")
    expected = [
        "R S R",
        "R S R",
        "R S R",
        "S S S",
    ]
    assert status_table(tree, [c_pre, act], 4) == expected
    assert c_pre.ticks == 1


def test_invariant_turning_false_halts_the_action_and_next_activation_checks_pre_again() -> None:
    tree, c_pre, c_inv, _, act = make("S", "SSF", "F")
    expected = [
        "R S S R",
        "R S S R",
        "F S F -",  # invariant false: the action is halted, the skill fails
    ]
    assert status_table(tree, [c_pre, c_inv, act], 3) == expected
    assert act.halts == 1
    assert tree.failure_reason == "Inv is false"
    c_pre.set(False)
    assert tree.tick() is Status.FAILURE  # next activation: precondition checked again
    assert c_pre.ticks == 2
    assert tree.failure_reason == "Pre is false"


def test_postcondition_becoming_true_mid_run_halts_the_action_and_succeeds() -> None:
    tree, _, _, c_post, act = make("S", "S", "FFS")
    expected = [
        "R F R",
        "R F R",
        "S S -",
    ]
    assert status_table(tree, [c_post, act], 3) == expected
    assert act.halts == 1


def test_postcondition_true_waits_for_a_slow_halt_before_succeeding() -> None:
    post = ScriptedCondition("FS", name="Post")
    act = SlowHaltAction("Act")
    tree = skill_bt([], [], [post], act, name="Skill")
    assert tree.tick() is Status.RUNNING
    assert tree.tick() is Status.RUNNING and act.is_halting
    act.confirm()
    assert tree.tick() is Status.SUCCESS


def test_empty_post_means_the_skill_always_runs_and_empty_pre_inv_mean_true() -> None:
    act = ScriptedAction("RS", name="Act")
    tree = skill_bt([], [], [], act, name="Skill")
    assert isinstance(tree, SequenceWithMemory) and tree.name == "Skill"
    assert tree.children == [act]
    assert [tree.tick(), tree.tick()] == [Status.RUNNING, Status.SUCCESS]


def test_several_conditions_become_a_sequence() -> None:
    a, b = ScriptedCondition("S", name="PoweredOn"), ScriptedCondition("F", name="NoError")
    tree = skill_bt([], [a, b], [], ScriptedAction("R", name="Act"), name="Move")
    guarded = tree.children[0]
    assert isinstance(guarded, ReactiveSequence)
    assert isinstance(guarded.children[0], Sequence) and guarded.children[0].name == "Move.Inv"
    assert tree.tick() is Status.FAILURE
    assert tree.failure_reason == "NoError is false"
