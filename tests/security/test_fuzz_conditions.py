"""Fuzzing the condition language (issue 7, item 8), beyond ``tests/core/test_conditions.py``.

That file feeds arbitrary text and token soup and checks nothing escapes the whitelist. Here:
well-formed expressions generated from the grammar must evaluate exactly like Python, ``truth``
must stay a bool for values of any type, character-level mutations of real conditions must fail
with a position inside the text, and the two bugs this found stay fixed (see the end).

Fixed budget: ``derandomize=True`` (the same examples on every run, no database), a set number of
examples each; ``OPCUA_SKILLS_FUZZ_SCALE=10`` multiplies them for a longer local run.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from opcua_skills.conditions import ConditionError, compile_expression
from opcua_skills.model import load_device

SCALE = int(os.environ.get("OPCUA_SKILLS_FUZZ_SCALE", "1"))


def budget(n: int) -> settings:
    return settings(max_examples=n * SCALE, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


NAMES = ["Position", "Target", "Error", "Count", "Speed"]

number = st.one_of(st.integers(-1000, 1000).map(str),
                   st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False).map(repr))
leaf = st.one_of(number, st.sampled_from(NAMES), st.sampled_from(["True", "False"])).map(lambda s: (s, s))
Pair = tuple[str, str]  # (the condition, the Python reference): and/or give a bool in conditions


def _combine(children: st.SearchStrategy[Pair]) -> st.SearchStrategy[Pair]:
    def binary(t: tuple[Pair, str, Pair]) -> Pair:
        (a, ra), op, (b, rb) = t
        ref = f"bool({ra} {op} {rb})" if op in ("and", "or") else f"({ra} {op} {rb})"
        return f"({a} {op} {b})", ref

    def call(t: tuple[str, list[Pair]]) -> Pair:
        return f"{t[0]}({', '.join(c for c, _ in t[1])})", f"{t[0]}({', '.join(r for _, r in t[1])})"

    ops = st.sampled_from(["+", "-", "*", "/", "%", "<", "<=", "==", "!=", ">", ">=", "and", "or"])
    cmp = st.sampled_from(["<", "<="])
    return st.one_of(
        st.tuples(children, ops, children).map(binary),
        st.tuples(st.sampled_from(["not ", "-", "+"]), children).map(
            lambda t: (f"({t[0]}{t[1][0]})", f"({t[0]}{t[1][1]})")),
        st.tuples(children, cmp, children, cmp, children).map(
            lambda t: (f"({t[0][0]} {t[1]} {t[2][0]} {t[3]} {t[4][0]})",
                       f"({t[0][1]} {t[1]} {t[2][1]} {t[3]} {t[4][1]})")),
        st.tuples(st.sampled_from(["min", "max"]), st.lists(children, min_size=2, max_size=3)).map(call),
        children.map(lambda c: (f"abs({c[0]})", f"abs({c[1]})")),
    )


expressions = st.recursive(leaf, _combine, max_leaves=12)
env_values = st.fixed_dictionaries({
    "Position": st.floats(-10, 10, allow_nan=False), "Target": st.floats(-10, 10, allow_nan=False),
    "Error": st.booleans(), "Count": st.integers(-5, 5), "Speed": st.floats(allow_nan=False, allow_infinity=False),
})


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


@budget(300)
@given(expressions, env_values)
def test_generated_expressions_evaluate_exactly_like_python(pair: Pair, env: dict[str, Any]) -> None:
    """Python is the reference, with ``bool(a and b)`` for ``a and b`` (conditions are Booleans)."""
    source, reference = pair
    expr = compile_expression(source, NAMES)
    assert expr.names <= set(NAMES)
    builtins = {"__builtins__": {}, "abs": abs, "min": min, "max": max}
    try:
        expected: Any = eval(reference, {**builtins, "bool": bool}, dict(env))  # noqa: S307 - the reference for the comparison
    except (ArithmeticError, TypeError, ValueError) as exc:
        with pytest.raises(type(exc)):
            expr(env)
        assert expr.truth(env) is False
        return
    assert _same(expr(env), expected), (source, env)
    assert expr.truth(env) is bool(expected)


any_value = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=20),
                      st.lists(st.floats(), max_size=3), st.binary(max_size=8),
                      st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


@budget(300)
@given(expressions, st.dictionaries(st.sampled_from(NAMES), any_value))
def test_truth_is_a_bool_for_values_of_any_type(pair: Pair, env: dict[str, Any]) -> None:
    """Missing names, strings, NaN, huge integers, lists, bytes: truth() answers, never raises."""
    expr = compile_expression(pair[0], NAMES)
    t0 = time.perf_counter()
    assert expr.truth(env) in (True, False)
    assert time.perf_counter() - t0 < 0.05


SHIPPED = sorted({c.expr for f in (Path(__file__).resolve().parents[2] / "devices").glob("*.yaml")
                  if f.name != "cell.yaml" for c in load_device(f).conditions.values()})
MUTATIONS = st.sampled_from(list("()[]{}.,:;'\"+-*/%<>=!~^&|@#$\\ \n\t\x00") + ["**", "__", "lambda", "if", "in",
                                                                               "is", "not", "and", "\u00e9", "1e999"])


@budget(300)
@given(st.sampled_from(SHIPPED), st.lists(st.tuples(st.integers(0, 200), st.integers(0, 2), MUTATIONS),
                                          min_size=1, max_size=3))
def test_mutated_shipped_conditions_compile_or_fail_with_a_position_inside(
        source: str, edits: list[tuple[int, int, str]]) -> None:
    for pos, dropped, text in edits:
        pos = min(pos, len(source))
        source = source[:pos] + text + source[pos + dropped:]
    try:
        expr = compile_expression(source)
    except ConditionError as err:
        assert 0 <= err.offset <= len(source), (source, err.offset)
        if source.strip():
            assert "column" in str(err) or "limited" in str(err) or "string" in str(err)
        return
    assert expr.truth({n: 0.5 for n in expr.names}) in (True, False)


# -- bugs found, pinned by name ------------------------------------------------------------------


def test_bug_string_or_array_arithmetic_allocated_without_bound() -> None:
    """``'x' * 10**11`` (or an array-valued variable times a count) evaluated by Python's
    sequence repetition: up to 100 GB for one condition. Arithmetic now takes numbers only."""
    t0 = time.perf_counter()
    assert compile_expression("'x' * 100000000000 == ''").truth({}) is False
    assert compile_expression("Offsets * Count == Offsets").truth({"Offsets": [0.0] * 3, "Count": 10**10}) is False
    assert compile_expression("'%s' % Label == 'a'").truth({"Label": "a"}) is False  # no string formatting
    assert compile_expression("Name + 'x' == 'ax'").truth({"Name": "a"}) is False
    assert time.perf_counter() - t0 < 0.1
    with pytest.raises(TypeError, match="arithmetic needs numbers"):
        compile_expression("'x' * 3")({})
    assert compile_expression("True + 1 == 2")({}) is True  # Booleans are numbers, as in Python


def test_bug_deep_nesting_compiled_but_overflowed_the_stack_when_evaluated() -> None:
    """300 nested unary minus compiled, then raised RecursionError (not caught by truth) when
    evaluated from a deep call stack such as asyncua's. Nesting is now bounded at compile time."""
    with pytest.raises(ConditionError, match="nested too deeply"):
        compile_expression("-" * 300 + "1 < 0")
    ok = compile_expression("(" * 20 + "-" * 25 + "Position" + ")" * 20 + " < 1")

    def deep(k: int) -> bool:
        return ok.truth({"Position": 0.5}) if k == 0 else deep(k - 1)

    assert deep(850) is True
