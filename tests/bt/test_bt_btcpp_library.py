"""BehaviorTree.CPP 4's standard node library, per tick, ported from its own test files.

Each test is named after the BehaviorTree.CPP test it ports (``test_<Suite>_<Case>``, from
tests/gtest_<suite>.cpp); the XML is theirs where the test uses XML. Departures are documented in
docs/bt.md.
"""

from __future__ import annotations

from collections import Counter, deque
from typing import Any

import pytest

from opcua_skills.bt import (
    Action,
    AlwaysFailure,
    AlwaysSuccess,
    Blackboard,
    BTError,
    Condition,
    IfThenElse,
    InputPort,
    ManualClock,
    Node,
    NodeRegistry,
    Parallel,
    ParallelAll,
    ReactiveSequence,
    Sequence,
    Status,
    Switch2,
    SyncAction,
    TryCatch,
    WhileDoElse,
    XMLTreeError,
    dump_xml,
    load_xml,
)
from opcua_skills.bt.testing import ScriptedAction, ScriptedCondition, TickCounter, status_table

S, F, R, K = Status.SUCCESS, Status.FAILURE, Status.RUNNING, Status.SKIPPED


class KeepRunning(Action):
    """BehaviorTree.CPP's test KeepRunning: RUNNING forever; counts halts."""

    def __init__(self, name: str | None = None, **kw: Any) -> None:
        super().__init__(name, **kw)
        self.halts = 0

    def on_start(self) -> Status:
        return Status.RUNNING

    def on_running(self) -> Status:
        return Status.RUNNING

    def on_halted(self) -> None:
        self.halts += 1


def registry_with_counters(*names: str) -> tuple[NodeRegistry, Counter[str]]:
    """RegisterTestTick: SyncActions ``TestA`` ... that count their ticks and succeed."""
    reg = NodeRegistry()
    ticks: Counter[str] = Counter()

    def factory(tag: str) -> Any:
        def make(name: str | None, remap: dict[str, str]) -> Node:
            return SyncAction(lambda: ticks.update([tag]), name=name or tag)

        return make

    for n in names:
        reg.register(n, factory(n))
    reg.register("KeepRunning", KeepRunning)
    return reg, ticks


def tree(body: str, registry: NodeRegistry | None = None, blackboard: Blackboard | None = None,
         extra: str = "") -> Node:
    """Load ``<BehaviorTree ID="Main">body</BehaviorTree>`` (plus ``extra`` trees)."""
    xml = (f'<root BTCPP_format="4" main_tree_to_execute="Main"><BehaviorTree ID="Main">{body}'
           f"</BehaviorTree>{extra}</root>")
    return load_xml(xml, registry, blackboard)


def tick_while_running(root: Node, limit: int = 100) -> Status:
    """BehaviorTree.CPP tickWhileRunning: tick until the root is not RUNNING."""
    for _ in range(limit):
        s = root.tick()
        if s is not Status.RUNNING:
            return s
    raise AssertionError(f"{root.name} still RUNNING after {limit} ticks")



# -- gtest_skipping.cpp ------------------------------------------------------------------------
def test_SkippingLogic_Sequence() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    t = tree('<Sequence><Script code="A:=1"/><TestA _successIf="A==2" _failureIf="A!=1" _skipIf="A==1"/>'
             "<TestB/></Sequence>", reg)
    assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"]) == (0, 1)


def test_SkippingLogic_SkipAll() -> None:
    reg, n = registry_with_counters("TestA", "TestB", "TestC")
    t = tree('<Sequence><TestA _skipIf="A==1"/><TestB _skipIf="A&lt;2"/><TestC _skipIf="A&gt;0"/></Sequence>',
             reg, Blackboard({"A": 1}))
    assert tick_while_running(t) is K
    assert sum(n.values()) == 0
    assert t.status is Status.IDLE


def test_SkippingLogic_SkipSubtree() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    t = tree('<Sequence><TestA/><Script code=" data:=true "/><SubTree ID="sub" _skipIf="data" _autoremap="true"/>'
             "</Sequence>", reg, extra='<BehaviorTree ID="sub"><TestB/></BehaviorTree>')
    assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"]) == (1, 0)


def test_SkippingLogic_ReactiveSingleChild() -> None:
    t = tree('<ReactiveSequence><AlwaysSuccess _skipIf="flag"/></ReactiveSequence>', None, Blackboard({"flag": True}))
    assert tick_while_running(t) is K


def test_SkippingLogic_SkippingReactiveSequence() -> None:
    for value, expected_a in (("50", 2), ("10", 0)):
        reg, n = registry_with_counters("TestA")
        reg.register("AsyncActionTest", lambda name, remap: TickCounter(1, name=name))
        t = tree(f'<ReactiveSequence><Script code=" value:={value} "/><TestA _skipIf="value &lt; 25"/>'
                 "<AsyncActionTest/></ReactiveSequence>", reg)
        assert [t.tick(), t.tick()] == [R, S]
        assert n["TestA"] == expected_a


