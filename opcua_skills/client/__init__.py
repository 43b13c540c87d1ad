"""The orchestrator side (asyncua client): connections, discovery, remote skills, composite skills.

The entry point is :class:`Module`; see its docstring for an example.
"""

from .browse import (
    CapabilityHandle,
    ConditionHandle,
    DeviceHandle,
    DeviceNodes,
    MethodHandle,
    SkillHandle,
    ValueInfo,
    browse_devices,
)
from .composite import CompositeSkill
from .connection import Connection, ConnectionLost, LinkState
from .module import Module
from .monitor import Change, Monitor, SkillLive
from .remote import RemoteCondition, RemoteSkill
from .ticker import RunResult, TickLoop, TraceEntry

__all__ = [
    "CapabilityHandle",
    "Change",
    "CompositeSkill",
    "ConditionHandle",
    "Connection",
    "ConnectionLost",
    "DeviceHandle",
    "DeviceNodes",
    "LinkState",
    "MethodHandle",
    "Module",
    "Monitor",
    "RemoteCondition",
    "RemoteSkill",
    "RunResult",
    "SkillHandle",
    "SkillLive",
    "TickLoop",
    "TraceEntry",
    "ValueInfo",
    "browse_devices",
]
