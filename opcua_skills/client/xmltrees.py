"""BehaviorTree.CPP XML trees that name remote skills: ``<Station.Move Target="{target}"/>``.

``module_registry(module)`` is a :class:`~opcua_skills.bt.xml.NodeRegistry` with the builtins plus
every discovered skill (an Action ``<Device>.<Skill>``, its ports the skill's parameters and
results), every condition (a Condition ``<Device>.<Condition>``) and
``<RemoteCondition expression="Station.Position &gt; 50"/>`` over remote variables.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..bt.blackboard import InputPort
from ..bt.core import Node
from ..bt.xml import NodeRegistry
from .browse import ConditionHandle
from .remote import RemoteCondition

if TYPE_CHECKING:
    from .module import Module

__all__ = ["module_registry"]


def module_registry(module: Module, registry: NodeRegistry | None = None) -> NodeRegistry:
    """Register the module's skills and conditions (into ``registry`` or a new one)."""
    reg = registry if registry is not None else NodeRegistry()
    for qname in module.skills:
        reg.register(qname, module.leaf_class(qname))
    for qname, cond in module.conditions.items():
        reg.register(qname, _condition_factory(cond), ports=(), kind="Condition")

    def expression(name: str | None, attrs: dict[str, Any]) -> Node:
        return RemoteCondition(str(attrs["expression"]), module, name=name)

    reg.register("RemoteCondition", expression, ports=(InputPort("expression", str),), kind="Condition")
    return reg


def _condition_factory(cond: ConditionHandle) -> Any:
    def build(name: str | None, attrs: dict[str, Any]) -> Node:
        return RemoteCondition(cond, name=name)

    return build