def test_SkippingLogic_WhileSkip() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    for doit, name in (("true", "TestA"), ("false", "TestB")):
        t = tree(f'<Sequence><Script code=" doit:={doit} "/><Sequence><{name} _while="doit"/></Sequence></Sequence>', reg)
        assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"]) == (1, 0)


# -- gtest_preconditions.cpp -------------------------------------------------------------------
@pytest.mark.parametrize("code", ["A:=1; B:=1; C:=3", " A:=1.1; B:=(1.0+0.1); C:= 2.0 "],
                         ids=["Integers", "DoubleEquals"])
def test_PreconditionsDecorator(code: str) -> None:
    """PreconditionsDecorator.Integers and .DoubleEquals: the same tree, A==B and A!=C."""
    reg, n = registry_with_counters("TestA", "TestB", "TestC")
    t = tree(f'<Sequence><Script code = "{code}" />'
             '<Precondition if="A==B" else="FAILURE"><TestA/></Precondition>'
             '<Precondition if="A==C" else="SUCCESS"><TestB/></Precondition>'
             '<Precondition if="A!=C" else="FAILURE"><TestC/></Precondition></Sequence>', reg)
    assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"], n["TestC"]) == (1, 0, 1)


def test_PreconditionsDecorator_StringEquals() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    t = tree("<Sequence><Script code = \"A:='hello'\" /><Script code = \"B:='world'\" />"
             "<Script code = \"C:='world'\" />"
             '<Precondition if=" A==B " else="SUCCESS"><TestA/></Precondition>'
             '<Precondition if=" B==C " else="FAILURE"><TestB/></Precondition></Sequence>', reg)
    assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"]) == (0, 1)


def test_PreconditionsDecorator_ChecksConditionOnce() -> None:
    reg, _ = registry_with_counters()
    t = tree('<Sequence><Script code = "A:=0" /><Script code = "B:=0" />'
             '<Precondition if=" A==0 " else="FAILURE"><KeepRunning _while="B==0" /></Precondition></Sequence>', reg)
    bb = t.blackboard
    assert bb is not None
    assert t.tick() is R
    bb.set("A", 1)
    assert t.tick() is R
    bb.set("B", 1)
    assert t.tick() is S


def test_PreconditionsDecorator_CanRunChildrenMultipleTimes() -> None:
    reg, n = registry_with_counters("TestA")
    t = tree('<Sequence><Script code = "A:=0" /><Script code = "B:=0" /><Script code = "C:=1" />'
             '<Repeat num_cycles="3"><Sequence><Precondition if=" A==0 " else="SUCCESS"><TestA/></Precondition>'
             '<KeepRunning _while="C==0" /><KeepRunning _while="B==0" /></Sequence></Repeat></Sequence>', reg)
    bb = t.blackboard
    assert bb is not None
    assert t.tick() is R
    assert n["TestA"] == 1
    bb.set("A", 1)
    bb.set("B", 1)
    bb.set("C", 0)
    assert t.tick() is R
    assert n["TestA"] == 1
    bb.set("A", 0)
    bb.set("C", 1)
    assert t.tick() is S
    assert n["TestA"] == 2


def test_Preconditions_Basic() -> None:
    reg, n = registry_with_counters("TestA", "TestB", "TestC", "TestD")
    t = tree('<Sequence><Script code = "A:=1" /><TestA _successIf= "A==1"/><TestB _successIf= "A==2"/>'
             '<Fallback><TestC _failureIf= "A==1"/><TestD _failureIf= "A!=1"/></Fallback></Sequence>', reg)
    assert tick_while_running(t) is S
    assert [n[k] for k in ("TestA", "TestB", "TestC", "TestD")] == [0, 1, 0, 1]


def test_Preconditions_Issue533() -> None:
    reg, n = registry_with_counters("TestA", "TestB", "TestC")
    t = tree('<Sequence><TestA _skipIf="A!=1" /><TestB _skipIf="A!=2" _onSuccess="A=1"/>'
             '<TestC _skipIf="A!=3" _onSuccess="A=2"/></Sequence>', reg, Blackboard({"A": 3}))
    counts = []
    for _ in range(3):
        t.tick()
        counts.append((n["TestA"], n["TestB"], n["TestC"]))
    assert counts == [(0, 0, 1), (0, 1, 1), (1, 1, 1)]


def test_Preconditions_Issue585() -> None:
    reg, _ = registry_with_counters()
    started: list[str] = []
    reg.register("CoroTest", lambda name, remap: SyncAction(lambda: started.append("x"), name=name))
    t = tree('<Sequence><Script code="A:=1" /><CoroTest _skipIf="A==1" /></Sequence>', reg)
    tick_while_running(t)
    assert started == []


