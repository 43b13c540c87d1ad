"""Device files: every bad file fails at load with the file, the line and the reason."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from opcua_skills.model import DeviceSpec, SpecError, load_device

GOOD = """\
device: Axis
driver: testdouble
state:
  Position:  {type: Double, unit: m}
  PoweredOn: {type: Boolean}
  Error:     {type: Boolean}
conditions:
  PoweredOn: {predicate: axis.powered, expr: "PoweredOn"}
  NoError:   {predicate: axis.no_error, expr: "not Error"}
  TargetSet: {predicate: axis.target_set, expr: "Target >= 0"}
  AtTarget:  {predicate: axis.at_target, expr: "abs(Position - Target) <= 0.001"}
capabilities:
  Positioning: {realized_by: [MoveAbsolute]}
skills:
  MoveAbsolute:
    parameters:
      Target:   {type: Double, unit: m, min: 0.0, max: 1.0, default: -1.0, unset: -1.0}
      Velocity: {type: Double, unit: m/s, min: 0.01, max: 0.5, default: 0.2}
    pre: [TargetSet]
    inv: [NoError, PoweredOn]
    post: [AtTarget]
    results: {ReachedPosition: {type: Double, unit: m}}
"""


def test_the_design_example_loads() -> None:
    spec = load_device("axis.yaml", text=GOOD)
    assert spec.predicate("AtTarget") == "axis.at_target"
    assert spec.name_map()["Target"] == "MoveAbsolute.Target"
    assert spec.skills["MoveAbsolute"].parameters["Target"].default == -1.0
    assert spec.compiled_conditions()["TargetSet"].names == {"MoveAbsolute.Target"}


@pytest.mark.parametrize(
    ("change", "line", "reason"),
    [
        (("min: 0.01", "mn: 0.01"), 18, "unknown key 'mn'"),
        (("Target >= 0", "Targt >= 0"), 10, "unknown name 'Targt'"),
        (("default: 0.2", "default: 0.9"), 18, "outside [0.01, 0.5]"),
        (("min: 0.0, max: 1.0", "min: 2.0, max: 1.0"), 17, "min 2.0 is greater than max 1.0"),
        (("post: [AtTarget]", "post: [AtTargt]"), 21, "undefined condition 'AtTargt'"),
        (("realized_by: [MoveAbsolute]", "realized_by: [Move]"), 13, "undefined skill 'Move'"),
        (("  Error:     {type: Boolean}", "  Error:     {type: Boolean}\n  Error: {type: Double}"), 7, "duplicate name 'Error'"),
        (("PoweredOn: {type: Boolean}", "PoweredOn: {type: Bool}"), 5, "Input should be 'Boolean'"),
        (("device: Axis", "device: 3x"), 1, "device"),
        (("unit: m/s,", "unit: [m],"), 18, "unit"),
        (("expr: \"not Error\"", "expr: \"__import__('os')\""), 9, "condition NoError"),
        (("Velocity: {type: Double", "Velocity: {type: String"), 18, "min/max apply to numbers"),
    ],
)
def test_bad_file_names_file_line_and_reason(change: tuple[str, str], line: int, reason: str) -> None:
    text = GOOD.replace(*change)
    assert text != GOOD
    with pytest.raises(SpecError) as info:
        load_device("axis.yaml", text=text)
    err = info.value
    assert (err.file, err.line) == ("axis.yaml", line), str(err)
    assert reason in err.reason
    assert str(err).startswith(f"axis.yaml:{line}: ")


def test_broken_yaml_and_missing_file() -> None:
    with pytest.raises(SpecError) as info:
        load_device("x.yaml", text=GOOD + "  bad: [\n")
    assert info.value.line > 20 and "invalid YAML" in info.value.reason
    for text in ("=", "device: !!python/name:os.system"):
        with pytest.raises(SpecError, match="invalid YAML"):  # a bad tag or value: no ConstructorError escapes
            load_device("x.yaml", text=text)
    with pytest.raises(SpecError, match="cannot read"):
        load_device(Path("/nonexistent/device.yaml"))


def test_shipped_device_files_load(devices_dir: Path) -> None:
    files = sorted(devices_dir.glob("*.yaml"))
    assert files
    for f in files:
        if f.name == "cell.yaml":
            continue
        assert load_device(f).device


def test_json_schema_describes_device_files() -> None:
    schema = DeviceSpec.json_schema()
    assert {"device", "skills", "conditions", "state"} <= set(schema["properties"])
    json.dumps(schema)


@settings(max_examples=150, deadline=None)
@given(st.text(max_size=300))
def test_arbitrary_text_is_a_spec_error_or_a_spec(text: str) -> None:
    try:
        load_device("fuzz.yaml", text=text)
    except SpecError as err:
        assert err.file == "fuzz.yaml"


@settings(max_examples=150, deadline=None)
@given(st.integers(min_value=0, max_value=len(GOOD) - 1), st.sampled_from(["", "x", ":", "[", "-", "  ", "\n", "{"]))
def test_mutated_design_example_is_a_spec_error_or_a_spec(pos: int, insert: str) -> None:
    try:
        load_device("m.yaml", text=GOOD[:pos] + insert + GOOD[pos + 1:])
    except SpecError as err:
        assert err.file == "m.yaml" and err.line >= 0


def test_a_ranged_value_without_initial_starts_inside_its_range() -> None:
    """A state variable ``min: 1`` without ``initial`` was served as 0, which the client's browse
    then refused as out of range and dropped the whole device."""
    from opcua_skills.model import ParameterSpec, StateVarSpec

    assert StateVarSpec(type="Int32", min=1, max=5).initial == 1
    assert StateVarSpec(type="Double", min=-5.0, max=-1.0).initial == -1.0
    assert StateVarSpec(type="Int32", min=-3, max=3).initial == 0
    assert ParameterSpec(type="Int32", min=2, max=4).default == 2
