"""Device specifications: pydantic models of a device file, loaded from YAML.

A bad file fails at load with ``SpecError`` naming the file, the line and the reason, so nothing
is started from it. ``DeviceSpec.json_schema()`` is what ``opcua-skills schema`` prints.
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .conditions import CompiledExpression, ConditionError, compile_expression

__all__ = [
    "CapabilitySpec",
    "CellDeviceSpec",
    "CellSpec",
    "TaskSpec",
    "load_cell",
    "ConditionSpec",
    "DeviceSpec",
    "IdentificationSpec",
    "MethodSpec",
    "OutOfRange",
    "ParameterSpec",
    "ResultSpec",
    "SkillSpec",
    "SpecError",
    "StateVarSpec",
    "TypeMismatch",
    "check_value",
    "load_device",
    "load_yaml",
]

TypeName = Literal[
    "Boolean", "SByte", "Byte", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
    "Float", "Double", "String",
]  # fmt: skip
Identifier = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=64)]

INTEGER_RANGES: dict[str, tuple[int, int]] = {
    "SByte": (-(2**7), 2**7 - 1),
    "Byte": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "Int32": (-(2**31), 2**31 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
}
NUMERIC_TYPES = frozenset([*INTEGER_RANGES, "Float", "Double"])


class TypeMismatch(ValueError):
    """A value of the wrong type (BadTypeMismatch on the wire)."""


class OutOfRange(ValueError):
    """A value outside its range (BadOutOfRange on the wire)."""


class SpecError(ValueError):
    """A device file that cannot be used: ``file``, ``line`` (1-based, 0 if unknown), ``reason``."""

    def __init__(self, reason: str, file: str = "<string>", line: int = 0) -> None:
        self.reason = reason
        self.file = file
        self.line = line
        super().__init__(f"{file}:{line}: {reason}" if line else f"{file}: {reason}")


def check_value(type_name: str, length: int | None, value: Any, what: str) -> Any:
    """Return ``value`` coerced to the type (int -> float for Float/Double).

    Raises TypeMismatch for a wrong type and OutOfRange for a value the type cannot hold.
    """
    if length is not None:
        if not isinstance(value, list | tuple):
            raise TypeMismatch(f"{what} must be a list of {length} {type_name} values")
        if len(value) != length:
            raise TypeMismatch(f"{what} must have {length} values, not {len(value)}")
        return [check_value(type_name, None, v, what) for v in value]
    if type_name == "Boolean":
        if not isinstance(value, bool):
            raise TypeMismatch(f"{what} must be a Boolean, not {value!r}")
        return value
    if type_name == "String":
        if not isinstance(value, str):
            raise TypeMismatch(f"{what} must be a String, not {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeMismatch(f"{what} must be a number ({type_name}), not {value!r}")
    if type_name in INTEGER_RANGES:
        if isinstance(value, float):
            if not value.is_integer():
                raise TypeMismatch(f"{what} must be an integer ({type_name}), not {value!r}")
            value = int(value)
        lo, hi = INTEGER_RANGES[type_name]
        if not lo <= value <= hi:
            raise OutOfRange(f"{what} {value} does not fit {type_name}")
        return value
    value = float(value)
    if math.isnan(value) or math.isinf(value):
        raise OutOfRange(f"{what} must be a finite number, not {value}")
    return value


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=False)


class ValueSpec(_Strict):
    """A typed value: ``length`` makes it a fixed-length array."""

    type: TypeName
    unit: str | None = None
    description: str = ""
    length: Annotated[int, Field(ge=1, le=1024)] | None = None

    def zero(self) -> Any:
        one: Any = {"Boolean": False, "String": ""}.get(self.type, 0.0 if self.type in ("Float", "Double") else 0)
        return [one] * self.length if self.length else one


class RangedSpec(ValueSpec):
    min: float | None = None
    max: float | None = None

    @model_validator(mode="after")
    def _range(self) -> RangedSpec:
        for name in ("min", "max"):  # NaN would make every range check pass; inf is no bound
            bound = getattr(self, name)
            if bound is not None and not math.isfinite(bound):
                raise ValueError(f"{name} must be a finite number, not {bound}")
        if (self.min is not None or self.max is not None) and self.type not in NUMERIC_TYPES:
            raise ValueError(f"min/max apply to numbers, not to {self.type}")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min} is greater than max {self.max}")
        return self

    def fallback(self) -> Any:
        """The value when the file gives none: the type's zero, moved to the nearest bound of the range."""
        zero = self.zero()
        if self.type not in NUMERIC_TYPES or self.length:
            return zero
        if self.min is not None and zero < self.min:
            return check_value(self.type, None, self.min, "min")
        if self.max is not None and zero > self.max:
            return check_value(self.type, None, self.max, "max")
        return zero

    def check(self, value: Any, what: str = "value") -> Any:
        """Coerce and range-check ``value``; raises TypeMismatch or OutOfRange."""
        value = check_value(self.type, self.length, value, what)
        for v in value if self.length else [value]:
            if self.min is not None and v < self.min or self.max is not None and v > self.max:
                raise OutOfRange(f"{what} {v} is outside [{self.min}, {self.max}]")
        return value