def test_Preconditions_Issue615_NoSkipWhenRunning_A() -> None:
    t = tree('<KeepRunningUntilFailure _skipIf="check == true"><AlwaysSuccess/></KeepRunningUntilFailure>',
             None, Blackboard({"check": False}))
    assert t.tick() is R
    assert t.blackboard is not None
    t.blackboard.set("check", True)
    assert t.tick() is R


def test_Preconditions_Issue615_NoSkipWhenRunning_B() -> None:
    reg, _ = registry_with_counters()
    t = tree('<KeepRunning _skipIf="check==false"/>', reg, Blackboard({"check": False}))
    assert t.tick() is K
    assert t.blackboard is not None
    t.blackboard.set("check", True)
    assert t.tick() is R
    t.blackboard.set("check", False)
    assert t.tick() is R


def test_Preconditions_Remapping() -> None:
    reg, n = registry_with_counters("TestA", "TestB")

    class SimpleOutput(SyncAction):
        ports = (InputPort("output", object),)

        def run(self) -> bool:
            return True

    reg.register("SimpleOutput", lambda name, remap: SimpleOutput(lambda: None, name=name))
    t = tree('<Sequence><Script code="param:=true; value:=true"/><SubTree ID="Sub1" param="{param}"/>'
             '<SubTree ID="Sub1" param="{value}"/><SubTree ID="Sub1" param="true"/><TestA/></Sequence>', reg,
             extra='<BehaviorTree ID="Sub1"><Sequence><SubTree ID="Sub2" _skipIf="param != true" /></Sequence>'
                   '</BehaviorTree><BehaviorTree ID="Sub2"><TestB/></BehaviorTree>')
    assert tick_while_running(t) is S
    assert (n["TestA"], n["TestB"]) == (1, 3)


def test_Preconditions_WhileCallsOnHalt() -> None:
    reg, _ = registry_with_counters()
    t = tree('<Sequence><KeepRunning _while="A==1" _onHalted="B=69" /></Sequence>', reg, Blackboard({"A": 1, "B": 0}))
    bb = t.blackboard
    assert bb is not None
    assert t.tick() is R
    assert bb["B"] == 0
    bb.set("A", 0)
    assert t.tick() is K
    assert bb["B"] == 69
    assert t.children[0].halts == 1  # type: ignore[attr-defined]


def test_Preconditions_SkippedSequence() -> None:
    t = tree('<Sequence><AlwaysSuccess _skipIf="skip"/></Sequence>', None, Blackboard({"skip": True}))
    bb = t.blackboard
    assert bb is not None
    results = []
    for skip in (True, False, True, False):
        bb.set("skip", skip)
        results.append(tick_while_running(t))
    assert results == [K, S, K, S]


# -- gtest_postconditions.cpp ------------------------------------------------------------------
def test_PostConditions_BasicTest() -> None:
    t = tree('<Sequence><Script code = "A:=1; B:=1; C:=1; D:=1" /><AlwaysSuccess _onSuccess="B=42"/>'
             '<ForceSuccess><AlwaysSuccess _failureIf="A!=0" _onFailure="C=42"/></ForceSuccess>'
             '<ForceSuccess><AlwaysFailure _onFailure="D=42"/></ForceSuccess></Sequence>')
    assert tick_while_running(t) is S
    bb = t.blackboard
    assert bb is not None
    assert (bb["B"], bb["C"], bb["D"]) == (42, 42, 42)


def test_PostConditions_Issue539() -> None:
    t = tree('<Sequence><Script code = "x:=0; y:=0" /><RetryUntilSuccessful num_attempts="5">'
             '<AlwaysFailure _onFailure="x  += 1"  _post="y  += 1" /></RetryUntilSuccessful></Sequence>')
    assert tick_while_running(t) is F
    assert t.blackboard is not None
    assert (t.blackboard["x"], t.blackboard["y"]) == (5, 5)


def test_PostConditions_Issue601() -> None:
    clock = ManualClock()
    t = tree("<Sequence><Script code=\"test := 'start'\"/><Parallel failure_count=\"1\" success_count=\"-1\">"
             "<Sleep msec=\"1000\" _onHalted=\"test = 'halted'\" _post=\"test = 'post'\"/><AlwaysFailure/>"
             "</Parallel></Sequence>")
    t.setup(clock=clock)
    assert tick_while_running(t) is F
    assert t.blackboard is not None
    assert t.blackboard["test"] == "halted"


# -- gtest_if_then_else.cpp --------------------------------------------------------------------
def _ite(cond: str, then: str = "S", other: str | None = "S") -> tuple[Node, list[Node]]:
    c = ScriptedCondition(cond, name="cond")
    a = ScriptedAction(then, name="then")
    kids: list[Node] = [c, a]
    if other is not None:
        kids.append(ScriptedAction(other, name="else"))
    return IfThenElse("ite", kids), kids


def test_IfThenElseTest_ConditionTrue_ThenBranch() -> None:
    root, (c, a, b) = _ite("S")
    assert status_table(root, [a, b], 1) == ["S S -"]


