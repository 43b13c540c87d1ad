"""Specs to OPC UA and back: the one asyncua codec of the contract (``contract.py``).

The server publishes with it, the client's browse decodes with it:

- a spec's type as a Variant type and DataType (:func:`variant`, :func:`data_type_id`,
  :func:`type_name` back), a value as a Variant of that type;
- a unit as EngineeringUnits (:func:`eu_information`, :func:`unit_of` back), a range as EURange
  (:func:`eu_range`, :func:`range_of` back), parameters as Start's InputArguments
  (:func:`argument`);
- :class:`SkillNodes`, :class:`DeviceNodes`: where a skill's and a device's nodes are (the
  server builds them, the client finds them by browse names);
- ``check_variant``: the one place where a value from a client (a method argument or a write) is
  accepted or refused, with the status code docs/wire-contract.md names for each refusal.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from asyncua import ua

from .contract import CONDITION_FOLDERS, INTEGER_TYPES, SKILL_METHODS, TYPE_NAMES
from .model import OutOfRange, RangedSpec, TypeMismatch, ValueSpec, check_value

__all__ = [
    "BAD_CONDITION_NOT_SATISFIED",
    "MAX_STRING",
    "DeviceNodes",
    "Refusal",
    "SkillNodes",
    "VARIANT_TYPES",
    "argument",
    "check_variant",
    "data_type_id",
    "eu_information",
    "eu_range",
    "range_of",
    "type_name",
    "unit_of",
    "variant",
]

VARIANT_TYPES: dict[str, ua.VariantType] = {name: ua.VariantType[name] for name in TYPE_NAMES}
_INTEGER_VARIANTS = frozenset(VARIANT_TYPES[n] for n in INTEGER_TYPES)
_TYPE_OF_DATA_TYPE = {vt.value: name for name, vt in VARIANT_TYPES.items()}
MAX_STRING = 4096

#: A Start whose precondition is false. docs/wire-contract.md names "BadConditionNotSatisfied", which
#: no OPC UA stack defines (asyncua and node-opcua would show an unknown code); we answer with
#: the standard BadRequestNotAllowed and name the condition in the skill's LastRefusal variable.
BAD_CONDITION_NOT_SATISFIED = ua.StatusCodes.BadRequestNotAllowed


class Refusal(Exception):
    """A value refused with an OPC UA status code and a reason in words."""

    def __init__(self, status: int, reason: str) -> None:
        self.status = status
        self.reason = reason
        super().__init__(reason)

    @property
    def status_code(self) -> ua.StatusCode:
        return ua.StatusCode(self.status)


def data_type_id(spec: ValueSpec) -> ua.NodeId:
    return ua.NodeId(VARIANT_TYPES[spec.type].value)


def type_name(data_type: Any) -> str | None:
    """The type name of a DataType NodeId; None for a type outside ``contract.TYPE_NAMES``."""
    if isinstance(data_type, ua.NodeId) and data_type.NamespaceIndex == 0 and isinstance(data_type.Identifier, int):
        return _TYPE_OF_DATA_TYPE.get(data_type.Identifier)
    return None


UNECE_UNITS = {  # UNECE Recommendation 20 common codes, as EUInformation.UnitId
    "m": (5057364, "metre"), "mm": (5066068, "millimetre"), "m/s": (5067859, "metre per second"),
    "mm/s": (4405825, "millimetre per second"), "s": (5457219, "second"), "rad": (4538704, "radian"),
    "deg": (17476, "degree"), "N": (5141838, "newton"), "rad/s": (12616, "radian per second"),
}  # fmt: skip
UNITS_URI = "http://www.opcfoundation.org/UA/units/un/cefact"


def eu_information(unit: str) -> ua.Variant:
    """A unit as the EngineeringUnits property's value."""
    code, description = UNECE_UNITS.get(unit, (-1, unit))
    info = ua.EUInformation(NamespaceUri=UNITS_URI, UnitId=code, DisplayName=ua.LocalizedText(unit),
                            Description=ua.LocalizedText(description))
    return ua.Variant(info, ua.VariantType.ExtensionObject)


def unit_of(value: Any) -> str | None:
    """The unit an EngineeringUnits value names (None when it is no EUInformation)."""
    if isinstance(value, ua.EUInformation) and value.DisplayName is not None:
        return value.DisplayName.Text or None
    return None


def eu_range(spec: RangedSpec) -> ua.Variant | None:
    """The spec's range as the EURange property's value; None for a spec without bounds."""
    if spec.min is None and spec.max is None:
        return None
    lo = spec.min if spec.min is not None else -math.inf
    hi = spec.max if spec.max is not None else math.inf
    return ua.Variant(ua.Range(Low=lo, High=hi), ua.VariantType.ExtensionObject)


def range_of(value: Any) -> tuple[float | None, float | None]:
    """(min, max) of an EURange value; an infinite or missing bound is None."""
    if not isinstance(value, ua.Range):
        return None, None
    return (value.Low if math.isfinite(value.Low) else None, value.High if math.isfinite(value.High) else None)


def argument(name: str, spec: ValueSpec) -> ua.Argument:
    """One input argument of a method (Start's parameters, a device method's inputs)."""
    arg = ua.Argument()
    arg.Name = name
    arg.DataType = data_type_id(spec)
    arg.ValueRank = 1 if spec.length is not None else -1
    arg.ArrayDimensions = [spec.length] if spec.length is not None else []
    text = spec.description or name
    if spec.unit:
        text += f" [{spec.unit}]"
    if isinstance(spec, RangedSpec) and (spec.min is not None or spec.max is not None):
        text += f" range {spec.min}..{spec.max}"
    arg.Description = ua.LocalizedText(text)
    return arg