class StateVarSpec(RangedSpec):
    """A device state variable; ``writable`` lets clients write it (e.g. an operator's entry)."""

    initial: Any = None
    writable: bool = False

    @model_validator(mode="after")
    def _initial(self) -> StateVarSpec:
        self.initial = self.fallback() if self.initial is None else self.check(self.initial, "initial")
        return self


class ParameterSpec(RangedSpec):
    """A skill parameter: a writable ParameterSet variable, latched at Start."""

    default: Any = None
    required: bool = False
    unset: float | int | None = None
    """A number outside the range that means "not set" (e.g. -1 for a target); only the default may be it.

    Published as the parameter's ``Unset`` property; ``contract.is_unset`` is the test."""

    @model_validator(mode="before")
    @classmethod
    def _required(cls, data: Any) -> Any:
        if isinstance(data, Mapping) and data.get("required") and data.get("default") is not None:
            raise ValueError("a required parameter has no default")
        return data

    @model_validator(mode="after")
    def _default(self) -> ParameterSpec:
        if self.unset is not None:
            if self.type not in NUMERIC_TYPES or self.length:
                raise ValueError(f"unset applies to single numbers, not to {self.type}" + (" arrays" if self.length else ""))
            self.unset = check_value(self.type, None, self.unset, "unset")
        if self.default is None:
            self.default = self.fallback()
        elif self.unset is not None and self.default == self.unset:
            self.default = check_value(self.type, self.length, self.default, "default")
        else:
            self.default = self.check(self.default, "default")
        return self


class ResultSpec(ValueSpec):
    """A skill result, written to FinalResultData before the skill completes."""


class ConditionSpec(_Strict):
    """A named boolean expression over the device's state and its skills' parameters."""

    expr: str
    predicate: str | None = Field(default=None, pattern=r"^[A-Za-z_][A-Za-z0-9_.]*$")
    description: str = ""


class AlarmSpec(_Strict):
    """An OPC UA alarm of the device (Part 9): active while ``when`` holds over its state."""

    when: str = Field(description="a boolean expression over the device's state, like a condition's expr")
    type: Literal["OffNormalAlarm", "TripAlarm", "Alarm"] = Field(
        default="OffNormalAlarm", description="OffNormalAlarmType, TripAlarmType or AlarmConditionType")
    severity: int = Field(default=500, ge=1, le=1000, description="Part 9 severity, 1 (low) to 1000 (urgent)")
    message: str = Field(min_length=1, description="the alarm's Message while it is active")
    description: str = ""


class CapabilitySpec(_Strict):
    realized_by: list[Identifier]
    description: str = ""


class SkillSpec(_Strict):
    """A skill: parameters, results, condition names, and the driver function behind it."""

    description: str = ""
    parameters: dict[Identifier, ParameterSpec] = {}
    results: dict[Identifier, ResultSpec] = {}
    pre: list[Identifier] = []
    inv: list[Identifier] = []
    post: list[Identifier] = []
    function: Identifier | None = None
    priority: int = 0
    cost: float = Field(default=1.0, ge=0)


class MethodSpec(_Strict):
    """A device method outside the skills (e.g. an operator's Confirm): typed inputs, a driver function."""

    description: str = ""
    inputs: dict[Identifier, RangedSpec] = {}
    function: Identifier | None = None


class PictureSpec(_Strict):
    """Which published state variables drive the device's simulation model in the dashboard's
    picture (the names on the left are the parts the driver's model offers, ``model_joints`` and
    ``model_bodies``; a driver without a model takes no ``picture:``)."""

    joints: dict[Identifier, Identifier] = Field(default_factory=dict, description="a joint group of the "
                                                 "model -> a numeric state variable, one value per joint")
    poses: dict[Identifier, Identifier | list[Identifier]] = Field(
        default_factory=dict, description="a movable body of the model -> its position: three numeric state "
        "variables [x, y, z] or one of length 3 (m, in the device's own frame)")

    @field_validator("poses")
    @classmethod
    def _three(cls, poses: dict[str, str | list[str]]) -> dict[str, str | list[str]]:
        for body, names in poses.items():
            if isinstance(names, list) and len(names) != 3:
                raise ValueError(f"{body}: give three variables [x, y, z] or one of length 3, not {len(names)}")
        return poses

    def variables(self) -> list[str]:
        """Every state variable named, in order."""
        out = list(self.joints.values())
        for names in self.poses.values():
            out += [names] if isinstance(names, str) else names
        return out