def test_IfThenElseTest_ConditionFalse_ElseBranch() -> None:
    root, (c, a, b) = _ite("F")
    assert status_table(root, [a, b], 1) == ["S - S"]


def test_IfThenElseTest_ConditionFalse_TwoChildren_ReturnsFailure() -> None:
    root, _ = _ite("F", other=None)
    assert root.tick() is F


def test_IfThenElseTest_ThenBranchFails() -> None:
    root, _ = _ite("S", then="F")
    assert root.tick() is F


def test_IfThenElseTest_ElseBranchFails() -> None:
    root, _ = _ite("F", other="F")
    assert root.tick() is F


def test_IfThenElseTest_ConditionRunning() -> None:
    c = ScriptedAction("RS", name="cond")
    a = ScriptedAction("S", name="then")
    root = IfThenElse("ite", [c, a, AlwaysFailure()])
    assert status_table(root, [c, a], 2) == ["R R -", "S S S"]


def test_IfThenElseTest_HaltBehavior() -> None:
    root, (c, a, b) = _ite("S", then="R")
    assert root.tick() is R
    root.halt()
    assert [n.status for n in (root, a)] == [Status.IDLE, Status.IDLE]
    assert a.halts == 1  # type: ignore[attr-defined]


@pytest.mark.parametrize("count", [1, 4])
def test_IfThenElseTest_InvalidChildCount(count: int) -> None:
    with pytest.raises(BTError, match="2 or 3 children"):
        IfThenElse("ite", [AlwaysSuccess(f"c{i}") for i in range(count)]).setup()


# -- gtest_while_do_else.cpp -------------------------------------------------------------------
def test_WhileDoElseTest_ConditionTrue_DoBranch() -> None:
    c, a, b = ScriptedCondition("S", name="c"), ScriptedAction("S", name="do"), ScriptedAction("S", name="else")
    assert status_table(WhileDoElse("w", [c, a, b]), [a, b], 1) == ["S S -"]


def test_WhileDoElseTest_ConditionFalse_ElseBranch() -> None:
    c, a, b = ScriptedCondition("F", name="c"), ScriptedAction("S", name="do"), ScriptedAction("S", name="else")
    assert status_table(WhileDoElse("w", [c, a, b]), [a, b], 1) == ["S - S"]


def test_WhileDoElseTest_ConditionFalse_TwoChildren_ReturnsFailure() -> None:
    assert WhileDoElse("w", [ScriptedCondition("F"), ScriptedAction("S")]).tick() is F


def test_WhileDoElseTest_ConditionChanges_HaltsElse() -> None:
    c = ScriptedCondition("FS", name="c")
    a, b = ScriptedAction("R", name="do"), ScriptedAction("R", name="else")
    assert status_table(WhileDoElse("w", [c, a, b]), [a, b], 2) == ["R - R", "R R -"]
    assert b.halts == 1


def test_WhileDoElseTest_ConditionChanges_HaltsDo() -> None:
    c = ScriptedCondition("SF", name="c")
    a, b = ScriptedAction("R", name="do"), ScriptedAction("R", name="else")
    assert status_table(WhileDoElse("w", [c, a, b]), [a, b], 2) == ["R R -", "R - R"]
    assert a.halts == 1


def test_WhileDoElseTest_ConditionRunning() -> None:
    c = ScriptedAction("R", name="c")
    assert WhileDoElse("w", [c, AlwaysSuccess(), AlwaysSuccess()]).tick() is R


# -- gtest_switch.cpp --------------------------------------------------------------------------
def _switch(var: object | None) -> tuple[Node, Node, Node, Node]:
    a1, a2, d = ScriptedAction("R", name="a1"), ScriptedAction("R", name="a2"), ScriptedAction("R", name="def")
    bb = Blackboard() if var is None else Blackboard({"my_var": var})
    root = Switch2("sw", [a1, a2, d], variable="{my_var}", case_values=("1", "42")).setup(bb)
    return root, a1, a2, d


def test_SwitchTest_DefaultCase() -> None:
    root, a1, a2, d = _switch("")
    assert status_table(root, [a1, a2, d], 1) == ["R - - R"]


def test_SwitchTest_Case1() -> None:
    root, a1, a2, d = _switch("1")
    assert status_table(root, [a1, a2, d], 1) == ["R R - -"]


def test_SwitchTest_Case2() -> None:
    root, a1, a2, d = _switch(42)
    assert status_table(root, [a1, a2, d], 1) == ["R - R -"]


def test_SwitchTest_CaseNone() -> None:
    root, a1, a2, d = _switch(None)
    assert status_table(root, [a1, a2, d], 1) == ["R - - R"]


@pytest.mark.parametrize(("value", "row"), [("", "R - - R"), ("42", "R - R -")],
                         ids=["CaseSwitchToDefault", "CaseSwitchToAction2"])
