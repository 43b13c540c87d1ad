"""Leaf kinds: Action hooks and latching, SyncAction, Condition."""

from __future__ import annotations

import pytest

from opcua_skills.bt import (
    Action,
    Condition,
    Inverter,
    ReactiveSequence,
    Sequence,
    Status,
    SyncAction,
)
from opcua_skills.bt.testing import ScriptedAction, ScriptedCondition, TickCounter, status_table


def test_action_hooks_on_start_then_on_running() -> None:
    calls: list[str] = []

    class Move(Action):
        def on_start(self) -> Status:
            calls.append("start")
            return Status.RUNNING

        def on_running(self) -> Status:
            calls.append("running")
            return Status.SUCCESS

    m = Move()
    assert m.name == "Move"
    assert [m.tick(), m.tick()] == [Status.RUNNING, Status.SUCCESS]
    assert calls == ["start", "running"]


def test_finished_action_is_latched_inside_a_running_reactive_sequence() -> None:
    # BehaviorTree.CPP: a finished stateful action is not restarted by re-ticks of its parent
    first = ScriptedAction("S", name="first")
    second = ScriptedAction("RRS", name="second")
    root = ReactiveSequence("root", [ScriptedCondition("S", name="guard"), first, second])
    expected = [
        "R S R",
        "R S R",
        "S S S",
    ]
    assert status_table(root, [first, second], 3) == expected
    assert first.starts == 1
    root.tick()  # a new activation restarts it
    assert first.starts == 2


def test_a_root_action_is_not_latched() -> None:
    a = TickCounter(0)
    a.tick()
    a.tick()
    assert a.ticks == 2


def test_sync_action_maps_bools_and_exceptions() -> None:
    def boom() -> bool:
        raise ValueError("no power")

    assert SyncAction(lambda: True).tick() is Status.SUCCESS
    f = SyncAction(lambda: False, name="f")
    assert f.tick() is Status.FAILURE and f.failure_reason == "f failed"
    b = SyncAction(boom)
    assert b.name == "boom"
    assert b.tick() is Status.FAILURE and b.failure_reason == "no power"


def test_condition_is_reevaluated_every_tick_and_names_itself_when_false() -> None:
    values = iter([True, False])
    c = Condition(lambda: next(values), name="PoweredOn")
    root = Inverter(Sequence("s", [c]))
    assert root.tick() is Status.FAILURE
    assert root.tick() is Status.SUCCESS
    assert c.failure_reason == "PoweredOn is false"


def test_condition_accepts_name_first() -> None:
    c = Condition("Ready", lambda: True)
    assert c.name == "Ready" and c.tick() is Status.SUCCESS


def test_condition_exception_is_failure_with_reason() -> None:
    c = Condition(lambda: 1 / 0, name="Div")
    assert c.tick() is Status.FAILURE
    assert c.failure_reason.startswith("Div: division by zero")


def test_user_action_without_hooks_says_what_to_implement() -> None:
    class Empty(Action):
        pass

    with pytest.raises(NotImplementedError, match="Empty must implement on_start or on_running"):
        Empty().tick()
