"""Leaves for planned trees without devices: :class:`PredicateCondition`, :class:`PlannedSkill`
and the :class:`DescriptiveFactory` used by offline ``plan()`` (``planning.registry`` loads an
exported plan back from BehaviorTree.CPP XML).

In XML a predicate is ``<Predicate name="axis.at_target" predicate="axis.at_target"/>`` and a
skill is an action type of its own, named by its key, with its data-flow ports::

    <Axis.MoveAbsolute Target="{axis_target}"/>
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from opcua_skills.bt import Action, Condition, InputPort, Node, OutputPort, Status

from .skills import SkillDescription

__all__ = ["DescriptiveFactory", "PlannedSkill", "PredicateCondition", "skill_node_type"]


class PredicateCondition(Condition):
    """SUCCESS when ``state[predicate]`` is truthy (a missing predicate is false)."""

    ports = (InputPort("predicate", str, description="the predicate this condition evaluates"),)

    def __init__(self, predicate: str, state: Mapping[str, Any] | None = None, name: str | None = None) -> None:
        super().__init__(None, name if name is not None else predicate, remap={"predicate": predicate})
        self.predicate = predicate
        self.state: Mapping[str, Any] = state if state is not None else {}
        self.xml_id = "Predicate"

    def check(self) -> bool:
        return bool(self.state.get(self.predicate, False))


class PlannedSkill(Action):
    """A placeholder F_skill of an offline plan: not bound to a device, so it fails if ticked.

    One subclass per skill key (:func:`skill_node_type`) carries the skill's data-flow ports.
    """

    description: SkillDescription | None = None

    def on_start(self) -> Status:
        self.failure_reason = f"{self.name} is a planned skill, not bound to a device"
        return Status.FAILURE


_TYPES: dict[tuple[Any, ...], type[PlannedSkill]] = {}


def skill_node_type(desc: SkillDescription) -> type[PlannedSkill]:
    """The PlannedSkill subclass for ``desc`` (ports: consumed inputs, provided outputs); cached."""
    sig = (desc.key, tuple(desc.consumes), tuple(desc.provides))
    cls = _TYPES.get(sig)
    if cls is None:
        ports = tuple(InputPort(p) for p in desc.consumes) + tuple(OutputPort(r) for r in desc.provides)
        cls = type(desc.key, (PlannedSkill,), {"ports": ports, "description": desc, "__slots__": ()})
        _TYPES[sig] = cls
    return cls


class DescriptiveFactory:
    """A BTFactory without devices: PlannedSkill leaves and PredicateConditions over ``state``
    (the known truth values; unknown predicates are false)."""

    def __init__(self, state: Mapping[str, Any] | None = None) -> None:
        self.state: Mapping[str, Any] = state if state is not None else {}

    def skill_leaf(self, desc: SkillDescription) -> Node:
        return skill_node_type(desc)(name=desc.key, remap=desc.remap)

    def condition(self, predicate: str) -> Node:
        return PredicateCondition(predicate, self.state)
