"""A condition only a person can make true is waited for, not planned away: after an emergency
stop the plan runs ("waiting for ...") until the stop is released, then acknowledges and
finishes the goal it had interrupted - the same root, no restart."""

from __future__ import annotations

from opcua_skills.bt.core import FAILURE, RUNNING, SUCCESS
from opcua_skills.planning import Planner, Refinement, SkillDescription, SkillLibrary
from opcua_skills.planning.testing import SimWorld


class PersonWorld(SimWorld):
    """SimWorld whose ``safety.estop_released`` is a person's business (a button)."""

    def awaited(self, predicate: str) -> str | None:
        return "release the emergency stop" if predicate == "safety.estop_released" else None


def library() -> SkillLibrary:
    return SkillLibrary([
        SkillDescription("Safety", "Acknowledge", pre=("safety.estop_released",), post=("safety.ok",)),
        SkillDescription("Axis", "Move", post=("axis.at_target",)),
    ])


def test_estop_released_is_waited_for_then_the_interrupted_goal_finishes() -> None:
    w = PersonWorld({"safety.ok": True, "safety.estop_released": True, "axis.at_target": False})
    w.behave("Safety.Acknowledge", ticks=0)
    w.behave("Axis.Move", ticks=3)
    root = Planner(library(), w, ["safety.ok", "axis.at_target"]).build()
    assert root.tick() is RUNNING and w.starts["Axis.Move"] == 1
    w["safety.ok"] = w["safety.estop_released"] = False  # the emergency stop
    for _ in range(5):
        assert root.tick() is RUNNING
    waiting = [n for n in root.iterate() if isinstance(n, Refinement) and n.waiting_for]
    assert [n.predicate for n in waiting] == ["safety.estop_released"]
    assert waiting[0].waiting_for == "release the emergency stop"
    assert "halt Axis.Move" in w.log
    w["safety.estop_released"] = True  # released: the plan acknowledges and moves again
    status = RUNNING
    for _ in range(10):
        status = root.tick()
        if status is not RUNNING:
            break
    assert status is SUCCESS
    assert w.starts["Axis.Move"] == 2 and w.completions["Safety.Acknowledge"] == 1
    assert not any(isinstance(n, Refinement) and n.waiting_for for n in root.iterate())


def test_without_a_person_the_unachievable_condition_still_fails() -> None:
    w = SimWorld({"safety.ok": False, "safety.estop_released": False, "axis.at_target": False})
    root = Planner(library(), w, ["safety.ok", "axis.at_target"]).build()
    assert root.tick() is FAILURE
    assert "no skill achieves safety.estop_released" in root.failure_reason
