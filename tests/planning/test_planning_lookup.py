"""SkillLookup: the paper's skill_lookup decorator, pattern Fallback(precondition, SkillLookup)."""

from __future__ import annotations

from opcua_skills.bt import Fallback, Node, ReactiveSequence, SequenceWithMemory, Status
from opcua_skills.bt.testing import ScriptedCondition
from opcua_skills.bt.xml import dump_xml, load_xml
from opcua_skills.planning import SkillDescription, SkillLibrary, SkillLookup, planning_registry
from opcua_skills.planning.testing import SimWorld, tick_table


def hmi(name: str = "GetAxisPosition", device: str = "HMI", **kw: object) -> SkillDescription:
    return SkillDescription(device, name, post=["axis.target_set"], provides={"Position": "axis_target"}, **kw)  # type: ignore[arg-type]


def consumer(w: SimWorld, lookup: SkillLookup) -> Node:
    move = SkillDescription("Axis", "MoveAbsolute", pre=["axis.target_set"], post=["axis.at_target"],
                            consumes={"Target": "axis_target"})
    ensure = Fallback("EnsureTarget", [w.condition("axis.target_set"), lookup])
    return SequenceWithMemory("MoveAxis", [ensure, w.skill_leaf(move)]).setup()


def test_no_match_is_failure_with_a_reason_never_an_exception() -> None:
    w = SimWorld()
    lookup = SkillLookup("axis.target_set", SkillLibrary(), w)
    tree = consumer(w, lookup)
    assert tree.tick() is Status.FAILURE
    assert lookup.failure_reason == "no skill achieves axis.target_set"
    assert lookup.children == []


def test_several_matches_are_chosen_deterministically_and_the_next_runs_when_one_fails() -> None:
    lib = SkillLibrary([hmi("B", "Panel2"), hmi("A", "Panel1"), hmi("Pref", "Panel3", priority=1)])
    w = SimWorld()
    w.behave("Panel3.Pref", ticks=1, fails=True)
    w.behave("Panel1.A", ticks=0, results={"Position": 0.3})
    lookup = SkillLookup("axis.target_set", lib, w)
    tree = consumer(w, lookup)
    assert tick_table(tree, w, 5, until_done=True) == [
        "R | start Panel3.Pref",
        "R | fail Panel3.Pref, start Panel1.A, done Panel1.A, start Axis.MoveAbsolute",
        "S | done Axis.MoveAbsolute",
    ]
    assert lookup.chosen is not None and lookup.chosen.key == "Panel1.A"
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.3  # the result reached the consumer


def test_every_match_failing_is_failure_naming_them() -> None:
    lib = SkillLibrary([hmi("A", "Panel1"), hmi("B", "Panel2")])
    w = SimWorld()
    w.behave("Panel1.A", ticks=0, fails=True)
    w.behave("Panel2.B", ticks=0, fails=True, reason="operator cancelled")
    lookup = SkillLookup("axis.target_set", lib, w)
    assert consumer(w, lookup).tick() is Status.FAILURE
    assert lookup.failure_reason == (
        "every skill achieving axis.target_set failed (Panel1.A, Panel2.B); last: operator cancelled"
    )


def test_a_running_looked_up_skill_is_halted_with_its_parent() -> None:
    lib = SkillLibrary([hmi()])
    w = SimWorld()
    w.behave("HMI.GetAxisPosition", ticks=10)
    guard = ScriptedCondition("SSF", name="Guard")
    lookup = SkillLookup("axis.target_set", lib, w)
    tree = ReactiveSequence("Guarded", [guard, Fallback("Ensure", [w.condition("axis.target_set"), lookup])])
    assert tick_table(tree, w, 3) == ["R | start HMI.GetAxisPosition", "R |", "F | halt HMI.GetAxisPosition"]
    assert lookup.status is Status.IDLE


def test_a_device_that_appears_later_is_found_and_one_that_disappears_is_replaced() -> None:
    lib = SkillLibrary()
    w = SimWorld()
    w.behave("Panel1.A", ticks=10)
    w.behave("Panel2.B", ticks=1, results={"Position": 0.9})
    lookup = SkillLookup("axis.target_set", lib, w)
    tree = consumer(w, lookup)
    assert tree.tick() is Status.FAILURE
    lib.add(hmi("A", "Panel1", priority=1))
    lib.add(hmi("B", "Panel2"))

    def unplug(i: int) -> None:
        if i == 2:
            lib.remove_device("Panel1")

    assert tick_table(tree, w, 8, before=unplug, until_done=True) == [
        "R | start Panel1.A",
        "R |",
        "R | halt Panel1.A, start Panel2.B",
        "R | done Panel2.B, start Axis.MoveAbsolute",
        "S | done Axis.MoveAbsolute",
    ]
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.9


def test_looked_up_skill_backchains_its_own_conditions_with_a_larger_depth_cap() -> None:
    lib = SkillLibrary(
        [
            SkillDescription("HMI", "GetAxisPosition", pre=["hmi.logged_in"], post=["axis.target_set"]),
            SkillDescription("HMI", "Login", post=["hmi.logged_in"]),
        ]
    )
    w = SimWorld()
    w.behave("HMI.Login", ticks=0)
    w.behave("HMI.GetAxisPosition", ticks=0)
    plain = SkillLookup("axis.target_set", lib, w)
    assert Fallback("E", [w.condition("axis.target_set"), plain]).tick() is Status.FAILURE
    assert plain.failure_reason.endswith("last: depth cap 1 reached at hmi.logged_in")
    deep = SkillLookup("axis.target_set", lib, w, depth_cap=3)
    assert Fallback("E", [w.condition("axis.target_set"), deep]).tick() is Status.SUCCESS
    assert w.log == ["start HMI.Login", "done HMI.Login", "start HMI.GetAxisPosition", "done HMI.GetAxisPosition"]


def test_lookup_exports_to_xml_and_loads_back_against_the_library() -> None:
    lib = SkillLibrary([hmi()])
    w = SimWorld()
    tree = Fallback("Ensure", [w.condition("axis.target_set"), SkillLookup("axis.target_set", lib, w)])
    reg = planning_registry(lib, factory=w)
    xml = dump_xml(tree, reg)
    assert '<SkillLookup name="lookup axis.target_set" predicate="axis.target_set"/>' in xml
    loaded = load_xml(xml, reg)
    found = loaded.children[1]
    assert isinstance(found, SkillLookup) and found.library is lib
    w.behave("HMI.GetAxisPosition", ticks=0)
    assert loaded.tick() is Status.SUCCESS
