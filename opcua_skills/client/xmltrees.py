"""BehaviorTree.CPP XML trees that name remote skills: ``<Station.Move Target="{target}"/>``.

``module_registry(module)`` is a :class:`~opcua_skills.bt.xml.NodeRegistry` with the builtins plus
every discovered skill (an Action ``<Device>.<Skill>``, its ports the skill's parameters and
results), every condition (a Condition ``<Device>.<Condition>``),
``<RemoteCondition expression="Station.Position &gt; 50"/>`` over remote variables, and
``<Predicate predicate="station.at_target"/>`` (true when a condition carrying the predicate is).
``dump_module_xml(tree, module)`` writes a tree so that this registry loads it again: what
``plan``, ``run --goal``, ``cell run`` and ``demo`` write, ``run`` runs.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ..bt.blackboard import InputPort
from ..bt.core import Node
from ..bt.xml import NodeRegistry, dump_xml
from .browse import ConditionHandle
from .remote import RemoteCondition
from .view import ModuleView

__all__ = ["dump_module_xml", "module_registry"]


def module_registry(module: ModuleView, registry: NodeRegistry | None = None) -> NodeRegistry:
    """Register the module's skills and conditions (into ``registry`` or a new one)."""
    from .planning import ModuleFactory

    reg = registry if registry is not None else NodeRegistry()
    for qname in module.skills:
        reg.register(qname, module.leaf_class(qname))
    for qname, cond in module.conditions.items():
        reg.register(qname, _condition_factory(cond), ports=(), kind="Condition")

    def expression(name: str | None, attrs: dict[str, Any]) -> Node:
        return RemoteCondition(str(attrs["expression"]), module, name=name)

    reg.register("RemoteCondition", expression, ports=(InputPort("expression", str),), kind="Condition")
    reg.models["RemoteCondition"] = dataclasses.replace(reg.models["RemoteCondition"],
                                                        attributes=_expression)
    predicates = ModuleFactory(module)

    def predicate(name: str | None, attrs: dict[str, Any]) -> Node:
        node = predicates.condition(str(attrs["predicate"]))
        if name is not None:
            node.name = name
        return node

    reg.register("Predicate", predicate, ports=(InputPort("predicate", str),), kind="Condition")
    return reg


def _expression(node: Node) -> dict[str, Any]:
    assert isinstance(node, RemoteCondition)
    return {"expression": node.expression}


def _condition_factory(cond: ConditionHandle) -> Any:
    def build(name: str | None, attrs: dict[str, Any]) -> Node:
        return RemoteCondition(cond, name=name)

    return build


def dump_module_xml(tree: Node, module: ModuleView) -> str:
    """``tree`` as BehaviorTree.CPP XML that ``load_xml(..., module_registry(module))`` loads.

    A run-time plan is written as the tree it has expanded so far (its goal sequence); remote
    conditions as ``<Device.Condition/>`` or ``<RemoteCondition expression=.../>``.
    """
    from ..planning import PlanRoot

    registry = module_registry(module)
    root = tree.goals if isinstance(tree, PlanRoot) else tree
    for node in root.iterate():
        if isinstance(node, RemoteCondition):
            node.xml_id = node.expression if node.expression in module.conditions else "RemoteCondition"
    return dump_xml(root, registry)