def test_SwitchTest(value: str, row: str) -> None:
    """SwitchTest.CaseSwitchToDefault and .CaseSwitchToAction2: the variable changes while case 1
    runs; case 1 is halted and the new branch runs."""
    root, a1, a2, d = _switch("1")
    assert root.blackboard is not None
    root.tick()
    root.blackboard.set("my_var", value)
    assert status_table(root, [a1, a2, d], 1) == [row]
    assert a1.halts == 1


def test_SwitchTest_ActionFailure() -> None:
    a1 = ScriptedAction("F", name="a1")
    root = Switch2("sw", [a1, AlwaysSuccess(), AlwaysSuccess()], variable="1", case_values=("1", "42"))
    assert root.tick() is F


def test_SwitchStringEquality_RejectsTrailingCharacters() -> None:
    a1 = ScriptedAction("S", name="a1")
    root = Switch2("sw", [a1, AlwaysSuccess("a2"), AlwaysFailure("def")], variable="1abc", case_values=("1", "42"))
    assert root.tick() is F
    assert a1.starts == 0


# -- gtest_try_catch.cpp -----------------------------------------------------------------------
def test_TryCatchTest_AllTryChildrenSucceed() -> None:
    reg, n = registry_with_counters("TestA", "TestB", "TestC")
    assert tick_while_running(tree("<TryCatch><TestA/><TestB/><TestC/></TryCatch>", reg)) is S
    assert (n["TestA"], n["TestB"], n["TestC"]) == (1, 1, 0)


def test_TryCatchTest_FirstChildFails_CatchExecuted() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    assert tick_while_running(tree("<TryCatch><AlwaysFailure/><TestA/><TestB/></TryCatch>", reg)) is F
    assert (n["TestA"], n["TestB"]) == (0, 1)


def test_TryCatchTest_SecondChildFails_CatchExecuted() -> None:
    reg, n = registry_with_counters("TestA", "TestB")
    assert tick_while_running(tree("<TryCatch><TestA/><AlwaysFailure/><TestB/></TryCatch>", reg)) is F
    assert (n["TestA"], n["TestB"]) == (1, 1)


@pytest.mark.parametrize("catch", ["AlwaysFailure", "AlwaysSuccess"])
def test_TryCatchTest_CatchReturns_NodeStillReturnsFAILURE(catch: str) -> None:
    assert tick_while_running(tree(f"<TryCatch><AlwaysFailure/><{catch}/></TryCatch>")) is F


def test_TryCatchTest_TryChildRunning() -> None:
    t, c = ScriptedAction("RS", name="try"), ScriptedAction("S", name="catch")
    assert status_table(TryCatch("tc", [t, c]), [t, c], 2) == ["R R -", "S S -"]


def test_TryCatchTest_CatchChildRunning() -> None:
    t, c = ScriptedAction("F", name="try"), ScriptedAction("RF", name="catch")
    assert status_table(TryCatch("tc", [t, c]), [t, c], 2) == ["R F R", "F F F"]


def test_TryCatchTest_MinimumTwoChildren_ParseTimeValidation() -> None:
    with pytest.raises(XMLTreeError, match="at least 2 children"):
        tree("<TryCatch><AlwaysSuccess/></TryCatch>")


def test_TryCatchTest_ReExecuteAfterFailure() -> None:
    reg, n = registry_with_counters("TestA")
    t = tree("<TryCatch><AlwaysFailure/><TestA/></TryCatch>", reg)
    assert [tick_while_running(t), tick_while_running(t)] == [F, F]
    assert n["TestA"] == 2


@pytest.mark.parametrize(("catch_on_halt", "expected"), [("false", 0), ("true", 1)])
def test_TryCatchTest_CatchOnHalt(catch_on_halt: str, expected: int) -> None:
    reg, n = registry_with_counters("TestA")
    t = tree(f'<TryCatch catch_on_halt="{catch_on_halt}"><KeepRunning/><TestA/></TryCatch>', reg)
    assert t.tick() is R
    t.halt()
    assert n["TestA"] == expected


def test_TryCatchTest_CatchOnHalt_NotTriggeredWhenAlreadyInCatch() -> None:
    reg, n = registry_with_counters("TestA")
    t = tree('<TryCatch catch_on_halt="true"><AlwaysFailure/><KeepRunning/></TryCatch>', reg)
    assert t.tick() is R
    t.halt()
    assert t.children[1].halts == 1  # type: ignore[attr-defined]


# -- gtest_loop.cpp ----------------------------------------------------------------------------
def _recorder(values: list[object], item: type) -> NodeRegistry:
    reg = NodeRegistry()

    class Record(SyncAction):
        ports = (InputPort("value", item),)

        def run(self) -> bool:
            values.append(self.get_input("value"))
            return True

    reg.register("Record", lambda name, remap: Record(lambda: None, name=name, remap=remap), ports=Record.ports)
    return reg


