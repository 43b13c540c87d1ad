"""planning_registry(): the NodeRegistry that loads planned trees back from BehaviorTree.CPP XML
(their XML form: :mod:`opcua_skills.planning.nodes`)."""

from __future__ import annotations

from collections.abc import Iterable

from opcua_skills.bt import Node
from opcua_skills.bt.xml import NodeRegistry

from .lookup import SkillLookup
from .nodes import DescriptiveFactory, PredicateCondition, skill_node_type
from .skills import BTFactory, SkillDescription, SkillLibrary

__all__ = ["planning_registry"]


def planning_registry(
    skills: SkillLibrary | Iterable[SkillDescription] = (),
    registry: NodeRegistry | None = None,
    factory: BTFactory | None = None,
) -> NodeRegistry:
    """A NodeRegistry (the builtins plus ``Predicate`` and one action type per skill) for
    ``dump_xml``/``load_xml`` of planned trees. Loaded skills are PlannedSkill placeholders.

    With a :class:`SkillLibrary` it also registers ``SkillLookup`` (a Decorator with the port
    ``predicate``): a loaded lookup searches that library at tick time and builds through
    ``factory`` (default: a DescriptiveFactory); a child saved in the XML is a snapshot of an
    earlier lookup and is ignored on loading.
    """
    reg = registry if registry is not None else NodeRegistry()

    def make_predicate(name: str | None, remap: dict[str, str]) -> Node:
        return PredicateCondition(remap["predicate"], None, name=name)

    reg.register("Predicate", make_predicate, ports=PredicateCondition.ports, kind="Condition")
    for desc in skills:
        reg.register(desc.key, skill_node_type(desc))
    if isinstance(skills, SkillLibrary):
        library = skills
        fac: BTFactory = factory if factory is not None else DescriptiveFactory()

        def make_lookup(name: str | None, remap: dict[str, str], children: list[Node]) -> Node:
            return SkillLookup(remap["predicate"], library, fac, name=name)

        reg.register("SkillLookup", make_lookup, ports=SkillLookup.ports, kind="Decorator")
    return reg
