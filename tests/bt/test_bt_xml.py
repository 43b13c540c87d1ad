"""BehaviorTree.CPP v4 XML: round trips, ports and remapping kept, errors with line and file."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from opcua_skills.bt import (
    Action,
    Blackboard,
    Fallback,
    ForceFailure,
    InputPort,
    Inverter,
    KeepRunningUntilFailure,
    OutputPort,
    Parallel,
    ReactiveSequence,
    Repeat,
    Retry,
    RunOnce,
    Sequence,
    SequenceWithMemory,
    Status,
    SubTree,
    Timeout,
    XMLTreeError,
    skill_bt,
)
from opcua_skills.bt.blackboard import InOutPort
from opcua_skills.bt.core import AlwaysFailure, AlwaysSuccess, ExpressionCondition
from opcua_skills.bt.render import snapshot
from opcua_skills.bt.xml import NodeRegistry, dump_xml, load_xml


class MoveAbsolute(Action):
    ports = (
        InputPort("Target", float, description="target position in m"),
        InputPort("Velocity", float, 0.2),
        OutputPort("Reached", float),
    )

    def on_start(self) -> Status:
        self.set_output("Reached", self.get_input("Target"))
        return Status.SUCCESS


class Ask(Action):
    ports = (OutputPort("Answer", str), InOutPort("Count", int, 0))

    def on_start(self) -> Status:
        return Status.SUCCESS


def registry() -> NodeRegistry:
    r = NodeRegistry()
    r.register("MoveAbsolute", MoveAbsolute)
    r.register("Ask", Ask)
    return r


DOC = """<?xml version="1.0"?>
<root BTCPP_format="4" main_tree_to_execute="MainTree">
  <BehaviorTree ID="MainTree">
    <Sequence name="task">
      <MoveAbsolute name="first" Target="0.5" Reached="{r}"/>
      <SubTree ID="Park" goal="{r}" _autoremap="true"/>
      <ReactiveFallback>
        <ExpressionCondition name="AtTarget" expression="r &gt;= 0.5"/>
        <MoveAbsolute Target="{r}" Velocity="0.1"/>
      </ReactiveFallback>
    </Sequence>
  </BehaviorTree>
  <BehaviorTree ID="Park">
    <RetryUntilSuccessful num_attempts="2">
      <MoveAbsolute Target="{goal}" Reached="{parked}"/>
    </RetryUntilSuccessful>
  </BehaviorTree>