@pytest.mark.parametrize(
    ("loop", "queue", "item", "expected"),
    [
        ("LoopInt", "1;2;3;4;5", int, [1, 2, 3, 4, 5]),
        ("LoopDouble", "1.5;2.5;3.5", float, [1.5, 2.5, 3.5]),
        ("LoopString", "hello;world;test", str, ["hello", "world", "test"]),
        ("LoopBool", "true;false;true", bool, [True, False, True]),
    ],
    ids=["StaticIntQueue", "StaticDoubleQueue", "StaticStringQueue", "BoolQueue"],
)
def test_LoopNode_StaticQueue(loop: str, queue: str, item: type, expected: list[object]) -> None:
    got: list[object] = []
    t = tree(f'<{loop} queue="{queue}" value="{{val}}"><Record value="{{val}}"/></{loop}>', _recorder(got, item))
    assert tick_while_running(t) is S
    assert got == expected


@pytest.mark.parametrize(("if_empty", "expected"), [("SUCCESS", S), ("FAILURE", F), ("SKIPPED", K)],
                         ids=["EmptyQueue_ReturnsSuccess", "EmptyQueue_ReturnsFailure", "EmptyQueue_ReturnsSkipped"])
def test_LoopNode_EmptyQueue(if_empty: str, expected: Status) -> None:
    got: list[object] = []
    t = tree(f'<LoopInt queue="{{q}}" if_empty="{if_empty}" value="{{v}}"><Record value="{{v}}"/></LoopInt>',
             _recorder(got, int), Blackboard({"q": deque()}))
    assert t.tick() is expected
    assert got == []


def test_LoopNode_ChildFailure_StopsLoop() -> None:
    reg = NodeRegistry()
    t = tree('<LoopInt queue="1;2;3" value="{v}"><AlwaysFailure/></LoopInt>', reg)
    assert tick_while_running(t) is F


def test_LoopNode_DynamicQueueFromBlackboard() -> None:
    got: list[object] = []
    shared = deque([10, 20, 30])
    t = tree('<LoopInt queue="{q}" value="{v}"><Record value="{v}"/></LoopInt>', _recorder(got, int),
             Blackboard({"q": shared}))
    assert tick_while_running(t) is S
    assert got == [10, 20, 30]
    assert not shared  # popped in place: the queue is shared


def test_LoopNode_VectorInput_Issue969() -> None:
    got: list[object] = []
    t = tree('<LoopInt queue="{q}" value="{v}"><Record value="{v}"/></LoopInt>', _recorder(got, int),
             Blackboard({"q": [1, 2, 3]}))
    assert tick_while_running(t) is S
    assert got == [1, 2, 3]


def test_LoopNode_RestartAfterCompletion() -> None:
    got: list[object] = []
    t = tree('<LoopInt queue="1;2" value="{v}"><Record value="{v}"/></LoopInt>', _recorder(got, int))
    assert [tick_while_running(t), tick_while_running(t)] == [S, S]
    assert got == [1, 2, 1, 2]


def test_LoopNode_RestartAfterCompletion_VectorFromBlackboard() -> None:
    got: list[object] = []
    t = tree('<LoopInt queue="{q}" value="{v}"><Record value="{v}"/></LoopInt>', _recorder(got, int),
             Blackboard({"q": [5, 6]}))
    assert [tick_while_running(t), tick_while_running(t)] == [S, S]
    assert got == [5, 6, 5, 6]


# -- gtest_updates.cpp -------------------------------------------------------------------------
def _updates(body: str, bb: Blackboard) -> tuple[Node, Blackboard]:
    return tree(body, None, bb), bb


def test_EntryUpdates_NoEntry() -> None:
    t, _ = _updates('<Sequence><WasEntryUpdated entry="A"/></Sequence>', Blackboard())
    assert t.tick() is F


def test_EntryUpdates_Initialized() -> None:
    t, _ = _updates('<Sequence><WasEntryUpdated entry="A"/></Sequence>', Blackboard({"A": 1}))
    assert t.tick() is S
    assert t.tick() is F


def test_EntryUpdates_UpdateOnce() -> None:
    t, bb = _updates('<Sequence><Script code="A:=1"/><SkipUnlessUpdated entry="A"><AlwaysSuccess/>'
                     "</SkipUnlessUpdated></Sequence>", Blackboard())
    assert t.tick() is S


def test_EntryUpdates_UpdateTwice() -> None:
    t, bb = _updates('<SkipUnlessUpdated entry="{A}"><AlwaysSuccess/></SkipUnlessUpdated>', Blackboard({"A": 1}))
    assert t.tick() is S
    assert t.tick() is K
    bb.set("A", 2)
    assert t.tick() is S


def test_WaitValueUpdate_is_running_until_the_entry_is_written() -> None:
    t, bb = _updates('<WaitValueUpdate entry="A"><AlwaysSuccess/></WaitValueUpdate>', Blackboard())
    bb.declare("A", int)
    assert [t.tick(), t.tick()] == [R, R]
    bb.set("A", 3)
    assert t.tick() is S


