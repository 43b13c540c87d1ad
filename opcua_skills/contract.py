"""The skill contract both ends of the wire import (docs/wire-contract.md): names, codes, types, keys.

Pure: no asyncua. The server builds its address space from these names, the client browses by
them; ``codec.py`` maps the types below to OPC UA Variants. What is here:

- namespaces and browse names: :data:`TYPES_URI`, :func:`device_uri`, the folders of a device and
  a skill, the skill methods (:data:`SKILL_METHODS`, the Part 10 ones in namespace 0) and the
  properties a parameter carries (:data:`UNSET_PROPERTY`, :data:`REQUIRED_PROPERTY`);
- the state and command wire codes are :class:`~opcua_skills.statemachine.State` and
  :class:`~opcua_skills.statemachine.Command` (MTP codes); :data:`FINAL_STATES` are the states a
  run ends in;
- the type table: :data:`TYPE_NAMES`, :func:`python_type`;
- "not set": a value is not set when it is ``None`` (a port, a blackboard entry, a Null Variant
  on the wire) or equals its parameter's declared ``unset`` value (:func:`is_unset`);
- keys: :func:`skill_key` (``Device.Skill``), :func:`blackboard_key` (a dotted reference as one
  blackboard key), :func:`state_mirror` (a remote variable mirrored into a module's state) and
  :func:`condition_mirror` (a remote condition as a composite skill's goal condition).
"""

from __future__ import annotations

from typing import Any, Protocol

from .statemachine import FINAL_STATES, METHOD_COMMANDS, Command, State

__all__ = [
    "APP_URI_PREFIX",
    "CONDITION_FOLDERS",
    "Command",
    "FINAL_STATES",
    "INTEGER_TYPES",
    "PART10_METHODS",
    "REQUIRED_PROPERTY",
    "SKILL_METHODS",
    "State",
    "TYPES_URI",
    "TYPE_NAMES",
    "UNSET_PROPERTY",
    "blackboard_key",
    "condition_mirror",
    "decode_state",
    "device_uri",
    "is_unset",
    "mirrored_reference",
    "python_type",
    "skill_key",
    "state_mirror",
]

#: the types namespace (``nodesets/opcua-skills.NodeSet2.xml``)
TYPES_URI = "urn:opcua-skills:types"
#: application URIs of our servers and clients start with it
APP_URI_PREFIX = "urn:opcua-skills:"


def device_uri(device: str) -> str:
    """The instance namespace of a device: ``urn:opcua-skills:<Device>``."""
    return f"{APP_URI_PREFIX}{device}"


#: every method of a skill; the value is the command it maps to
SKILL_METHODS: tuple[str, ...] = tuple(METHOD_COMMANDS)
#: the methods SkillType overrides from ProgramStateMachineType (browse names in namespace 0)
PART10_METHODS = ("Start", "Halt", "Reset", "Suspend", "Resume")
#: condition kind (as in a device file) -> the skill folder mirroring those conditions
CONDITION_FOLDERS = {"pre": "Preconditions", "inv": "Invariants", "post": "Postconditions"}
#: a parameter's "not set" value (present only where the device file declares ``unset``)
UNSET_PROPERTY = "Unset"
#: True for a parameter that Start refuses while it has not been written
REQUIRED_PROPERTY = "Required"

INTEGER_TYPES = ("SByte", "Byte", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
#: the built-in types a device file may use, by their OPC UA names
TYPE_NAMES = ("Boolean", *INTEGER_TYPES, "Float", "Double", "String")
_PYTHON_TYPES: dict[str, type] = {"Boolean": bool, "Float": float, "Double": float, "String": str,
                                  **dict.fromkeys(INTEGER_TYPES, int)}


def python_type(type_name: str) -> type:
    """The Python type of one of :data:`TYPE_NAMES` (``object`` for any other name)."""
    return _PYTHON_TYPES.get(type_name, object)


def decode_state(code: Any) -> State | None:
    """The harmonized state of a StateCur value; None for no value or an unknown code."""
    try:
        return State(int(code))
    except (TypeError, ValueError):
        return None


class HasUnset(Protocol):
    unset: float | None


def is_unset(spec: HasUnset, value: Any) -> bool:
    """True if ``value`` means "not set" for a parameter of ``spec``."""
    return value is None or (spec.unset is not None and value == spec.unset)


def skill_key(device: str, skill: str) -> str:
    """How a skill is named across devices: ``Device.Skill``."""
    return f"{device}.{skill}"


def blackboard_key(reference: str) -> str:
    """A dotted reference (``Axis.MoveAbsolute.Target``) as one blackboard key (``Axis_MoveAbsolute_Target``)."""
    return reference.replace(".", "_")


def condition_mirror(reference: str) -> str:
    """A remote condition (``Axis.AtTarget``) as a goal condition of a composite skill (``Axis_AtTarget``)."""
    return reference.replace(".", "_")


def state_mirror(reference: str) -> str:
    """A remote variable (``Axis.Position``) as a state variable of a module (``Axis__Position``)."""
    return reference.replace(".", "__")


def mirrored_reference(state_name: str) -> str | None:
    """The remote variable a module's state variable mirrors, or None if it mirrors none."""
    return state_name.replace("__", ".") if "__" in state_name else None
