"""The condition language: whitelist, positions of errors, speed of evaluation, and fuzzing."""

from __future__ import annotations

import ast
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from opcua_skills.conditions import ConditionError, compile_expression

ENV = {"Position": 0.5, "Target": 0.5, "Error": False, "Axis.Position": 0.3, "Count": 3}


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("abs(Position - Target) <= 0.001 and not Error", True),
        ("Axis.Position > 0.2", True),
        ("0 < Position < 1", True),
        ("0 < Position < 0.4", False),
        ("min(Position, Axis.Position) == 0.3", True),
        ("max(1, 2, Count) % 2 == 1", True),
        ("Count * 2 + 1 - 1 / 1 == 6", True),
        ("not (Error or Position > 1)", True),
        ("-Position < 0", True),
        ("'a' == 'a'", True),
    ],
)
def test_expressions_evaluate_like_python(source: str, expected: bool) -> None:
    assert compile_expression(source)(ENV) is expected


@pytest.mark.parametrize(
    ("source", "column"),
    [
        ("__import__('os')", 1),
        ("Position.__class__", 1),
        ("open('x')", 1),
        ("[1, 2]", 1),
        ("Position if Error else 1", 1),
        ("Position ** 2", 1),
        ("lambda: 1", 1),
        ("Position and x[0]", 14),
        ("Position in (1, 2)", 1),
        ("abs(Position, key=1)", 1),
        ("Position > )", 12),
        ("1 +* 2", 4),
    ],
)
def test_everything_else_is_rejected_with_its_position(source: str, column: int) -> None:
    with pytest.raises(ConditionError) as info:
        compile_expression(source)
    assert info.value.offset + 1 == column
    assert f"column {column}" in str(info.value)


def test_names_are_checked_and_mapped() -> None:
    expr = compile_expression("Target >= 0", {"Target": "Move.Target"})
    assert expr.names == frozenset({"Move.Target"})
    assert expr({"Move.Target": 1.0}) is True
    with pytest.raises(ConditionError, match="unknown name 'Targt'"):
        compile_expression("Targt >= 0", {"Target": "Move.Target"})


def test_truth_is_false_when_a_value_is_missing_or_mistyped() -> None:
    expr = compile_expression("Position > 0")
    assert expr.truth({}) is False
    assert expr.truth({"Position": "a"}) is False


def test_evaluation_costs_microseconds() -> None:
    expr = compile_expression("abs(Position - Target) <= 0.001 and not Error")
    n = 20000
    t0 = time.perf_counter()
    for _ in range(n):
        expr(ENV)
    per_call_us = (time.perf_counter() - t0) / n * 1e6
    assert per_call_us < 100  # generous: a regression to eval()-per-call or re-parsing would still pass;
    # the real figure is printed by the benchmarks, this only guards against pathologies




@settings(max_examples=400, deadline=None)
@given(st.text(max_size=80))
def test_arbitrary_text_parses_or_raises_our_error_only(text: str) -> None:
    try:
        expr = compile_expression(text)
    except ConditionError:
        return
    env = {n: 1 for n in expr.names}
    try:
        expr(env)
    except (TypeError, ZeroDivisionError, ValueError, OverflowError, KeyError):
        pass


ALPHABET = st.sampled_from(
    ["Position", "Target", "Error", "Axis.Position", "abs(", "min(", "max(", ")", ",", " and ", " or ",
     "not ", "<", "<=", "==", "!=", ">", "+", "-", "*", "/", "%", "1", "0.5", "'s'", "True", "(",
     "__import__", ".__class__", "[", "]", "lambda", ":", "**", " if ", " else ", "open", "exec"])


@settings(max_examples=400, deadline=None)
@given(st.lists(ALPHABET, max_size=12).map("".join))
def test_token_soup_never_escapes_the_whitelist(text: str) -> None:
    try:
        expr = compile_expression(text)
    except ConditionError:
        return
    allowed = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not, ast.USub, ast.UAdd,
               ast.BinOp, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Mod, ast.Compare, ast.Eq, ast.NotEq,
               ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Call, ast.Name, ast.Attribute, ast.Constant, ast.Load)
    for node in ast.walk(ast.parse(text.strip(), mode="eval")):
        assert isinstance(node, allowed), type(node).__name__
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name) and node.func.id in ("abs", "min", "max")
    env = {n: 2 for n in expr.names}
    try:
        expr(env)
    except (TypeError, ZeroDivisionError, ValueError, OverflowError, KeyError):
        pass