class IdentificationSpec(_Strict):
    manufacturer: str = "opcua-skills"
    model: str = ""
    serial_number: str = ""
    software_revision: str = ""
    product_instance_uri: str = Field(default="", description="a globally unique URI of this very machine "
                                      "(Machinery's ProductInstanceUri); default urn:<manufacturer>:<model>:<serial>")


class DeviceSpec(_Strict):
    """One device: its state, conditions, capabilities and skills, and its driver."""

    device: Identifier
    driver: Identifier = "testdouble"
    description: str = ""
    secure: bool = Field(default=False, description="serve only signed and encrypted endpoints, with users and "
                         "roles (see the README, Secure mode); the CLI's --secure sets it too")
    identification: IdentificationSpec = IdentificationSpec()
    sim: dict[str, Any] = {}
    options: dict[str, Any] = {}
    state: dict[Identifier, StateVarSpec] = {}
    conditions: dict[Identifier, ConditionSpec] = {}
    capabilities: dict[Identifier, CapabilitySpec] = {}
    skills: dict[Identifier, SkillSpec] = {}
    methods: dict[Identifier, MethodSpec] = {}
    alarms: dict[Identifier, AlarmSpec] = {}
    picture: PictureSpec = PictureSpec()

    def name_map(self) -> dict[str, str]:
        """Names a condition may read, mapped to canonical keys.

        State variables are themselves; parameters are ``Skill.Param`` and, when the name is
        unique across skills and not a state variable, also plain ``Param``.
        """
        names = {n: n for n in self.state}
        plain: dict[str, list[str]] = {}
        for skill_name, skill in self.skills.items():
            for p in skill.parameters:
                names[f"{skill_name}.{p}"] = f"{skill_name}.{p}"
                plain.setdefault(p, []).append(f"{skill_name}.{p}")
        for p, keys in plain.items():
            if p not in names and len(keys) == 1:
                names[p] = keys[0]
        return names

    def compiled_conditions(self) -> dict[str, CompiledExpression]:
        names = self.name_map()
        return {n: compile_expression(c.expr, names) for n, c in self.conditions.items()}

    def compiled_alarms(self) -> dict[str, CompiledExpression]:
        names = self.name_map()
        return {n: compile_expression(a.when, names) for n, a in self.alarms.items()}

    def predicate(self, condition: str) -> str:
        """The condition's predicate; by default ``<device>.<snake_case name>``."""
        given = self.conditions[condition].predicate
        return given or f"{self.device.lower()}.{snake_case(condition)}"

    @classmethod
    def json_schema(cls) -> dict[str, Any]:
        schema = cls.model_json_schema()
        schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
        schema["title"] = "opcua-skills device file"
        return schema


class CellDeviceSpec(_Strict):
    """One device of a cell: its file (relative to the cell file) and where it is served."""

    file: str
    host: str = "127.0.0.1"
    port: Annotated[int, Field(ge=0, le=65535)] = 0
    place: tuple[float, float, float] = Field(default=(0.0, 0.0, 0.0), description="where the origin of the "
                                              "device's simulation stands in the cell (m; the dashboard's picture)")
    yaw_deg: float = Field(default=0.0, description="the device's turn about the vertical at ``place``")

    @field_validator("place", "yaw_deg")
    @classmethod
    def _finite(cls, value: Any) -> Any:
        if not all(math.isfinite(v) for v in (value if isinstance(value, tuple) else (value,))):
            raise ValueError("must be finite numbers")
        return value


class TaskSpec(_Strict):
    """The cell's task: goal predicates in priority order (planned), or a BT.CPP XML tree file."""

    description: str = ""
    goals: list[Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_.]*$")]] = []
    tree: str | None = None
    parameters: dict[str, dict[Identifier, Any]] = {}
    """Fixed skill parameters by skill key, e.g. ``Robot.MoveTo: {X: 0.5, Y: 0.0, Z: 0.6}``."""
    dataflow: dict[str, str] = {}
    """A result feeding a parameter: ``HMI.GetAxisPosition.Position: Axis.MoveAbsolute.Target``."""


class CellSpec(_Strict):
    """A cell (or module): devices working together on one task."""

    cell: Identifier
    description: str = ""
    secure: bool = Field(default=False, description="every device and the orchestrator in secure mode")
    devices: list[CellDeviceSpec]
    task: TaskSpec = TaskSpec()


