"""Skill descriptions, the library, and offline plan(): text, DOT and BehaviorTree.CPP XML."""

from __future__ import annotations

import pytest

from opcua_skills.bt import ReactiveFallback, ReactiveSequence, Status
from opcua_skills.bt.render import render_dot, render_text
from opcua_skills.bt.xml import dump_xml, load_xml
from opcua_skills.planning import (
    BTFactory,
    DescriptiveFactory,
    SkillDescription,
    SkillLibrary,
    plan,
    planning_registry,
)
from opcua_skills.planning.testing import SimWorld, paper_library, tick_table

GOALS = ["safety.ok", "axis.at_target", "robot.at_target"]


# -- descriptions and library -------------------------------------------------------------------
def test_description_normalises_its_fields() -> None:
    d = SkillDescription("HMI", "GetAxisPosition", post=["axis.target_set"], provides={"Position": "axis_target"})
    assert d.key == "HMI.GetAxisPosition"
    assert d.post == ("axis.target_set",) and d.pre == ()
    assert dict(d.provides) == {"Position": "{axis_target}"}
    assert d.remap == {"Position": "{axis_target}"}
    assert d == SkillDescription("HMI", "GetAxisPosition", post=("axis.target_set",),
                                 provides={"Position": "{axis_target}"})
    assert hash(d) == hash(SkillDescription("HMI", "GetAxisPosition", post=["axis.target_set"]))
    with pytest.raises(ValueError, match="postcondition"):
        SkillDescription("Axis", "Nothing")
    with pytest.raises(ValueError, match="cost"):
        SkillDescription("Axis", "X", post=["p"], cost=-1)


def test_achievers_larger_priority_first_then_lower_cost_then_key() -> None:
    lib = SkillLibrary(
        [
            SkillDescription("B", "Cheap", post=["p"], cost=0.5),
            SkillDescription("A", "Cheap", post=["p"], cost=0.5),
            SkillDescription("Z", "Preferred", post=["p"], priority=2, cost=9.0),
            SkillDescription("C", "Dear", post=["p"], cost=3.0),
            SkillDescription("D", "Other", post=["q"]),
        ]
    )
    assert [d.key for d in lib.achievers("p")] == ["Z.Preferred", "A.Cheap", "B.Cheap", "C.Dear"]
    assert lib.achievers("nothing") == ()


def test_library_versions_snapshots_and_listeners() -> None:
    lib = SkillLibrary()
    seen: list[int] = []
    unsubscribe = lib.subscribe(lambda library: seen.append(library.version))
    a = SkillDescription("Axis", "Reset", post=["axis.no_error"])
    lib.add(a)
    snap = lib.snapshot()
    with pytest.raises(ValueError, match="already"):
        lib.add(a)
    lib.add(a, replace=True)  # identical: no change
    lib.add(SkillDescription("Axis", "PowerOn", post=["axis.powered"]))
    assert lib.remove_device("Axis") and len(lib) == 0
    assert seen == [1, 2, 3]
    assert snap.version == 1 and "Axis.Reset" in snap and snap.achievers("axis.no_error") == (a,)
    unsubscribe()
    lib.add(a)
    assert seen == [1, 2, 3] and lib.version == 4
    assert not lib.discard("Nope.Nothing")
    with pytest.raises(KeyError):
        lib.remove("Nope.Nothing")


def test_sim_world_and_descriptive_factory_are_bt_factories() -> None:
    assert isinstance(SimWorld(), BTFactory)
    assert isinstance(DescriptiveFactory(), BTFactory)


# -- offline plan ---------------------------------------------------------------------------
def offline() -> tuple[SkillLibrary, object]:
    lib = SkillLibrary(paper_library())
    tree = plan(GOALS, lib, {"safety.ok": True, "robot.reachable": True, "axis.no_error": True})
    return lib, tree


