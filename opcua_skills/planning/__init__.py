"""Backchaining and skill lookup (docs/architecture.md): pure, no OPC UA.

- :mod:`.skills`: :class:`SkillDescription`, :class:`SkillLibrary`, the :class:`BTFactory`
  protocol the orchestrator implements (skill leaves and condition leaves).
- :mod:`.backchain`: :class:`Planner` (PA-BT, expanded at run time, conflicts, re-planning)
  and :func:`plan` (eager, offline).
- :mod:`.lookup`: :class:`SkillLookup`, the paper's skill_lookup decorator.
- :mod:`.nodes`: leaves for offline plans and :func:`planning_registry` for XML.
- :mod:`.testing`: :class:`SimWorld`, an in-memory world and factory (the test double).
"""

from .backchain import (
    DEFAULT_DEPTH_CAP,
    ConflictEvent,
    GoalSequence,
    Planner,
    PlannerStats,
    PlanRoot,
    Refinement,
    build_skill_bt,
    plan,
)
from .lookup import SkillLookup
from .nodes import DescriptiveFactory, PlannedSkill, PredicateCondition
from .registry import planning_registry
from .skills import BTFactory, LibrarySnapshot, SkillDescription, SkillLibrary, order_key

__all__ = [
    "DEFAULT_DEPTH_CAP",
    "BTFactory",
    "ConflictEvent",
    "DescriptiveFactory",
    "GoalSequence",
    "LibrarySnapshot",
    "PlanRoot",
    "PlannedSkill",
    "Planner",
    "PlannerStats",
    "PredicateCondition",
    "Refinement",
    "SkillDescription",
    "SkillLibrary",
    "SkillLookup",
    "build_skill_bt",
    "order_key",
    "plan",
    "planning_registry",
]