# -- gtest_parallel.cpp ------------------------------------------------------------------------
def _parallel(s: int, f: int, scripts: tuple[str, ...]) -> tuple[Node, list[Node]]:
    kids: list[Node] = [ScriptedAction(x, name=f"c{i}") for i, x in enumerate(scripts)]
    return Parallel("par", kids, success_threshold=s, failure_threshold=f), kids


def test_SimpleParallelTest_Threshold_neg2() -> None:
    root, kids = _parallel(-2, 1, ("S", "S", "RRS", "RRRRS"))
    assert [root.tick(), root.tick(), root.tick()] == [R, R, S]


def test_SimpleParallelTest_Threshold_neg1() -> None:
    root, kids = _parallel(-1, 1, ("S", "RS", "RRS"))
    assert [root.tick(), root.tick(), root.tick()] == [R, R, S]


def test_SimpleParallelTest_Threshold_thresholdFneg1() -> None:
    root, kids = _parallel(1, -1, ("F", "RF", "RRF"))
    assert [root.tick(), root.tick(), root.tick()] == [R, R, F]


def test_Parallel_ParallelAll() -> None:
    kids = [ScriptedAction(x, name=f"c{i}") for i, x in enumerate(("F", "RS", "RRF"))]
    pa = ParallelAll("pa", kids, max_failures=3)
    assert [pa.tick() for _ in range(3)] == [R, R, S]
    kids = [ScriptedAction(x, name=f"d{i}") for i, x in enumerate(("F", "RS", "RRF"))]
    pa = ParallelAll("pa", kids, max_failures=2)
    assert [pa.tick() for _ in range(3)] == [R, R, F]
    assert pa.failure_reason.startswith("pa: 2 of 3 failed")


def test_Parallel_skipped_children_count_towards_a_negative_success_threshold() -> None:
    t = tree('<Parallel success_count="-1"><AlwaysSuccess/><AlwaysSuccess _skipIf="true"/></Parallel>')
    assert t.tick() is S
    t = tree('<Parallel success_count="1"><AlwaysSuccess _skipIf="true"/><AlwaysSuccess _skipIf="true"/></Parallel>')
    assert t.tick() is K


# -- gtest_decorator.cpp -----------------------------------------------------------------------
def test_Decorator_RunOnce() -> None:
    reg, n = registry_with_counters("TestA")
    t = tree("<Sequence><RunOnce><TestA/></RunOnce><AlwaysSuccess/></Sequence>", reg)
    for _ in range(5):
        assert tick_while_running(t) is S
    assert n["TestA"] == 1
    t = tree('<RunOnce then_skip="false"><AlwaysFailure/></RunOnce>', reg)
    assert [t.tick(), t.tick()] == [F, F]


def test_Decorator_DelayWithXML() -> None:
    clock = ManualClock()
    t = tree('<Delay delay_msec="100"><AlwaysSuccess/></Delay>').setup(clock=clock)
    assert t.tick() is R
    clock.advance(0.05)
    assert t.tick() is R
    clock.advance(0.06)
    assert t.tick() is S


def test_RepeatTest_RepeatTestA_restarts_within_the_tick_after_running() -> None:
    c = ScriptedAction("RSRSRS", name="c")
    from opcua_skills.bt import Repeat

    d = Repeat(c, 3)
    assert status_table(d, [c], 3) == ["R R", "R R", "R R"]
    assert d.tick() is S
    assert c.starts == 3


def test_Decorator_Sleep_succeeds_after_msec_on_the_clock() -> None:
    clock = ManualClock()
    t = tree('<Sleep msec="200"/>').setup(clock=clock)
    assert t.tick() is R
    clock.advance(0.2)
    assert t.tick() is S


# -- gtest_reactive.cpp / xml_parsing.cpp ------------------------------------------------------
def test_Reactive_TwoAsyncNodesInReactiveSequence_is_refused_when_loading() -> None:
    reg, _ = registry_with_counters()
    with pytest.raises(XMLTreeError, match="more than one asynchronous child"):
        tree("<ReactiveSequence><KeepRunning/><KeepRunning/></ReactiveSequence>", reg)


def test_AsyncSequence_yields_after_each_instant_child() -> None:
    reg, n = registry_with_counters("TestA", "TestB", "TestC")
    t = tree("<AsyncSequence><TestA/><TestB/><TestC/></AsyncSequence>", reg)
    assert [t.tick(), t.tick(), t.tick()] == [R, R, S]
    assert (n["TestA"], n["TestB"], n["TestC"]) == (1, 1, 1)


def test_AsyncFallback_yields_after_each_instant_failure() -> None:
    t = tree("<AsyncFallback><AlwaysFailure/><AlwaysFailure/><AlwaysSuccess/></AsyncFallback>")
    assert [t.tick(), t.tick(), t.tick()] == [R, R, S]