def test_plan_expands_eagerly_what_is_not_known_true() -> None:
    _, tree = offline()
    assert isinstance(tree, ReactiveSequence) and tree.name == "Goals"
    text = render_text(tree, ascii=True)  # type: ignore[arg-type]
    assert text.splitlines()[:6] == [
        "[ ] Goals (ReactiveSequence)",
        "    [ ] safety.ok",  # known true: a plain condition
        "    [ ] axis.at_target (ReactiveFallback)",
        "        [ ] axis.at_target",
        "        [ ] Axis.MoveAbsolute (ReactiveFallback)",
        "            [ ] axis.at_target",
    ]
    assert "HMI.GetAxisPosition (ReactiveFallback)" in text  # unknown target: looked for
    assert "Axis.Reset" not in text  # axis.no_error known true
    assert "Axis.PowerOn (ReactiveFallback)" in text
    assert "[ ] robot.reachable\n" in text and "robot.reachable (ReactiveFallback)" not in text


def test_unknown_counts_as_false_and_the_depth_cap_bounds_the_plan() -> None:
    lib = SkillLibrary(paper_library())
    full = render_text(plan(GOALS, lib), ascii=True)
    assert "Safety.Acknowledge (ReactiveFallback)" in full and "Axis.Reset (ReactiveFallback)" in full
    shallow = render_text(plan(GOALS, lib, depth_cap=1), ascii=True)
    assert "Axis.MoveAbsolute (ReactiveFallback)" in shallow
    assert "HMI.GetAxisPosition" not in shallow
    flat = plan(GOALS, lib, depth_cap=0)
    assert [type(c) for c in flat.children] == [type(flat.children[0])] * 3
    assert not any(isinstance(c, ReactiveFallback) for c in flat.children)


def test_plan_renders_to_dot() -> None:
    _, tree = offline()
    dot = render_dot(tree)  # type: ignore[arg-type]
    assert dot.startswith('digraph "BT" {')
    assert 'label="R?\\nAxis.MoveAbsolute"' in dot
    assert 'label="axis.target_set", shape=ellipse' in dot


def test_plan_exports_to_btcpp_xml_and_loads_back_with_the_registry() -> None:
    lib, tree = offline()
    reg = planning_registry(lib)
    xml = dump_xml(tree, reg)  # type: ignore[arg-type]
    assert '<Axis.MoveAbsolute Target="{axis_target}"/>' in xml
    assert '<HMI.GetAxisPosition Position="{axis_target}"/>' in xml
    assert '<Predicate name="axis.at_target" predicate="axis.at_target"/>' in xml
    assert '<Action ID="HMI.GetAxisPosition">' in xml and '<output_port name="Position"/>' in xml
    loaded = load_xml(xml, reg)
    assert render_text(loaded) == render_text(tree)  # type: ignore[arg-type]
    assert dump_xml(loaded, reg) == xml


def test_an_offline_plan_runs_when_given_a_real_factory() -> None:
    w = SimWorld({"safety.ok": True, "robot.reachable": True, "axis.no_error": True, "axis.powered": True})
    w.behave("HMI.GetAxisPosition", ticks=0, results={"Position": 0.7})
    w.behave("Axis.MoveAbsolute", ticks=0)
    w.behave("Robot.MoveTo", ticks=0)
    tree = plan(GOALS, SkillLibrary(paper_library()), w.state, factory=w)
    tree.setup()
    assert tick_table(tree, w, 2, until_done=True) == [
        "S | start HMI.GetAxisPosition, done HMI.GetAxisPosition, start Axis.MoveAbsolute, "
        "done Axis.MoveAbsolute, start Robot.MoveTo, done Robot.MoveTo"
    ]
    assert w.params[("Axis.MoveAbsolute", "Target")] == 0.7


def test_placeholder_skills_fail_with_a_reason_when_ticked() -> None:
    tree = plan(["axis.no_error"], SkillLibrary(paper_library()))
    assert tree.tick() is Status.FAILURE
    assert tree.failure_reason == "Axis.Reset is a planned skill, not bound to a device"
