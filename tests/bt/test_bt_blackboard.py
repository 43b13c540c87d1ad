"""Blackboard: typed entries, ports, {key} remapping, SubTree scopes, build-time type errors."""

from __future__ import annotations

from typing import Any

import pytest

from opcua_skills.bt import (
    Action,
    Blackboard,
    BlackboardError,
    BTError,
    ExpressionCondition,
    InputPort,
    OutputPort,
    Sequence,
    Status,
    SubTree,
)


class Move(Action):
    ports = (InputPort("Target", float), InputPort("Velocity", float, 0.2), OutputPort("Reached", float))

    def on_start(self) -> Status:
        self.set_output("Reached", self.get_input("Target") + 0.0 * self.get_input("Velocity"))
        return Status.SUCCESS


class Ask(Action):
    ports = (OutputPort("Answer", str),)

    def on_start(self) -> Status:
        self.set_output("Answer", "0.4")
        return Status.SUCCESS


def test_typed_entry_rejects_a_value_of_another_type() -> None:
    bb = Blackboard()
    bb.declare("Target", float)
    bb.set("Target", 1)  # an int is a float here
    assert bb["Target"] == 1.0 and isinstance(bb["Target"], float)
    with pytest.raises(BlackboardError, match="'Target' is float"):
        bb.set("Target", "far")


def test_ports_read_literals_defaults_and_remapped_entries() -> None:
    bb = Blackboard({"goal": 0.5})
    m = Move("m", remap={"Target": "{goal}", "Reached": "{reached}"})
    m.setup(bb)
    assert m.get_input("Target") == 0.5
    assert m.get_input("Velocity") == 0.2
    assert m.tick() is Status.SUCCESS
    assert bb["reached"] == 0.5
    lit = Move("lit", remap={"Target": "0.25"}).setup()
    assert lit.get_input("Target") == 0.25


def test_port_remapped_with_equals_uses_the_ports_name() -> None:
    bb = Blackboard({"Target": 0.7})
    m = Move("m", remap={"Target": "{=}"}).setup(bb)
    assert m.get_input("Target") == 0.7


def test_missing_required_port_is_rejected_at_build() -> None:
    with pytest.raises(BTError, match="required input port 'Target'"):
        Move("m").setup()


def test_unknown_port_is_rejected_at_construction() -> None:
    with pytest.raises(BTError, match="has no port Speed"):
        Move("m", remap={"Speed": "1"})


def test_optional_float_port_defaults_to_none_not_a_float() -> None:
    class Tune(Action):
        ports = (InputPort("Gain", float, None),)

        def on_start(self) -> Status:
            return Status.SUCCESS

    assert Tune("t").setup().get_input("Gain") is None
    assert Tune("t", remap={"Gain": "{g}"}).setup(Blackboard({"g": None})).get_input("Gain") is None


def test_literal_that_does_not_convert_is_rejected_at_build() -> None:
    with pytest.raises(BlackboardError, match="port 'Target'"):
        Move("m", remap={"Target": "fast"}).setup()


def test_type_mismatch_between_ports_is_reported_when_the_tree_is_built() -> None:
    tree = Sequence("root", [Ask("ask", remap={"Answer": "{x}"}), Move("move", remap={"Target": "{x}"})])
    with pytest.raises(
        BlackboardError,
        match=r"type mismatch on blackboard entry 'x'.*port Target of move.*port Answer of ask",
    ):
        tree.setup(Blackboard())


def test_type_mismatch_with_an_existing_value_is_reported_when_the_tree_is_built() -> None:
    with pytest.raises(BlackboardError, match="holds 'far'"):
        Move("m", remap={"Target": "{goal}"}).setup(Blackboard({"goal": "far"}))


def test_reading_an_entry_without_value_is_an_error_naming_node_and_key() -> None:
    m = Move("m", remap={"Target": "{goal}"}).setup(Blackboard())
    with pytest.raises(BlackboardError, match=r"m: input port 'Target' reads \{goal\}"):
        m.get_input("Target")


def test_subtree_remapping_routes_keys_to_the_parent_and_keeps_others_private() -> None:
    bb = Blackboard({"goal": 0.3})
    inner = Sequence("inner", [Move("m", remap={"Target": "{target}", "Reached": "{done}"})])
    sub = SubTree(inner, "MoveTo", remap={"target": "{goal}"})
    sub.setup(bb)
    assert sub.tick() is Status.SUCCESS
    assert "done" not in bb  # private to the subtree
    assert sub.scope is not None and sub.scope["done"] == 0.3


def test_subtree_autoremap_falls_through_to_the_parent() -> None:
    bb = Blackboard({"target": 0.9})
    sub = SubTree(Move("m", remap={"Target": "{target}", "Reached": "{done}"}), "MoveTo", autoremap=True)
    sub.setup(bb)
    sub.tick()
    assert bb["done"] == 0.9


def test_subtree_remap_to_a_literal() -> None:
    sub = SubTree(Move("m", remap={"Target": "{target}"}), "MoveTo", remap={"target": 0.125}).setup()
    assert sub.child.get_input("Target") == 0.125


def test_subtree_type_mismatch_across_the_boundary_is_reported_at_build() -> None:
    bb = Blackboard()
    bb.declare("goal", str)
    sub = SubTree(Move("m", remap={"Target": "{target}"}), "MoveTo", remap={"target": "{goal}"})
    with pytest.raises(BlackboardError, match="type mismatch on blackboard entry 'goal'"):
        sub.setup(bb)


def test_listeners_see_writes_from_child_scopes() -> None:
    seen: list[tuple[str, Any]] = []
    bb = Blackboard()
    bb.subscribe(lambda k, v: seen.append((k, v)))
    sub = SubTree(Move("m", remap={"Target": "0.5", "Reached": "{r}"}), "S").setup(bb)
    sub.tick()
    assert seen == [("r", 0.5)]


def test_expression_condition_reads_the_blackboard() -> None:
    bb = Blackboard({"Position": 0.5, "Target": 0.5, "Error": False})
    c = ExpressionCondition("abs(Position - Target) <= 0.001 and not Error", name="AtTarget").setup(bb)
    assert c.tick() is Status.SUCCESS
    bb.set("Position", 0.2)
    assert c.tick() is Status.FAILURE
    assert c.failure_reason == "AtTarget is false"


def test_expression_condition_with_a_missing_name_fails_with_a_reason() -> None:
    c = ExpressionCondition("Axis.Position > 0", name="Moved").setup(Blackboard())
    assert c.tick() is Status.FAILURE
    assert c.failure_reason == "Moved: Axis.Position is not set"


def test_expression_condition_rejects_syntax_at_construction() -> None:
    from opcua_skills.conditions import ConditionError

    with pytest.raises(ConditionError):
        ExpressionCondition("__import__('os')")


def test_setup_keeps_an_empty_blackboard_it_already_has() -> None:
    """Regression: an empty Blackboard is falsy (it has __len__), and setup() replaced it."""
    from opcua_skills.bt import Blackboard, Sequence
    from opcua_skills.bt.testing import ScriptedLeaf

    bb = Blackboard()
    tree = Sequence("T", [ScriptedLeaf("S")])
    tree.setup(bb)
    tree.setup()
    assert tree.blackboard is bb
