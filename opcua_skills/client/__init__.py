"""The orchestrator side (asyncua client): connections, discovery, remote skills, composite skills.

The entry point is :class:`Module`; see its docstring for an example.
"""

from .browse import (
    CapabilityHandle,
    ConditionHandle,
    DeviceHandle,
    MethodHandle,
    SkillHandle,
    ValueInfo,
    browse_devices,
)
from .connection import Connection, ConnectionLost, LinkState
from .module import Module
from .remote import RemoteCondition, RemoteSkill
from .ticker import RunResult, TickLoop, TraceEntry

__all__ = [
    "CapabilityHandle",
    "ConditionHandle",
    "Connection",
    "ConnectionLost",
    "DeviceHandle",
    "LinkState",
    "MethodHandle",
    "Module",
    "RemoteCondition",
    "RemoteSkill",
    "RunResult",
    "SkillHandle",
    "TickLoop",
    "TraceEntry",
    "ValueInfo",
    "browse_devices",
]
