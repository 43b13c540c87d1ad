"""Planning over a module's discovered skills: the orchestrator's side of ``opcua_skills.planning``.

``ModuleFactory`` implements the planner's ``BTFactory`` with remote leaves, and
``module_library`` turns the discovered skills into ``SkillDescription``s (their conditions'
predicates, Priority and Cost, and the data flow of the cell file)::

    async with Module.connect(endpoints) as module:
        factory = ModuleFactory(module, dataflow={"HMI.GetAxisPosition.Position": "Axis.MoveAbsolute.Target"})
        planner = Planner(module_library(module, factory), factory, ["safety.ok", "axis.at_target"])
        result = await module.run(planner.build())

A predicate holds when any condition that carries it holds: two conditions with one predicate
mean the same thing on different devices (the axis' TargetSet and the panel's AxisTargetKnown).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..bt.core import Node
from ..contract import blackboard_key
from ..planning import SkillDescription, SkillLibrary
from .view import ModuleView

__all__ = ["ModuleFactory", "describe", "module_library", "refresh_library"]


class ModuleFactory:
    """Remote skill and condition leaves for the planner.

    ``dataflow`` maps a result (``Dev.Skill.Result``) to the parameter it feeds
    (``Dev.Skill.Param``) through the blackboard; ``parameters`` fixes parameters by skill key.
    """

    def __init__(self, module: ModuleView, dataflow: Mapping[str, str] | None = None,
                 parameters: Mapping[str, Mapping[str, Any]] | None = None) -> None:
        self.module = module
        self.dataflow = dict(dataflow or {})
        self.parameters = {k: dict(v) for k, v in (parameters or {}).items()}

    def provides(self, skill_key: str) -> dict[str, str]:
        out = {}
        for source, target in self.dataflow.items():
            skill, _, result = source.rpartition(".")
            if skill == skill_key:
                out[result] = "{" + blackboard_key(target) + "}"
        return out

    def consumes(self, skill_key: str) -> dict[str, str]:
        out = {}
        for target in self.dataflow.values():
            skill, _, param = target.rpartition(".")
            if skill == skill_key:
                out[param] = "{" + blackboard_key(target) + "}"
        return out

    def blackboard(self) -> dict[str, Any]:
        """Initial blackboard: every data-flow key, unset."""
        return {blackboard_key(t): None for t in self.dataflow.values()}

    def skill_leaf(self, desc: SkillDescription) -> Node:
        params: dict[str, Any] = dict(self.parameters.get(desc.key, {}))
        params.update(desc.remap)
        return self.module.skill(desc.key, **params)

    def awaited(self, predicate: str) -> str | None:
        """What only a person can do for ``predicate`` (the planner waits for it): no skill
        achieves it (the planner asks only then) and a connected device that publishes it has
        methods of its own, buttons for a person. The condition's description, else its name."""
        for c in sorted(self.module.conditions.values(), key=lambda c: c.qualified_name):
            dev = self.module.devices.get(c.device)
            if c.predicate == predicate and dev is not None and dev.connection.connected and dev.methods:
                return c.description or c.qualified_name
        return None

    def condition(self, predicate: str) -> Node:
        names = sorted(c.qualified_name for c in self.module.conditions.values()
                       if c.predicate == predicate and c.connection is not None and c.connection.connected)
        if not names:
            return _unknown(predicate)
        if len(names) == 1:
            return self.module.condition(names[0], name=predicate)
        return self.module.condition(" or ".join(names), name=predicate)


def _unknown(predicate: str) -> Node:
    """No device publishes the predicate: a condition that fails and says so."""
    from ..bt.core import Condition

    node = Condition(lambda: False, name=predicate)
    node.failure_reason = f"no connected device publishes a condition for {predicate}"
    return node


def describe(module: ModuleView, factory: ModuleFactory) -> list[SkillDescription]:
    """SkillDescriptions of the skills with a postcondition on the devices connected now."""
    out = []
    for key, handle in sorted(module.skills.items()):
        post = tuple(p for _name, p in handle.post)
        if not post or not handle.connection.connected:
            continue
        out.append(SkillDescription(
            device=handle.device, name=handle.name, key=key,
            pre=tuple(p for _n, p in handle.pre), inv=tuple(p for _n, p in handle.inv), post=post,
            priority=handle.priority, cost=handle.cost,
            provides=factory.provides(key), consumes=factory.consumes(key)))
    return out


def module_library(module: ModuleView, factory: ModuleFactory, *, live: bool = True) -> SkillLibrary:
    """A library of the module's skills. ``live``: kept in line with the module as devices
    appear (new endpoints, discovery) or disappear (lost connections), so that a running
    Planner re-plans and SkillLookup finds the newcomers; ``module.close()`` ends that."""
    library = SkillLibrary(describe(module, factory))
    if live:
        module.on_topology(lambda: refresh_library(library, module, factory))
    return library


def refresh_library(library: SkillLibrary, module: ModuleView, factory: ModuleFactory) -> None:
    """Bring the library in line with the module's current skills (re-planning follows)."""
    current = describe(module, factory)
    keep = {d.key for d in current}
    for key in [d.key for d in library if d.key not in keep]:
        library.remove(key)
    library.update(current)
