"""Typed values on the wire: our type names to OPC UA variant types, and argument checks.

``check_variant`` is the one place where a value from a client (a method argument or a write)
is accepted or refused, with the status code DESIGN section 4 names for each refusal.
"""

from __future__ import annotations

import math
from typing import Any

from asyncua import ua

from ..model import OutOfRange, RangedSpec, TypeMismatch, ValueSpec, check_value

__all__ = ["BAD_CONDITION_NOT_SATISFIED", "Refusal", "VARIANT_TYPES", "check_variant", "data_type_id", "variant"]

VARIANT_TYPES: dict[str, ua.VariantType] = {
    "Boolean": ua.VariantType.Boolean,
    "SByte": ua.VariantType.SByte,
    "Byte": ua.VariantType.Byte,
    "Int16": ua.VariantType.Int16,
    "UInt16": ua.VariantType.UInt16,
    "Int32": ua.VariantType.Int32,
    "UInt32": ua.VariantType.UInt32,
    "Int64": ua.VariantType.Int64,
    "UInt64": ua.VariantType.UInt64,
    "Float": ua.VariantType.Float,
    "Double": ua.VariantType.Double,
    "String": ua.VariantType.String,
}
_INTEGER_VARIANTS = frozenset(
    VARIANT_TYPES[n] for n in ("SByte", "Byte", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
)
MAX_STRING = 4096

#: A Start whose precondition is false. DESIGN section 4 names "BadConditionNotSatisfied", which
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
