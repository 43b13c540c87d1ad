"""ModuleView: what the client's leaves, planner, registry, ride-through and composite skills
need of a module - the typed face of :class:`~opcua_skills.client.module.Module`.

They take a ``ModuleView`` rather than a ``Module``, so that ``module.py`` imports them and
none of them imports ``module.py`` (no import circle in the client package). ``Module``
satisfies it; a test may hand in anything else that does.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable, Coroutine
from typing import Any, Protocol

from asyncua import ua

from ..bt.core import Node
from .alarms import AlarmView
from .browse import ConditionHandle, DeviceHandle, SkillHandle
from .connection import Connection
from .monitor import Monitor
from .ticker import RunResult

__all__ = ["ModuleView"]


class ModuleView(Protocol):
    """The devices, skills and conditions of a module, their live view, and its tree runs."""

    name: str
    connection_options: dict[str, Any]
    connections: dict[str, Connection]
    devices: dict[str, DeviceHandle]
    skills: dict[str, SkillHandle]
    conditions: dict[str, ConditionHandle]
    monitor: Monitor

    @property
    def alarms(self) -> AlarmView:
        """The devices' active alarms."""
        ...

    def skill(self, name: str, node_name: str | None = None, **params: Any) -> Node:
        """A leaf that runs ``Device.Skill`` with these parameters."""
        ...

    def leaf_class(self, name: str) -> Callable[..., Node]:
        """The leaf class of ``Device.Skill`` (one port per parameter and result)."""
        ...

    def condition(self, source: str, name: str | None = None) -> Node:
        """A condition leaf: ``Device.Condition`` or an expression over remote variables."""
        ...

    def resolve(self, name: str) -> tuple[Connection, ua.NodeId]:
        """``Device.Var`` or ``Device.Skill.Name`` -> its connection and node."""
        ...

    def on_topology(self, fn: Callable[[], None]) -> Callable[[], None]:
        """Call ``fn()`` when devices appear or a connection is lost or back; returns the remover."""
        ...

    def waiting(self, grace: float) -> dict[Connection, float]:
        """The connections lost less than ``grace`` s ago, with the seconds left."""
        ...

    def gone(self) -> list[Connection]:
        """The connections lost now."""
        ...

    def device_names(self, conn: Connection) -> str:
        """The devices a connection serves, as a person reads them."""
        ...

    def running_nodes(self) -> list[Node]:
        """Every node of every tree the module runs now."""
        ...

    def spawn(self, work: Coroutine[Any, Any, None], name: str) -> asyncio.Task[None]:
        """Run ``work`` in the background, owned by the module (awaited, then cancelled, on close)."""
        ...

    def run(self, tree: Node, *, blackboard: Any = None) -> Coroutine[Any, Any, RunResult]:
        """Tick ``tree`` until it finishes (see ``Module.run``)."""
        ...