</root>
"""


def test_load_builds_and_ticks_with_ports_and_subtree_remapping() -> None:
    bb = Blackboard()
    tree = load_xml(DOC, registry(), bb)
    assert tree.name == "task"
    assert tree.tick() is Status.SUCCESS
    assert bb["r"] == 0.5 and bb["parked"] == 0.5  # _autoremap: parked reaches the parent


def test_round_trip_keeps_structure_ports_and_remapping() -> None:
    reg = registry()
    tree = load_xml(DOC, reg)
    text = dump_xml(tree, reg)
    again = load_xml(text, reg)
    assert dump_xml(again, reg) == text
    assert snapshot(again) == snapshot(tree)
    assert 'Target="{r}"' in text and 'Velocity="0.1"' in text and '_autoremap="true"' in text
    assert '<BehaviorTree ID="Park">' in text


def test_round_trip_of_every_builtin() -> None:
    reg = registry()
    mv = lambda: MoveAbsolute(remap={"Target": "{t}"})  # noqa: E731
    tree = Sequence(
        "all",
        [
            SequenceWithMemory("swm", [mv()]),
            ReactiveSequence("rs", [AlwaysSuccess(), mv()]),
            Fallback("fb", [AlwaysFailure(), mv()]),
            Parallel("par", [mv(), mv(), mv()], success_threshold=2, failure_threshold=2),
            Inverter(ForceFailure(mv())),
            Retry(mv(), 3),
            Repeat(mv(), 2),
            Timeout(mv(), 1.5),
            RunOnce(mv()),
            KeepRunningUntilFailure(mv(), name="keep"),
            SubTree(Sequence("inner", [mv()]), "Inner", remap={"t": "{t}"}),
            ExpressionCondition("t > 0", name="Positive"),
        ],
    )
    text = dump_xml(tree, reg)
    back = load_xml(text, reg)
    assert dump_xml(back, reg) == text
    assert snapshot(back) == snapshot(tree)
    par = back.children[3]
    assert isinstance(par, Parallel) and (par.success_threshold, par.failure_threshold) == (2, 2)
    timeout = back.children[7]
    assert isinstance(timeout, Timeout) and timeout.duration == 1.5


def test_skill_bt_round_trips() -> None:
    reg = registry()
    tree = skill_bt(
        [ExpressionCondition("Target >= 0", name="TargetSet")],
        [ExpressionCondition("not Error", name="NoError")],
        [ExpressionCondition("abs(Position - Target) <= 0.001", name="AtTarget")],
        MoveAbsolute(remap={"Target": "{Target}"}),
        name="Move",
    )
    text = dump_xml(tree, reg)
    assert snapshot(load_xml(text, reg)) == snapshot(tree)


def test_dump_is_valid_btcpp_v4_with_a_tree_nodes_model_for_groot() -> None:
    reg = registry()
    root = ET.fromstring(dump_xml(load_xml(DOC, reg), reg))
    assert root.tag == "root" and root.get("BTCPP_format") == "4"
    assert root.get("main_tree_to_execute") == "MainTree"
    model = root.find("TreeNodesModel")
    assert model is not None
    move = model.find("Action[@ID='MoveAbsolute']")
    assert move is not None
    ports = {(p.tag, p.get("name"), p.get("type"), p.get("default")) for p in move}
    assert ports == {
        ("input_port", "Target", "double", None),
        ("input_port", "Velocity", "double", "0.2"),
        ("output_port", "Reached", "double", None),
    }
    assert model.find("Action[@ID='Sequence']") is None  # BT.CPP builtins are not declared
    expr = model.find("Condition[@ID='ExpressionCondition']")  # ours are, so Groot2 knows them
    assert expr is not None and expr[0].get("name") == "expression"


def _doc(body: str) -> str:
    return f'<root BTCPP_format="4" main_tree_to_execute="T">\n<BehaviorTree ID="T">\n{body}\n</BehaviorTree>\n</root>\n'


def test_unknown_node_type_is_rejected_with_its_line() -> None:
    with pytest.raises(XMLTreeError, match=r"^line 4: unknown node type 'Teleport'") as err:
        load_xml(_doc("<Sequence>\n<Teleport/>\n</Sequence>"), registry())
    assert err.value.line == 4


def test_missing_required_port_is_rejected_with_its_line() -> None:
    with pytest.raises(XMLTreeError, match=r"^line 3: MoveAbsolute 'm': missing required port 'Target'"):
        load_xml(_doc('<MoveAbsolute name="m"/>'), registry())


def test_unknown_port_is_rejected_with_its_line() -> None:
    with pytest.raises(XMLTreeError, match=r"line 3: MoveAbsolute: unknown port 'Speed'"):
        load_xml(_doc('<MoveAbsolute Target="1" Speed="2"/>'), registry())


def test_bad_literal_and_impossible_threshold_are_rejected_with_their_line() -> None:
    with pytest.raises(XMLTreeError, match=r"line 3: .*port 'Target'"):
        load_xml(_doc('<MoveAbsolute Target="far"/>'), registry())
    with pytest.raises(XMLTreeError, match=r"line 3: Parallel: .*success_threshold=3"):
        load_xml(_doc('<Parallel success_count="3"><AlwaysSuccess/><AlwaysSuccess/></Parallel>'), registry())


def test_port_type_mismatch_is_rejected_at_load_with_the_line() -> None:
    body = '<Sequence>\n<Ask Answer="{x}"/>\n<MoveAbsolute Target="{x}"/>\n</Sequence>'
    with pytest.raises(XMLTreeError, match=r"line 5: .*type mismatch on blackboard entry 'x'"):
        load_xml(_doc(body), registry())


def test_errors_name_the_file_when_loaded_from_a_file(tmp_path: Path) -> None:
    f = tmp_path / "task.xml"
    f.write_text(_doc("<Sequence>\n<Nope/>\n</Sequence>"))
    with pytest.raises(XMLTreeError) as err:
        load_xml(f, registry())
    assert str(err.value) == f"{f}:4: unknown node type 'Nope' (not in the registry)"
    assert err.value.file == str(f)
    with pytest.raises(XMLTreeError, match="task.xml:4"):
        load_xml(str(f), registry())


def test_malformed_xml_and_structure_errors() -> None:
    with pytest.raises(XMLTreeError, match="line 3: malformed XML"):
        load_xml("<root>\n<BehaviorTree ID='A'>\n<Sequence></BehaviorTree></root>")
    with pytest.raises(XMLTreeError, match="BTCPP_format='3'"):
        load_xml('<root BTCPP_format="3"><BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree></root>')
    with pytest.raises(XMLTreeError, match="SubTree 'A' includes itself"):
        load_xml('<root BTCPP_format="4"><BehaviorTree ID="A"><SubTree ID="A"/></BehaviorTree></root>')
    with pytest.raises(XMLTreeError, match="exactly one child"):
        load_xml(_doc("<Inverter><AlwaysSuccess/><AlwaysSuccess/></Inverter>"))


def test_v3_style_action_id_and_script_condition_are_read() -> None:
    bb = Blackboard({"a": 1, "b": 2})
    tree = load_xml(
        _doc(
            '<Sequence><Action ID="AlwaysSuccess"/><ScriptCondition code="a &lt; b &amp;&amp; b &lt; 3"/></Sequence>'
        ),
        None,
        bb,
    )
    assert tree.tick() is Status.SUCCESS


def test_registered_factory_function() -> None:
    reg = NodeRegistry()
    reg.register(
        "Pick",
        lambda name, remap: MoveAbsolute(name, remap={"Target": remap["Where"]}),
        [InputPort("Where", float)],
    )
    tree = load_xml(_doc('<Pick Where="0.3"/>'), reg)
    assert isinstance(tree, MoveAbsolute) and tree.get_input("Target") == 0.3


# -- Groot2 projects: include, TreeNodesModel, nearest names -----------------------------------
def _write(path: Path, body: str, main: str | None = None, head: str = "") -> Path:
    attr = f' main_tree_to_execute="{main}"' if main else ""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f'<root BTCPP_format="4"{attr}>\n{head}{body}</root>\n')
    return path


def test_include_reads_trees_relative_to_the_including_file_once(tmp_path: Path) -> None:
    """BT.CPP tests/trees: parent includes child/…, which includes its sibling and the parent."""
    _write(tmp_path / "child" / "child_no_include.xml",
           '<BehaviorTree ID="ChildNoInclude"><AlwaysSuccess/></BehaviorTree>\n')
    _write(tmp_path / "child" / "child_include_sibling.xml",
           '<BehaviorTree ID="ChildIncludeSibling"><SubTree ID="ChildNoInclude"/></BehaviorTree>\n',
           head='<include path="child_no_include.xml"/>\n<include path="../parent.xml"/>\n')
    parent = _write(tmp_path / "parent.xml",
                    '<BehaviorTree ID="Parent"><Sequence><SubTree ID="ChildIncludeSibling"/><AlwaysSuccess/>'
                    "</Sequence></BehaviorTree>\n", main="Parent",
                    head='<include path="child/child_include_sibling.xml"/>\n')
    tree = load_xml(parent)
    assert tree.tick() is Status.SUCCESS
    assert [n.name for n in tree.iterate() if isinstance(n, SubTree)] == ["ChildIncludeSibling", "ChildNoInclude"]


def test_an_error_in_an_included_file_names_that_file(tmp_path: Path) -> None:
    child = _write(tmp_path / "sub.xml", '<BehaviorTree ID="Sub">\n<Sequense/>\n</BehaviorTree>\n')
    main = _write(tmp_path / "main.xml", '<BehaviorTree ID="Main"><SubTree ID="Sub"/></BehaviorTree>\n',
                  main="Main", head='<include path="sub.xml"/>\n')
    with pytest.raises(XMLTreeError) as err:
        load_xml(main)
    assert str(err.value) == (f"{child}:3: unknown node type 'Sequense' (not in the registry); "
                              "nearest known: Sequence, AsyncSequence")


def test_a_missing_include_names_the_including_line(tmp_path: Path) -> None:
    main = _write(tmp_path / "main.xml", '<BehaviorTree ID="Main"><AlwaysSuccess/></BehaviorTree>\n',
                  head='<include path="nowhere.xml"/>\n')
    with pytest.raises(XMLTreeError, match=r"main\.xml:2: <include path='nowhere.xml'>: cannot read"):
        load_xml(main)


def test_a_type_declared_in_the_tree_nodes_model_but_not_registered_says_so() -> None:
    xml = ('<root BTCPP_format="4"><BehaviorTree ID="T"><Gripper.Open/></BehaviorTree>\n'
           '<TreeNodesModel>\n<Action ID="Gripper.Open"/></TreeNodesModel></root>')
    with pytest.raises(XMLTreeError, match=r"'Gripper.Open' is declared in the TreeNodesModel \(line 3\) but not registered"):
        load_xml(xml)


def test_btcpp4_library_nodes_and_conditions_round_trip_through_xml() -> None:
    body = (
        '<Sequence _skipIf="off" _onSuccess="runs += 1">'
        '<Script code="runs := 0; v := 2"/>'
        '<IfThenElse><ScriptCondition code="v &gt; 1"/><AlwaysSuccess/><AlwaysFailure/></IfThenElse>'
        '<Switch2 variable="{v}" case_1="1" case_2="2"><AlwaysFailure/><AlwaysSuccess/><AlwaysFailure/></Switch2>'
        '<TryCatch catch_on_halt="true"><AlwaysSuccess/><AlwaysFailure/></TryCatch>'
        '<ParallelAll max_failures="2"><AlwaysSuccess/><AlwaysSuccess/></ParallelAll>'
        '<Parallel success_count="-2" failure_count="1"><AlwaysSuccess/><AlwaysSuccess/></Parallel>'
        '<RunOnce then_skip="false"><Delay delay_msec="0"><AlwaysSuccess/></Delay></RunOnce>'
        '<Precondition if="v == 2" else="SKIPPED"><Sleep msec="0"/></Precondition>'
        '<LoopInt queue="1;2" value="{item}"><AlwaysSuccess _while="item &gt; 0"/></LoopInt>'
        '<SetBlackboard value="7" output_key="w"/><UnsetBlackboard key="w"/>'
        "</Sequence>"
    )
    doc = f'<root BTCPP_format="4" main_tree_to_execute="MainTree"><BehaviorTree ID="MainTree">{body}</BehaviorTree></root>'
    bb = Blackboard({"off": False})
    first = load_xml(doc, None, bb)
    text = dump_xml(first)
    again = load_xml(text, None, Blackboard({"off": False}))
    assert dump_xml(again) == text
    assert "<TreeNodesModel>\n  </TreeNodesModel>" in text  # every node above is a BT.CPP builtin
    assert '_skipIf="off"' in text and 'then_skip="false"' in text and 'success_count="-2"' in text
    status = first.tick()
    while status is Status.RUNNING:
        status = first.tick()
    assert status is Status.SUCCESS and bb["runs"] == 1


def test_dump_models_is_a_groot2_palette_of_the_registered_types() -> None:
    from opcua_skills.bt.xml import dump_models

    reg = NodeRegistry()

    class Open(Action):
        ports = (InputPort("Width", float, 0.05, "m"), OutputPort("Held", bool))

        def on_start(self) -> Status:
            return Status.SUCCESS

    reg.register("Gripper.Open", Open)
    text = dump_models(reg)
    root = ET.fromstring(text)
    models = {m.get("ID"): m for m in root.find("TreeNodesModel")}  # type: ignore[union-attr]
    assert set(models) == {"Gripper.Open", "AlwaysRunning", "ExpressionCondition"}  # what Groot2 lacks
    model = models["Gripper.Open"]
    assert model.tag == "Action"
    ports = {p.get("name"): (p.tag, p.get("type"), p.get("default"), p.text) for p in model}
    assert ports == {"Width": ("input_port", "double", "0.05", "m"), "Held": ("output_port", "bool", None, None)}
    load_xml(text.replace("<TreeNodesModel>", '<BehaviorTree ID="T"><AlwaysSuccess/></BehaviorTree><TreeNodesModel>'))