def variant(spec: ValueSpec, value: Any) -> ua.Variant:
    """A Variant of the spec's type (an array for specs with ``length``)."""
    return ua.Variant(value, VARIANT_TYPES[spec.type], is_array=spec.length is not None)


def check_variant(spec: ValueSpec, value: ua.Variant, what: str) -> Any:
    """Return the Python value of ``value`` if the spec accepts it; raise Refusal otherwise.

    Integers are accepted for Float/Double (widened); everything else must be of the exact type.
    """
    expected = VARIANT_TYPES[spec.type]
    vt = value.VariantType
    raw = value.Value
    if spec.length is not None:
        if not isinstance(raw, list):
            raise Refusal(ua.StatusCodes.BadTypeMismatch, f"{what} must be an array of {spec.length} {spec.type}")
        if value.Dimensions not in (None, [len(raw)]) and len(value.Dimensions or []) > 1:
            raise Refusal(ua.StatusCodes.BadTypeMismatch, f"{what} must be one-dimensional")
        if len(raw) != spec.length:
            raise Refusal(ua.StatusCodes.BadInvalidArgument, f"{what} must have {spec.length} values, not {len(raw)}")
    elif isinstance(raw, list):
        raise Refusal(ua.StatusCodes.BadTypeMismatch, f"{what} must be a single {spec.type}, not an array")
    if vt != expected and not (spec.type in ("Float", "Double") and vt in _INTEGER_VARIANTS):
        raise Refusal(ua.StatusCodes.BadTypeMismatch, f"{what} must be {spec.type}, not {vt.name}")
    items = raw if spec.length is not None else [raw]
    for item in items:
        if isinstance(item, str) and len(item) > MAX_STRING:
            raise Refusal(ua.StatusCodes.BadOutOfRange, f"{what} is longer than {MAX_STRING} characters")
        if isinstance(item, float) and (math.isnan(item) or math.isinf(item)):
            raise Refusal(ua.StatusCodes.BadOutOfRange, f"{what} must be a finite number, not {item}")
    try:
        if isinstance(spec, RangedSpec):
            return spec.check(raw, what)

        return check_value(spec.type, spec.length, raw, what)
    except OutOfRange as exc:
        raise Refusal(ua.StatusCodes.BadOutOfRange, str(exc)) from None
    except TypeMismatch as exc:
        raise Refusal(ua.StatusCodes.BadTypeMismatch, str(exc)) from None


@dataclass
class SkillNodes:
    """NodeIds of one skill instance: built from its string NodeId root by the server, found by browse names by the client."""

    root: ua.NodeId
    current_state: ua.NodeId
    current_state_id: ua.NodeId
    current_state_number: ua.NodeId
    last_transition: ua.NodeId
    last_transition_id: ua.NodeId
    last_transition_number: ua.NodeId
    last_transition_time: ua.NodeId
    exec_state: ua.NodeId
    exec_state_id: ua.NodeId
    exec_state_number: ua.NodeId
    state_cur: ua.NodeId
    command_en: ua.NodeId
    command_op: ua.NodeId
    result: ua.NodeId
    failure_reason: ua.NodeId
    last_refusal: ua.NodeId
    methods: dict[str, ua.NodeId] = field(default_factory=dict)
    parameters: dict[str, ua.NodeId] = field(default_factory=dict)
    results: dict[str, ua.NodeId] = field(default_factory=dict)
    #: condition kind (``pre``, ``inv``, ``post``) -> condition name -> its mirror under the skill
    conditions: dict[str, dict[str, ua.NodeId]] = field(default_factory=dict)

    @classmethod
    def under(cls, root: ua.NodeId) -> SkillNodes:
        s, ns = str(root.Identifier), root.NamespaceIndex

        def n(path: str) -> ua.NodeId:
            return ua.NodeId(f"{s}.{path}", ns)

        return cls(
            root=root,
            current_state=n("CurrentState"), current_state_id=n("CurrentState.Id"),
            current_state_number=n("CurrentState.Number"),
            last_transition=n("LastTransition"), last_transition_id=n("LastTransition.Id"),
            last_transition_number=n("LastTransition.Number"),
            last_transition_time=n("LastTransition.TransitionTime"),
            exec_state=n("ExecutionState.CurrentState"), exec_state_id=n("ExecutionState.CurrentState.Id"),
            exec_state_number=n("ExecutionState.CurrentState.Number"),
            state_cur=n("StateCur"), command_en=n("CommandEn"), command_op=n("CommandOp"),
            result=n("Result"), failure_reason=n("FailureReason"), last_refusal=n("LastRefusal"),
            methods={m: n(m) for m in SKILL_METHODS},
            conditions={kind: {} for kind in CONDITION_FOLDERS},
        )  # fmt: skip


@dataclass
class DeviceNodes:
    """Where one device's variables, conditions, capabilities and methods are."""

    root: ua.NodeId
    last_refusal: ua.NodeId | None = None  # None: an older server without DeviceType.LastRefusal
    methods_folder: ua.NodeId | None = None
    state: dict[str, ua.NodeId] = field(default_factory=dict)
    conditions: dict[str, ua.NodeId] = field(default_factory=dict)
    capabilities: dict[str, ua.NodeId] = field(default_factory=dict)
    methods: dict[str, ua.NodeId] = field(default_factory=dict)
    skills: dict[str, SkillNodes] = field(default_factory=dict)
