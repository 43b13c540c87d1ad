"""Goals as a user writes them, checked against what the connected servers offer.

A goal is a predicate (``axis.at_target``) or a condition's browse name (``Axis.AtTarget``, as
``browse`` shows it), which stands for that condition's predicate. :func:`check_goals` raises

- :class:`NoDevices` when no device is connected (exit 2),
- :class:`UnknownGoal` naming the goal and listing the predicates the servers offer (exit 2),
- :class:`UnreachableGoal` for a goal that is false now and that no skill achieves, naming the
  skills that were considered (exit 1).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..planning import SkillLibrary
from .module import Module

__all__ = ["GoalError", "NoDevices", "UnknownGoal", "UnreachableGoal", "check_goals", "offered_predicates",
           "world_state"]


class GoalError(ValueError):
    """A goal that cannot be planned; ``exit_code`` is what a command returns for it."""

    exit_code = 2


class NoDevices(GoalError):
    pass


class UnknownGoal(GoalError):
    pass


class UnreachableGoal(GoalError):
    exit_code = 1


def offered_predicates(module: Module) -> set[str]:
    """Every predicate a connected device's condition carries."""
    out = {c.predicate for c in module.conditions.values() if c.predicate}
    for handle in module.skills.values():
        for kind in ("pre", "inv", "post"):
            out.update(c.predicate for c in handle.conditions.get(kind, {}).values() if c.predicate)
    return out


def world_state(module: Module) -> dict[str, bool]:
    """Each predicate's current truth: true when any condition carrying it is true."""
    state: dict[str, bool] = {}
    for cond in module.conditions.values():
        if cond.predicate:
            state[cond.predicate] = state.get(cond.predicate, False) or bool(cond.value)
    return state


def check_goals(module: Module, goals: Sequence[str], library: SkillLibrary) -> list[str]:
    """The goals as predicates, in order; GoalError (see the module docstring) otherwise."""
    if not module.devices:
        raise NoDevices("no devices to plan over: give --endpoint, --endpoints-file or --discovery")
    offered = offered_predicates(module)
    out = []
    for goal in goals:
        if goal in offered:
            out.append(goal)
            continue
        cond = module.conditions.get(goal)
        if cond is not None and cond.predicate:
            out.append(cond.predicate)
            continue
        hint = f" ({goal} has no predicate)" if cond is not None else ""
        raise UnknownGoal(f"unknown goal {goal!r}{hint}: write a predicate or a condition as Device.Condition; "
                          f"the servers offer: {', '.join(sorted(offered)) or 'no predicates'}")
    state = world_state(module)
    for goal in out:
        if not state.get(goal) and not library.achievers(goal):
            considered = ", ".join(f"{d.key} (achieves {', '.join(d.post)})" for d in library) or "none"
            raise UnreachableGoal(f"no skill achieves {goal}, and it is false now; skills considered: {considered}")
    return out
