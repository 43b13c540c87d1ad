"""The script language, ported from BehaviorTree.CPP's tests/script_parser_test.cpp (each test
named ``test_ParserTest_<Case>``), plus the errors with file, line and column."""

from __future__ import annotations

import enum
from pathlib import Path

import pytest

from opcua_skills.bt import (
    Blackboard,
    NodeRegistry,
    ScriptError,
    Status,
    XMLTreeError,
    compile_script,
    load_xml,
)


def run(bb: Blackboard, text: str) -> object:
    return compile_script(text)(bb)


def test_ParserTest_AnyTypes() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("628", "-628", "0x100", "0X100")] == [628, -628, 256, 256]
    assert [run(bb, t) for t in ("3.14", "-3.14", "3.14e2", "3.14e-2", "3e2", "3e-2")] == [
        3.14, -3.14, 314.0, 0.0314, 300.0, 0.03]
    assert run(bb, "'hello world '") == "hello world "
    assert (run(bb, "true"), run(bb, "false")) == (True, False)


@pytest.mark.parametrize("text", ["0X100g", "0X100.", "3foo", "65.", "65.43foo"])
def test_ParserTest_AnyTypes_Failing(text: str) -> None:
    with pytest.raises(ScriptError, match="column 1"):
        compile_script(text)


def test_ParserTest_AnyTypes_Failing_unknown_name_fails_when_run() -> None:
    script = compile_script("foo")
    with pytest.raises(ScriptError, match="variable not found: foo"):
        script(Blackboard())


def test_ParserTest_Equations() -> None:
    bb = Blackboard()
    assert run(bb, "x:= 3; y:=5; x+y") == 8.0
    assert (bb["x"], bb["y"]) == (3.0, 5.0)
    for text, x in (("x+=1", 4.0), ("x += 1", 5.0), ("x-=1", 4.0), ("x -= 1", 3.0), ("x*=2", 6.0)):
        assert run(bb, text) == x and bb["x"] == x
    assert run(bb, "-x") == -6.0
    assert run(bb, "x/=2") == 3.0
    assert [run(bb, t) for t in ("y", "y/2", "y*2", "y-x")] == [5.0, 2.5, 10.0, 2.0]
    assert [run(bb, t) for t in ("y & x", "y | x", "y ^ x")] == [5 & 3, 5 | 3, 5 ^ 3]
    with pytest.raises(ScriptError):
        run(bb, "y ^ 5.1")
    assert run(bb, "A:='hello'; B:=' '; C:='world'; A+B+C") == "hello world"
    run(bb, "A= '   right'; B= ' center '; C= 'left    '  ")
    assert (bb["A"], bb["B"], bb["C"]) == ("   right", " center ", "left    ")
    for text in ("x=A", "x='msg'", "A=1.0"):  # an entry's type does not change
        with pytest.raises(ScriptError):
            run(bb, text)
    for text in (" 'hello' = 'world' ", " 'hello' = 2.0 ", " 3.0 = 2.0 "):
        with pytest.raises(ScriptError, match="left side"):
            compile_script(text)
    keys = len(bb)
    with pytest.raises(ScriptError, match=":="):
        run(bb, "new_var=69")
    assert len(bb) == keys
    assert [run(bb, t) for t in ("x < y", "y > x", "y != x", "y == x")] == [True, True, True, False]
    assert [run(bb, t) for t in (" 'hello' == 'hello'", " 'hello' != 'world'", " 'hello' < 'world'",
                                 " 'hello' > 'world'")] == [True, True, True, False]
    assert (run(bb, "y == x ? 'T' : 'F'"), run(bb, "y != x ? 'T' : 'F'")) == ("F", "T")
    assert (run(bb, "y == 5"), run(bb, "x == 3"), run(bb, " 'true' ")) == (True, True, "true")
    run(bb, "v1:= true; v2:= false")
    assert (bb["v1"], bb["v2"]) == (True, False)
    assert [run(bb, t) for t in (" v2 = true ", " v2 = !false ", " v2 = !v2 ")] == [True, True, False]
    assert (run(bb, "v1 && v2"), run(bb, "v1 || v2")) == (False, True)
    assert [run(bb, t) for t in ("(y == x) && (x == 3)", "(y == x) || (x == 3)", " y == x  &&  x == 3 ",
                                 " y == x  ||  x == 3 ")] == [False, True, False, True]
    assert run(bb, " par1:='3'; par2:=3; par1==par2") is True
    assert run(bb, " par1:='3'; par2:=4; par1!=par2") is True


