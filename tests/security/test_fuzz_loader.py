"""Fuzzing the device-file loader (issue 7, item 8), beyond ``tests/core/test_model.py``.

That file feeds arbitrary text and single-character edits of one example. Here the shipped device
files are mutated line by line (deleted, duplicated, swapped, re-indented, truncated, a value
replaced) and value by value (any leaf of the parsed file replaced by an arbitrary YAML value, the
file dumped again). Every mutant either loads into a DeviceSpec whose conditions compile, or
raises SpecError naming the file and a line inside it, and never anything else.

Fixed budget: ``derandomize=True`` and a set number of examples (``OPCUA_SKILLS_FUZZ_SCALE``
multiplies them).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from opcua_skills.drivers.base import DeviceState
from opcua_skills.model import DeviceSpec, SpecError, load_device

SCALE = int(os.environ.get("OPCUA_SKILLS_FUZZ_SCALE", "1"))
DEVICES = Path(__file__).resolve().parents[2] / "devices"
FILES = {f.name: f.read_text(encoding="utf-8") for f in sorted(DEVICES.glob("*.yaml")) if f.name != "cell.yaml"}


def budget(n: int) -> settings:
    return settings(max_examples=n * SCALE, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


def loads_or_names_a_line(name: str, text: str) -> DeviceSpec | None:
    """The property: a usable spec, or SpecError(file, line within the text, reason)."""
    try:
        spec = load_device(name, text=text)
    except SpecError as err:
        assert err.file == name
        assert 1 <= err.line <= text.count("\n") + 1, f"line {err.line} for: {err.reason}"
        assert err.reason and str(err).startswith(f"{name}:{err.line}: ")
        return None
    spec.compiled_conditions()
    DeviceState(spec)  # initial values and defaults are usable
    for skill in spec.skills.values():
        for p in skill.parameters.values():
            for bound in (p.min, p.max):
                assert bound is None or math.isfinite(bound)
    return spec


SCALARS = st.sampled_from(["", "~", "0", "-1", "1e999", ".nan", "-.inf", "true", "Double", "String", "x y",
                           "[]", "{}", "[a, b]", "{type: Double}", "'quoted'", '"\\u0000"', "&a", "*a", "!!str 1",
                           "!!binary aGk=", "!!python/name:os.system", "2026-12-12", "0x10", "- item", ": :", "|",
                           "abs(", "__import__('os')", "Target >= 0", "-" * 300 + "1"])


@st.composite
def line_mutants(draw: st.DrawFn) -> tuple[str, str]:
    name = draw(st.sampled_from(sorted(FILES)))
    lines = FILES[name].splitlines()
    for _ in range(draw(st.integers(1, 3))):
        if not lines:
            break
        i = draw(st.integers(0, len(lines) - 1))
        op = draw(st.sampled_from(["delete", "duplicate", "swap", "indent", "dedent", "value", "insert", "truncate"]))
        if op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "indent":
            lines[i] = " " * draw(st.integers(1, 4)) + lines[i]
        elif op == "dedent":
            lines[i] = lines[i].lstrip()
        elif op == "value":
            head, sep, _ = lines[i].partition(": ")
            lines[i] = f"{head}{sep or ': '}{draw(SCALARS)}"
        elif op == "insert":
            col = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:col] + draw(SCALARS) + lines[i][col:]
        else:
            lines = lines[:i]
    return name, "\n".join(lines) + "\n"


@budget(300)
@given(line_mutants())
def test_line_mutants_of_shipped_files_load_or_name_a_line(mutant: tuple[str, str]) -> None:
    loads_or_names_a_line(*mutant)


yaml_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.floats(), st.text(max_size=12)),
    lambda children: st.one_of(st.lists(children, max_size=3),
                               st.dictionaries(st.text(max_size=8), children, max_size=3)),
    max_leaves=6)


def _paths(data: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix] if prefix else []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, (*prefix, i))
    return out


PARSED = {name: yaml.safe_load(text) for name, text in FILES.items()}
PATHS = {name: _paths(data) for name, data in PARSED.items()}


@st.composite
def value_mutants(draw: st.DrawFn) -> tuple[str, str]:
    name = draw(st.sampled_from(sorted(FILES)))
    data = yaml.safe_load(FILES[name])
    for _ in range(draw(st.integers(1, 2))):
        path = draw(st.sampled_from(PATHS[name]))
        parent = data
        try:
            for key in path[:-1]:
                parent = parent[key]
            parent[path[-1]] = draw(yaml_values)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier replacement removed this path
    return name, yaml.safe_dump(data, allow_unicode=True, sort_keys=False)


@budget(200)
@given(value_mutants())
def test_value_mutants_of_shipped_files_load_or_name_a_line(mutant: tuple[str, str]) -> None:
    loads_or_names_a_line(*mutant)


def test_the_shipped_files_are_the_fuzzers_seeds() -> None:
    assert {"station.yaml", "axis.yaml", "robot.yaml"} <= set(FILES)
    for name, text in FILES.items():
        assert loads_or_names_a_line(name, text) is not None


@pytest.mark.parametrize("bound", [".nan", ".inf", "-.inf"])
def test_bug_a_non_finite_range_bound_was_accepted(bound: str) -> None:
    """``min: .nan`` loaded, and since every comparison with NaN is false the parameter then
    accepted any value; an infinite bound published an infinite EURange. Bounds must be finite."""
    text = FILES["station.yaml"].replace("min: 0.0, max: 100.0", f"min: {bound}, max: 100.0")
    assert text != FILES["station.yaml"]
    with pytest.raises(SpecError, match="finite") as info:
        load_device("station.yaml", text=text)
    assert info.value.line == next(i for i, s in enumerate(text.splitlines(), 1) if f"min: {bound}" in s)