# -- blackboard nodes --------------------------------------------------------------------------
def test_SetBlackboard_and_UnsetBlackboard() -> None:
    bb = Blackboard()
    bb.declare("answer", int)
    t = tree('<Sequence><SetBlackboard value="42" output_key="answer"/><SetBlackboard value="{answer}" '
             'output_key="copy"/></Sequence>', None, bb)
    assert t.tick() is S
    assert (bb["answer"], bb["copy"]) == (42, 42)
    t = tree('<UnsetBlackboard key="answer"/>', None, bb)
    assert t.tick() is S
    assert "answer" not in bb


def test_ScriptCondition_code() -> None:
    t = tree('<ScriptCondition code="battery &gt; 20 &amp;&amp; !charging"/>', None,
             Blackboard({"battery": 30.0, "charging": False}))
    assert t.tick() is S
    assert t.blackboard is not None
    t.blackboard.set("battery", 10.0)
    assert t.tick() is F
    assert "is false" in t.failure_reason


def test_Script_runtime_error_is_failure_with_the_reason() -> None:
    t = tree('<Script code="x := missing + 1"/>')
    assert t.tick() is F
    assert "variable not found: missing" in t.failure_reason


def test_scripts_are_python_api_too() -> None:
    guard = Condition(lambda: True, name="g").set_conditions(skip_if="off")
    root = Sequence("s", [guard, AlwaysSuccess()]).setup(Blackboard({"off": True}))
    assert root.tick() is S
    assert guard.status is Status.IDLE
    assert guard.conditions == {"skip_if": "off"}
    lone = Condition(lambda: True, name="lone").set_conditions(skip_if="off")
    assert ReactiveSequence("r", [lone]).setup(Blackboard({"off": True})).tick() is K


# -- gtest_blackboard.cpp ----------------------------------------------------------------------
def test_BlackboardTest_IssueSetBlackboard() -> None:
    bb = Blackboard()
    bb.declare("value", int)
    t = tree('<Sequence><SetBlackboard value="42" output_key="value" /><SubTree ID="MySubtree" value="{value}"/>'
             "</Sequence>", None, bb,
             extra='<BehaviorTree ID="MySubtree"><ScriptCondition code="value == 42"/></BehaviorTree>')
    assert tick_while_running(t) is S
    assert bb["value"] == 42


def test_BlackboardTest_SetBlackboard_Issue725() -> None:
    point = (2.0, 7.0)
    t = tree('<SetBlackboard value="{first_point}" output_key="other_point" />', None,
             Blackboard({"first_point": point}))
    assert t.tick() is S
    assert t.blackboard is not None and t.blackboard["other_point"] == point


def test_BlackboardTest_RootBlackboard() -> None:
    reg = NodeRegistry()
    said: list[object] = []

    class SaySomething(SyncAction):
        ports = (InputPort("message", str),)

        def run(self) -> bool:
            said.append(self.get_input("message"))
            return True

    reg.register("SaySomething", lambda name, remap: SaySomething(None, name=name, remap=remap),
                 ports=SaySomething.ports)
    root_bb = Blackboard()
    t = tree('<Sequence><Script code=" msg:=\'hello\' " /><SubTree ID="SubA" /><Script code=" var1:=1 " />'
             '<Script code=" @var2:=2 " /></Sequence>', reg, root_bb,
             extra='<BehaviorTree ID="SubA"><Sequence><SubTree ID="SubB" /><Script code=" @var3:=3 " />'
                   '</Sequence></BehaviorTree><BehaviorTree ID="SubB"><Sequence>'
                   '<SaySomething message="{@msg}" /><Script code=" @var4:=4 " /></Sequence></BehaviorTree>')
    assert tick_while_running(t) is S
    assert [root_bb[k] for k in ("var1", "var2", "var3", "var4")] == [1, 2, 3, 4]
    assert said == ["hello"]


def test_a_skipped_child_restarts_the_timer_of_delay_and_timeout() -> None:
    clock = ManualClock()
    t = tree('<Delay delay_msec="100"><AlwaysSuccess _skipIf="skip"/></Delay>', None,
             Blackboard({"skip": True})).setup(clock=clock)
    assert t.tick() is R
    clock.advance(0.2)
    assert t.tick() is K
    assert t.blackboard is not None
    t.blackboard.set("skip", False)
    assert t.tick() is R  # a new activation waits its delay again


def test_RetryUntilSuccessful_reads_num_attempts_from_the_blackboard() -> None:
    reg, n = registry_with_counters()
    t = tree('<RetryUntilSuccessful num_attempts="{tries}"><AlwaysFailure/></RetryUntilSuccessful>',
             reg, Blackboard({"tries": 4}))
    assert t.tick() is F
    assert t.n == 4  # type: ignore[attr-defined]
    assert 'num_attempts="{tries}"' in dump_xml(t)
    assert t.blackboard is not None
    t.blackboard.set("tries", 0)
    assert t.tick() is F and "the count in {tries}" in t.failure_reason