def test_ParserTest_NotInitializedComparison() -> None:
    bb = Blackboard()
    bb.declare("x", int)
    for text in ("x < 0", "x == 0", "x > 0", "x + 1", "x += 1"):
        with pytest.raises(ScriptError):
            run(bb, text)


class Color(enum.IntEnum):
    RED = 1
    BLUE = 3
    GREEN = 5


def test_ParserTest_EnumsBasic() -> None:
    bb = Blackboard()
    enums = {c.name: c.value for c in Color}
    for text in ("A:=RED", "B:=RED", "C:=BLUE"):
        compile_script(text, enums)(bb)
    assert (compile_script("A==B", enums)(bb), compile_script("A!=C", enums)(bb)) == (True, True)
    assert (bb["A"], bb["B"], bb["C"]) == (Color.RED, Color.RED, Color.BLUE)


def test_ParserTest_EnumsXML() -> None:
    reg = NodeRegistry()
    reg.register_enums({"THE_ANSWER": 42})
    reg.register_enums(Color)
    t = load_xml('<root BTCPP_format="4"><BehaviorTree ID="MainTree"><Script code = "A:=THE_ANSWER; '
                 'color1:=RED; color2:=BLUE; color3:=GREEN" /></BehaviorTree></root>', reg)
    assert t.tick() is Status.SUCCESS
    assert t.blackboard is not None
    assert [t.blackboard[k] for k in ("A", "color1", "color2", "color3")] == [42, 1, 3, 5]


def test_ParserTest_Issue595() -> None:
    bb = Blackboard({"find_enemy": 0})
    t = load_xml('<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence><AlwaysSuccess/>'
                 '<AlwaysFailure _skipIf="find_enemy==0"/></Sequence></BehaviorTree></root>', None, bb)
    assert t.tick() is Status.SUCCESS


def test_ParserTest_OperatorAssociativity_Issue1029() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("5 - 2 + 1", "10 - 3 - 2", "2 + 3 - 1", "12 / 3 / 2", "12 / 3 * 2",
                                 "2 + 3 * 4 - 1")] == [4, 5, 4, 2.0, 8.0, 13]
    assert run(bb, "A:='hello'; B:=' world'; A .. B") == "hello world"
    assert run(bb, "A .. ' ' .. B") == "hello  world"


def test_ParserTest_ValidateScriptLargeError_Issue923() -> None:
    script = ("+6e66>6666.6+66\r6>6;6e62=6+6e66>66666'; en';o';o'; en'; "
              "\x7fn\x7fr;6.6+66.H>6+6\x806\x1e;@e66") * 10
    with pytest.raises(ScriptError):
        compile_script(script)


def test_ParserTest_CompareWithNegativeNumber_Issue832() -> None:
    for text, expected in (("A:=0; A!=-1", True), ("A:=-1; A!=-1", False), ("A:=0; A==-1", False),
                           ("A:=0; A>-1", True), ("A:=0; A<-1", False)):
        assert run(Blackboard(), text) is expected
    t = load_xml('<root BTCPP_format="4"><BehaviorTree ID="T"><Sequence><Script code=" A:=0 " />'
                 '<AlwaysSuccess _failureIf="A!=-1"/></Sequence></BehaviorTree></root>')
    assert t.tick() is Status.FAILURE


