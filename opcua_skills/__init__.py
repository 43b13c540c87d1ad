"""opcua-skills: skill-based production modules over OPC UA, composed by behavior trees.

The public asyncio API, re-exported here (``from opcua_skills import Module, Sequence, ...``):

- device files: :func:`load_device`, :func:`load_cell`, :class:`DeviceSpec`, :class:`SpecError`;
- the device side: :class:`DeviceServer`, :class:`ServerHost`, the driver contract
  (:class:`Driver`, :class:`SkillContext`, :class:`SkillFailure`, :class:`MethodRefused`);
- the orchestrator: :class:`Module` (with :class:`RemoteSkill`, :class:`RemoteCondition`,
  :class:`CompositeSkill`), :class:`SecurityConfig`;
- the behavior-tree engine: the node classes, :func:`skill_bt`, :class:`Blackboard`, ports,
  :class:`Runner`, :class:`Status`;
- the harmonized state machine: :class:`State`, :class:`Command`.

Names are imported on first use, so ``import opcua_skills`` stays cheap (the CLI's ``--help``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .version import __version__

_EXPORTS: dict[str, str] = {
    **dict.fromkeys(["DeviceSpec", "SpecError", "load_cell", "load_device"], ".model"),
    **dict.fromkeys(["DeviceServer", "ServerHost"], ".server"),
    **dict.fromkeys(["Driver", "MethodRefused", "SkillContext", "SkillFailure"], ".drivers"),
    **dict.fromkeys(["CompositeSkill", "Module", "RemoteCondition", "RemoteSkill"], ".client"),
    "SecurityConfig": ".security.config",
    **dict.fromkeys(["Action", "AsyncAction", "Blackboard", "Condition", "Fallback", "InputPort", "Node",
                     "OutputPort", "Parallel", "ReactiveFallback", "ReactiveSequence", "Runner", "Sequence",
                     "SequenceWithMemory", "Status", "SubTree", "skill_bt"], ".bt"),
    **dict.fromkeys(["Command", "State"], ".statemachine"),
}

__all__ = [
    "__version__",
    "Action",
    "AsyncAction",
    "Blackboard",
    "Command",
    "CompositeSkill",
    "Condition",
    "DeviceServer",
    "DeviceSpec",
    "Driver",
    "Fallback",
    "InputPort",
    "MethodRefused",
    "Module",
    "Node",
    "OutputPort",
    "Parallel",
    "ReactiveFallback",
    "ReactiveSequence",
    "RemoteCondition",
    "RemoteSkill",
    "Runner",
    "SecurityConfig",
    "Sequence",
    "SequenceWithMemory",
    "ServerHost",
    "SkillContext",
    "SkillFailure",
    "SpecError",
    "State",
    "Status",
    "SubTree",
    "load_cell",
    "load_device",
    "skill_bt",
]

if TYPE_CHECKING:
    from .bt import (
        Action,
        AsyncAction,
        Blackboard,
        Condition,
        Fallback,
        InputPort,
        Node,
        OutputPort,
        Parallel,
        ReactiveFallback,
        ReactiveSequence,
        Runner,
        Sequence,
        SequenceWithMemory,
        Status,
        SubTree,
        skill_bt,
    )
    from .client import CompositeSkill, Module, RemoteCondition, RemoteSkill
    from .drivers import Driver, MethodRefused, SkillContext, SkillFailure
    from .model import DeviceSpec, SpecError, load_cell, load_device
    from .security.config import SecurityConfig
    from .server import DeviceServer, ServerHost
    from .statemachine import Command, State


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'opcua_skills' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value