def snake_case(name: str) -> str:
    return re.sub(r"(?<=[a-z0-9])([A-Z])", r"_\1", name).lower()


# -- YAML with line numbers ---------------------------------------------------------------

Path_ = tuple[str | int, ...]


class _LineLoader(yaml.SafeLoader):
    """The SafeLoader that composes the node tree ``load_yaml`` walks (which records every key's
    line and refuses duplicate keys)."""


def load_yaml(text: str, file: str = "<string>") -> tuple[Any, dict[Path_, int]]:
    """Parse YAML; return the data and a map from key paths to 1-based line numbers."""
    try:
        root = yaml.compose(text, Loader=_LineLoader)
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, file) from None
    lines: dict[Path_, int] = {}

    def build(node: yaml.Node | None, path: Path_) -> Any:
        if node is None:
            return None
        lines.setdefault(path, node.start_mark.line + 1)
        if isinstance(node, yaml.MappingNode):
            out: dict[Any, Any] = {}
            for key_node, value_node in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    raise SpecError("mapping keys must be plain values", file, key_node.start_mark.line + 1)
                key = _scalar(key_node)
                if not isinstance(key, str | int):
                    raise SpecError("mapping keys must be plain values", file, key_node.start_mark.line + 1)
                if key in out:
                    raise SpecError(f"duplicate name {key!r}", file, key_node.start_mark.line + 1)
                lines[(*path, key)] = key_node.start_mark.line + 1
                out[key] = build(value_node, (*path, key))
            return out
        if isinstance(node, yaml.SequenceNode):
            return [build(item, (*path, i)) for i, item in enumerate(node.value)]
        return _scalar(node)

    try:
        return build(root, ()), lines
    except yaml.YAMLError as exc:  # while constructing values: a bad tag, a malformed timestamp
        raise _yaml_error(exc, file) from None


def _yaml_error(exc: yaml.YAMLError, file: str) -> SpecError:
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    return SpecError(f"invalid YAML: {problem}", file, mark.line + 1 if mark else 0)


def _scalar(node: yaml.Node) -> Any:
    loader = _LineLoader("")
    return loader.construct_object(node, deep=True)


def _line_for(lines: Mapping[Path_, int], loc: Path_) -> int:
    for n in range(len(loc), -1, -1):
        if loc[:n] in lines:
            return lines[loc[:n]]
    return 0


def _pydantic_reason(err: Mapping[str, Any]) -> str:
    loc = ".".join(str(p) for p in err["loc"])
    msg = str(err["msg"]).removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        return f"unknown key {err['loc'][-1]!r}" + (f" in {'.'.join(map(str, err['loc'][:-1]))}" if len(err["loc"]) > 1 else "")
    return f"{loc}: {msg}" if loc else msg


def device_from_data(data: Any, lines: Mapping[Path_, int], file: str) -> DeviceSpec:
    """Validate parsed data into a DeviceSpec and check its cross-references."""
    if not isinstance(data, dict):
        raise SpecError("a device file must be a mapping with a 'device' key", file, 1)
    try:
        spec = DeviceSpec.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = tuple(p for p in first["loc"] if not (isinstance(p, str) and p.startswith("function-")))
        raise SpecError(_pydantic_reason({**first, "loc": loc}), file, _line_for(lines, loc)) from None
    names = spec.name_map()
    for cname, cond in spec.conditions.items():
        try:
            compile_expression(cond.expr, names)
        except ConditionError as exc:
            raise SpecError(f"condition {cname}: {exc}", file, _line_for(lines, ("conditions", cname, "expr"))) from None
    for aname, alarm in spec.alarms.items():
        try:
            compile_expression(alarm.when, names)
        except ConditionError as exc:
            raise SpecError(f"alarm {aname}: {exc}", file, _line_for(lines, ("alarms", aname, "when"))) from None
    for sname, skill in spec.skills.items():
        for kind in ("pre", "inv", "post"):
            for i, cname in enumerate(getattr(skill, kind)):
                if cname not in spec.conditions:
                    raise SpecError(f"skill {sname}: {kind} names undefined condition {cname!r}", file,
                                    _line_for(lines, ("skills", sname, kind, i)))
    for capname, cap in spec.capabilities.items():
        for i, sname in enumerate(cap.realized_by):
            if sname not in spec.skills:
                raise SpecError(f"capability {capname}: realized_by names undefined skill {sname!r}", file,
                                _line_for(lines, ("capabilities", capname, "realized_by", i)))
    _check_sim(spec, lines, file)
    _check_picture(spec, lines, file)
    return spec