def test_ParserTest_NewLine() -> None:
    t = load_xml('<root BTCPP_format="4"><BehaviorTree ID="Main"><Script code="A:=5;&#10;B:=6"/>'
                 "</BehaviorTree></root>")
    assert t.tick() is Status.SUCCESS
    assert t.blackboard is not None
    assert (t.blackboard["A"], t.blackboard["B"]) == (5, 6)


@pytest.mark.parametrize("text", ["'hello", "0x", "0xG", "3e", "3e+", "", "   ", "\t\n\r"])
def test_ParserTest_TokenizerEdgeCases(text: str) -> None:
    with pytest.raises(ScriptError):
        compile_script(text)


def test_ParserTest_TokenizerEdgeCases_concatenates_digits_as_strings() -> None:
    assert run(Blackboard(), "A:='65'; B:='66'; A..B") == "6566"


def test_ParserTest_ChainedComparisons() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("1 < 2 < 3", "3 > 2 > 1", "1 < 2 > 3", "5 == 5 == 5", "5 == 5 != 3",
                                 "1 <= 2 <= 3", "3 >= 2 >= 1")] == [True, True, False, True, True, True, True]


def test_ParserTest_OperatorPrecedence() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("6 | 3 & 5", "true && (6 | 0)", "false || true && true",
                                 "false && true || true", "(2 + 3) * 4", "2 * (3 + 4)")] == [
        7, True, True, True, 20, 14]


def test_ParserTest_UnaryOperators() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("!true", "!false", "!!true", "~0", "-(3 + 2)", "10 + -3")] == [
        False, True, True, ~0, -5, 7]


def test_ParserTest_TernaryExpressions() -> None:
    bb = Blackboard()
    assert [run(bb, t) for t in ("true ? 1 : 2", "false ? 1 : 2", "true ? 2 + 3 : 10", "false ? 10 : 2 + 3",
                                 "3 > 2 ? 'yes' : 'no'", "3 < 2 ? 'yes' : 'no'")] == [1, 2, 5, 5, "yes", "no"]


def test_ParserTest_MultipleStatements() -> None:
    bb = Blackboard()
    run(bb, "a:=1;;; b:=2;;")
    assert (bb["a"], bb["b"]) == (1.0, 2.0)
    assert run(bb, "a:=10; b:=20; a+b") == 30.0


def test_script_assignment_keeps_the_type_of_a_port_declared_entry() -> None:
    bb = Blackboard()
    bb.declare("count", int)
    run(bb, "count := 2; count *= 3")
    assert bb["count"] == 6 and isinstance(bb["count"], int)
    with pytest.raises(ScriptError, match="integer entry"):
        run(bb, "count = 2.5")


def test_root_blackboard_names_with_at() -> None:
    root = Blackboard({"speed": 1.0})
    sub = root.scope(name="Sub")
    run(sub, "@speed := @speed * 2; local := 1")
    assert root["speed"] == 2.0
    assert "local" not in root and sub["local"] == 1


def test_script_syntax_error_in_xml_names_file_line_and_column(tmp_path: Path) -> None:
    f = tmp_path / "tree.xml"
    f.write_text('<root BTCPP_format="4">\n<BehaviorTree ID="T">\n<Sequence>\n'
                 '  <AlwaysSuccess _skipIf="a &amp;&amp; (b"/>\n</Sequence>\n</BehaviorTree>\n</root>\n')
    with pytest.raises(XMLTreeError) as err:
        load_xml(f)
    assert str(err.value).startswith(f"{f}:4: AlwaysSuccess: _skipIf: column 8: expected ')'")


def test_misspelled_condition_attribute_is_refused() -> None:
    with pytest.raises(XMLTreeError, match="did you mean '_skipIf'"):
        load_xml('<root BTCPP_format="4"><BehaviorTree ID="T"><AlwaysSuccess _skipif="x"/></BehaviorTree></root>')