def _check_picture(spec: DeviceSpec, lines: Mapping[Path_, int], file: str) -> None:
    """The ``picture:`` block: its variables are numeric state variables (an array where one
    variable gives a whole position), its parts are the ones the driver's model offers."""
    picture = spec.picture
    if not picture.joints and not picture.poses:
        return
    for kind, part, names in ([("joints", j, [v]) for j, v in picture.joints.items()]
                              + [("poses", b, [v] if isinstance(v, str) else v) for b, v in picture.poses.items()]):
        for name in names:
            var = spec.state.get(name)
            where = _line_for(lines, ("picture", kind, part))
            if var is None:
                raise SpecError(f"picture: {kind}.{part} names undefined state variable {name!r}", file, where)
            if var.type not in NUMERIC_TYPES:
                raise SpecError(f"picture: {kind}.{part}: {name} is {var.type}, not a number", file, where)
            if kind == "poses" and len(names) == 1 and var.length != 3:
                raise SpecError(f"picture: poses.{part}: {name} must have length 3 (x, y, z)", file, where)
            if kind == "poses" and len(names) == 3 and var.length is not None:
                raise SpecError(f"picture: poses.{part}: {name} is an array, not one coordinate", file, where)
    try:
        driver = import_driver(spec.driver)
    except ValueError:
        return  # an unknown driver is refused when the device is served
    for kind, offered in (("joints", getattr(driver, "model_joints", {})), ("poses", getattr(driver, "model_bodies", {}))):
        for part in getattr(picture, kind):
            if part not in offered:
                has = ", ".join(offered) or "none"
                what = "joint group" if kind == "joints" else "body"
                raise SpecError(f"picture: driver {spec.driver}'s model has no {what} {part!r} (it has: {has})",
                                file, _line_for(lines, ("picture", kind, part)))


def _check_sim(spec: DeviceSpec, lines: Mapping[Path_, int], file: str) -> None:
    """The ``sim:`` block against its driver's ``sim_spec``: unknown keys and wrong types fail here."""
    try:
        driver = import_driver(spec.driver)
    except ValueError:
        return  # an unknown driver is refused when the device is served
    sim_spec: type[BaseModel] | None = getattr(driver, "sim_spec", None)
    if sim_spec is None:
        if spec.sim:
            raise SpecError(f"driver {spec.driver} takes no sim: options", file, _line_for(lines, ("sim",)))
        return
    try:
        sim_spec.model_validate(spec.sim)
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ("sim", *first["loc"])
        raise SpecError(_pydantic_reason({**first, "loc": loc}), file, _line_for(lines, loc)) from None


def import_driver(name: str) -> Any:
    """The object a device file's ``driver:`` names, imported: ``linear_axis`` ->
    ``opcua_skills.drivers.linear_axis.DRIVER``, ``pkg.mod:Class`` for your own. ValueError if
    the module is missing (serving a device also checks that it is a Driver class)."""
    module_name, _, attr = name.partition(":")
    if "." not in module_name:
        module_name = f"opcua_skills.drivers.{module_name}"
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise ValueError(f"unknown driver {name!r} ({exc})") from None
    return getattr(module, attr or "DRIVER", None)


def load_cell(source: str | Path) -> tuple[CellSpec, list[DeviceSpec]]:
    """Load a cell file and the device files it names (relative to it); SpecError on any fault."""
    file = str(source)
    try:
        text = Path(source).read_text(encoding="utf-8")
    except OSError as exc:
        raise SpecError(f"cannot read: {exc.strerror}", file) from None
    data, lines = load_yaml(text, file)
    if not isinstance(data, dict):
        raise SpecError("a cell file must be a mapping with a 'cell' key", file, 1)
    try:
        cell = CellSpec.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        raise SpecError(_pydantic_reason(first), file, _line_for(lines, tuple(first["loc"]))) from None
    base = Path(source).resolve().parent
    devices = [load_device(base / d.file) for d in cell.devices]
    names = [d.device for d in devices]
    for i, name in enumerate(names):
        if name in names[:i]:
            raise SpecError(f"device {name!r} appears twice", file, _line_for(lines, ("devices", i)))
    return cell, devices


def load_device(source: str | Path, *, text: str | None = None) -> DeviceSpec:
    """Load a device file; raises SpecError (file, line, reason) for anything wrong in it."""
    file = str(source)
    if text is None:
        try:
            text = Path(source).read_text(encoding="utf-8")
        except OSError as exc:
            raise SpecError(f"cannot read: {exc.strerror}", file) from None
    data, lines = load_yaml(text, file)
    return device_from_data(data, lines, file)
